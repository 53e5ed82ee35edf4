"""`uplink --ccsds APID`: a file as CCSDS telecommand Space Packets, and `inspect` putting it back together.

Packet headers are checked here bit by bit from CCSDS 133.0-B-2 section 4.1.3
(version 3 bits, type 1, secondary header flag 1, APID 11; sequence flags 2,
sequence count 14; data length = bytes - 1, 16), not through spacepackets.
"""
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jetshape.image import ccsds, table
from jetshape import cli
from conftest import EXAMPLES, assert_uplink_refused

IDS = ["--spacecraft-id", "7", "--table-id", "1", "--version", "3", "--thruster-config", "0x22"]
FIRST, CONTINUATION, LAST, UNSEGMENTED = 0b01, 0b00, 0b10, 0b11


def _headers(stream: bytes):
    """(version, type, secondary header flag, apid, flags, count, data) of every packet."""
    out, i = [], 0
    while i < len(stream):
        w0, w1, w2 = (int.from_bytes(stream[i + k:i + k + 2], "big") for k in (0, 2, 4))
        data = stream[i + 6:i + 7 + w2]
        assert len(data) == w2 + 1
        out.append((w0 >> 13, w0 >> 12 & 1, w0 >> 11 & 1, w0 & 0x7FF, w1 >> 14, w1 & 0x3FFF, data))
        i += 7 + w2
    return out


def _packets(stream: bytes) -> list[bytes]:
    out, i = [], 0
    while i < len(stream):
        n = 7 + int.from_bytes(stream[i + 4:i + 6], "big")
        out.append(stream[i:i + n])
        i += n
    return out


DATA = bytes(range(256)) * 2 + b"tail"


@pytest.mark.parametrize("max_data, first", [(1, 0), (7, 16380), (100, 5), (516, 0), (1010, 0), (65536, 16383)])
def test_headers_and_round_trip(max_data, first):
    stream = ccsds.segment(DATA, 0x5A3, max_data=max_data, first_count=first)
    h = _headers(stream)
    n = -(-len(DATA) // max_data)
    assert len(h) == n
    assert {p[:4] for p in h} == {(0, 1, 0, 0x5A3)}  # version 0, telecommand, no secondary header
    assert [p[5] for p in h] == [(first + i) % 16384 for i in range(n)]
    assert [p[4] for p in h] == ([UNSEGMENTED] if n == 1 else [FIRST] + [CONTINUATION] * (n - 2) + [LAST])
    assert b"".join(p[6] for p in h) == DATA
    assert all(len(p[6]) == max_data for p in h[:-1])
    back = ccsds.reassemble(stream)
    assert (back.data, back.apid, back.first_count, back.packets, back.duplicates) == (DATA, 0x5A3, first, n, 0)


def _stream(n_packets=5):
    return _packets(ccsds.segment(DATA, 42, max_data=-(-len(DATA) // n_packets)))


def _refused(packets) -> table.TableImageError:
    with pytest.raises(table.TableImageError) as e:
        ccsds.reassemble(b"".join(packets))
    return e.value


@pytest.mark.parametrize("lost, message", [(0, "no first packet"), (2, "sequence count 2 missing"),
                                           (4, "ends at sequence count 3 without its last packet")])
def test_a_lost_packet_is_refused(lost, message):
    p = _stream()
    e = _refused(p[:lost] + p[lost + 1:])
    assert e.status == "E_CCSDS_LOST" and message in e.message


def test_an_exact_duplicate_is_dropped():
    p = _stream()
    back = ccsds.reassemble(b"".join(p[:3] + [p[2], p[0]] + p[3:] + [p[4]]))
    assert (back.data, back.packets, back.duplicates) == (DATA, 5, 3)


def test_a_conflicting_duplicate_is_refused():
    p = _stream()
    other = p[2][:-1] + bytes([p[2][-1] ^ 1])
    e = _refused(p[:3] + [other] + p[3:])
    assert e.status == "E_CCSDS_DUPLICATE" and "packet 3 reuses sequence count 2" in e.message


@pytest.mark.parametrize("order", [[0, 2, 1, 3, 4], [1, 0, 2, 3, 4], [0, 1, 2, 4, 3], [4, 3, 2, 1, 0]])
def test_a_reordered_stream_is_refused(order):
    p = _stream()
    e = _refused([p[i] for i in order])
    assert e.status == "E_CCSDS_ORDER" and "out of order" in e.message


def _with(packet: bytes, *, w0=None, w1=None) -> bytes:
    out = bytearray(packet)
    if w0 is not None:
        out[0:2] = w0.to_bytes(2, "big")
    if w1 is not None:
        out[2:4] = w1.to_bytes(2, "big")
    return bytes(out)


def test_broken_streams_are_refused():
    p = _stream()
    w0 = int.from_bytes(p[1][:2], "big")
    w1 = int.from_bytes(p[1][2:4], "big")
    cases = [
        (b"".join(p)[:-1], "E_CCSDS_TRUNCATED"),
        (b"".join(p) + b"\x10\x2a\xc0", "E_CCSDS_TRUNCATED"),
        (b"".join([p[0], _with(p[1], w0=w0 ^ 1)] + p[2:]), "E_CCSDS_APID"),
        (b"".join([p[0], _with(p[1], w0=w0 & ~(1 << 12))] + p[2:]), "E_CCSDS_HEADER"),  # telemetry
        (b"".join([p[0], _with(p[1], w0=w0 | 1 << 11)] + p[2:]), "E_CCSDS_HEADER"),  # secondary header
        (b"".join([p[0], _with(p[1], w1=w1 | LAST << 14)] + p[2:]), "E_CCSDS_SEGMENT"),  # a last in the middle
        (b"".join([p[0], _with(p[1], w1=w1 | FIRST << 14)] + p[2:]), "E_CCSDS_SEGMENT"),  # two firsts
        (b"".join([_with(p[0], w1=UNSEGMENTED << 14)] + p[1:]), "E_CCSDS_SEGMENT"),
    ]
    for data, status in cases:
        with pytest.raises(table.TableImageError) as e:
            ccsds.reassemble(data)
        assert e.value.status == status, (status, e.value)


def test_segment_refuses_bad_arguments():
    for kw, message in [(dict(apid=2047), "APID"), (dict(max_data=0), "data length"),
                        (dict(max_data=65537), "data length"), (dict(first_count=16384), "sequence count")]:
        args = dict(apid=1) | kw
        with pytest.raises(ValueError, match=message):
            ccsds.segment(b"x", args.pop("apid"), **args)
    with pytest.raises(ValueError, match="at most 16384"):
        ccsds.segment(bytes(16385), 1, max_data=1)


@pytest.fixture(scope="module")
def uplinked(tmp_path_factory):
    """The paper's robust case 1 as packets of a cFE table file, and as packets of the image, with its limits."""
    d = tmp_path_factory.mktemp("ccsds")
    spec = str(EXAMPLES / "paper_case1_robust.toml")
    tbl, img, limits = d / "t.tbl.ccsds", d / "t.bin.ccsds", d / "limits.json"
    assert cli.main(["uplink", spec, "-o", str(tbl), *IDS, "--format", "cfe-tbl", "--cfe-table-name", "JET.SWITCH",
                     "--ccsds", "0x123", "--ccsds-max-data", "64", "--ccsds-first-count", "16383"]) == 0
    assert cli.main(["uplink", spec, "-o", str(img), *IDS, "--ccsds", "9", "--limits-out", str(limits)]) == 0
    return tbl, img, limits


def test_uplink_ccsds_round_trips_through_inspect(uplinked, capsys):
    tbl, img, limits = uplinked
    h = _headers(tbl.read_bytes())
    assert {p[3] for p in h} == {0x123} and [p[5] for p in h][:2] == [16383, 0]
    assert all(len(p[6]) == 64 for p in h[:-1])
    assert b"".join(p[6] for p in h)[:4] == b"cFE1"
    assert [p[4] for p in _headers(img.read_bytes())] == [UNSEGMENTED]  # the image fits one packet
    capsys.readouterr()
    for f, kinds in ((tbl, ["ccsds", "cfe-tbl"]), (img, ["ccsds"])):
        assert cli.main(["inspect", str(f), "--limits", str(limits), "--json"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert report["status"] == "OK" and [layer["kind"] for layer in report["layers"]] == kinds
        assert report["table"]["spacecraft_id"] == 7
    image = b"".join(p[6] for p in _headers(img.read_bytes()))
    assert table.validate(image, table.load_limits(limits), 0) == "OK"


@pytest.mark.parametrize("damage, code, shown", [
    (lambda p: p[:2] + p[3:], 3, "E_CCSDS_LOST"),
    (lambda p: p[:2] + [p[3], p[2]] + p[4:], 3, "E_CCSDS_ORDER"),
    (lambda p: p[:2] + [p[2]] + p[2:], 0, "exact duplicate dropped"),
])
def test_inspect_of_a_damaged_stream(uplinked, tmp_path, capsys, damage, code, shown):
    f = tmp_path / "damaged"
    f.write_bytes(b"".join(damage(_packets(uplinked[0].read_bytes()))))
    capsys.readouterr()
    assert cli.main(["inspect", str(f), "--limits", str(uplinked[2])]) == code
    assert shown in capsys.readouterr().out


def test_inspect_of_packets_without_spacepackets_is_exit_2(uplinked, monkeypatch, capsys):
    monkeypatch.setattr(ccsds, "available", lambda: False)
    assert cli.main(["inspect", str(uplinked[1])]) == 2
    assert "pip install 'jetshape[ccsds]'" in capsys.readouterr().err


@pytest.mark.parametrize("bad, message", [
    (["--ccsds", "2047"], "--ccsds: must be an integer 0 .. 2046"),
    (["--ccsds", "x"], "--ccsds: must be an integer"),
    (["--ccsds", "1", "--ccsds-max-data", "0"], "--ccsds-max-data: must be an integer 1 .. 65536"),
    (["--ccsds", "1", "--ccsds-first-count", "16384"], "--ccsds-first-count: must be an integer 0 .. 16383"),
    (["--ccsds-max-data", "100"], "--ccsds-max-data: goes with --ccsds APID"),
])
def test_bad_ccsds_options_exit_2_before_the_solve_and_write_nothing(tmp_path, capsys, bad, message):
    assert_uplink_refused(tmp_path, capsys, bad, message)


def test_uplink_ccsds_without_spacepackets_is_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(ccsds, "available", lambda: False)
    assert cli.main(["uplink", str(EXAMPLES / "paper_case1.toml"), "-o", str(tmp_path / "t"), *IDS,
                     "--ccsds", "1"]) == 2
    assert "pip install 'jetshape[ccsds]'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(data=st.binary(min_size=1, max_size=300), max_data=st.integers(1, 64), first=st.integers(0, 16383),
       ops=st.lists(st.tuples(st.sampled_from(["drop", "copy", "swap"]), st.integers(0, 10**6), st.integers(0, 10**6)),
                    max_size=4))
def test_a_damaged_stream_is_refused_unless_only_exact_copies_were_added(data, max_data, first, ops):
    """Model: the stream is accepted, as the original file, exactly when dropping each later copy of a packet gives
    back the packets as sent."""
    sent = _packets(ccsds.segment(data, 77, max_data=max_data, first_count=first))
    got = list(sent)
    for op, i, j in ops:
        if not got:
            break
        i, j = i % len(got), j % (len(got) + 1)
        if op == "drop":
            del got[i]
        elif op == "copy":
            got.insert(j, got[i])
        else:
            j %= len(got)
            got[i], got[j] = got[j], got[i]
    firsts = list(dict.fromkeys(got))  # each packet where it first arrived
    if firsts == sent:
        assert ccsds.reassemble(b"".join(got)).data == data
    else:
        with pytest.raises(table.TableImageError) as e:
            ccsds.reassemble(b"".join(got))
        assert e.value.status in ("E_CCSDS_LOST", "E_CCSDS_ORDER", "E_CCSDS_SEGMENT", "E_CCSDS_TRUNCATED")


@pytest.mark.parametrize("first_bytes", [b"\0\0\0\0", b"\x08\x2a\xc0\x00", b"\x18\x2a\xc0\x00"])
def test_a_file_not_starting_as_our_packets_is_read_as_an_image(uplinked, tmp_path, capsys, first_bytes):
    """All zeros, a telemetry packet, a packet with a secondary header: E_MAGIC, not a packet complaint."""
    image = b"".join(p[6] for p in _headers(uplinked[1].read_bytes()))
    f = tmp_path / "t.bin"
    f.write_bytes(first_bytes + image[4:])
    capsys.readouterr()
    assert cli.main(["inspect", str(f), "--json"]) == 3
    report = json.loads(capsys.readouterr().out)
    assert (report["status"], report["layers"]) == ("E_MAGIC", [])
