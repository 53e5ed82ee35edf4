"""Table image formats v1 and v2: encoder, decoder, on-board rules, keys, vectors, tools.

The C half (firmware/jet_table_image.c, jet_table_store.c) is compiled here with the host C compiler
when one is available, so that the two implementations are held to the same
bytes and the same statuses on thousands of images (the C Unity tests in
host_tests/test_table.c check the other direction on the shared vectors).
"""

from __future__ import annotations

import hashlib
import json
import random
import tracemalloc
import zlib
from dataclasses import replace
from pathlib import Path

import pytest

from jetshape import cli
from jetshape.image import table as T
from jetshape_testing import vectors as V
from jetshape_testing.faults import encode_faulty

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / "firmware"
HOST_TESTS = ROOT / "host_tests"

VECTORS = V.build_vectors()
BY_NAME = {v.name: v for v in VECTORS}
VALID = BY_NAME["valid"]
OK_VECTORS = [v for v in VECTORS if v.status == "OK"]


def table(**kw) -> T.TableImage:
    return V._table(**kw)


# --------------------------------------------------------------------------
# CRC and layout
# --------------------------------------------------------------------------


def test_crc32_check_value():
    assert T.crc32(b"123456789") == 0xCBF43926
    assert T.crc32(b"") == 0
    assert T.crc32(b"\x00") == 0xD202EF8D == zlib.crc32(b"\x00")


def test_encode_layout_byte_by_byte():
    img = T.TableImage(spacecraft_id=0x01020304, table_id=0x05060708, version=0x090A0B0C,
                       thruster_config_id=0x0D0E0F10, tick_rate_hz=0x11121314,
                       edges=((0x21222324, 0x25262728), (0x31323334, 0)),
                       duration_ticks=0x41424344)
    data = T.encode(img)
    assert len(data) == 48 + 2 * 8 + 4
    expected_header = bytes.fromhex(
        "4A455453"  # magic "JETS"
        "0001" "0000"  # format 1.0
        "0030" "0000"  # header length 48, flags 0
        "00000044"  # image length 68
        "01020304" "05060708" "090A0B0C" "0D0E0F10" "11121314"
        "41424344"  # duration
        "00000002"  # edge count
        "00000000"  # reserved
    )
    assert data[:48] == expected_header
    assert data[:4] == b"JETS"
    assert data[48:64] == bytes.fromhex("2122232425262728" "3132333400000000")
    assert data[64:] == zlib.crc32(data[:64]).to_bytes(4, "big")


def test_duration_defaults_to_last_tick():
    assert table(edges=((0, 1), (77, 0))).duration_ticks == 77
    assert table(edges=()).duration_ticks == 0


@pytest.mark.parametrize("field,value", [
    ("spacecraft_id", -1), ("table_id", 2**32), ("version", 1.5), ("tick_rate_hz", True),
    ("format_minor", 2**16), ("format_major", -1),
])
def test_encode_refuses_out_of_range_fields(field, value):
    with pytest.raises(ValueError, match=field):
        T.encode(replace(VALID.table, **{field: value}))


def test_encode_refuses_out_of_range_edge():
    with pytest.raises(ValueError, match=r"edges\[1\].mask"):
        T.encode(table(edges=((0, 1), (10, 2**32))))


# --------------------------------------------------------------------------
# Round trip
# --------------------------------------------------------------------------


def test_round_trip_vectors():
    for v in VECTORS:
        if v.table is not None and T._format_status(v.data)[0] == "OK":
            assert T.decode(v.data) == v.table, v.name
            assert T.encode(T.decode(v.data), V.KEY) == v.data, v.name


def test_round_trip_random_tables():
    rng = random.Random(1234)
    for _ in range(300):
        n = rng.randrange(0, 40)
        ticks = sorted(rng.sample(range(0, 2**32), n))
        edges = tuple((t, rng.randrange(0, 2**32)) for t in ticks)
        img = T.TableImage(spacecraft_id=rng.randrange(2**32), table_id=rng.randrange(2**32),
                           version=rng.randrange(2**32), thruster_config_id=rng.randrange(2**32),
                           tick_rate_hz=rng.randrange(2**32), edges=edges,
                           duration_ticks=rng.randrange(2**32))
        data = T.encode(img)
        assert len(data) == 52 + 8 * n
        back = T.decode(data)
        assert back == img
        assert T.encode(back) == data


# --------------------------------------------------------------------------
# Every fault kind
# --------------------------------------------------------------------------


@pytest.mark.parametrize("vec", VECTORS, ids=[v.name for v in VECTORS])
def test_vector_has_its_status(vec):
    assert T.validate(vec.data, vec.limits, vec.floor, V.KEY) == vec.status
    status, reason = T.validation_result(vec.data, vec.limits, vec.floor, V.KEY)
    assert status == vec.status and reason
    if vec.needs_key:  # without the key nothing behind the MAC is trusted
        assert T.validate(vec.data, vec.limits, vec.floor) == "E_KEY_UNKNOWN"


FORMAT_STATUSES = ["E_TOO_SHORT", "E_MAGIC", "E_FORMAT_VERSION", "E_HEADER_LENGTH",
                   "E_IMAGE_LENGTH", "E_EDGE_COUNT", "E_CRC", "E_RESERVED"]
assert FORMAT_STATUSES == list(T.VALIDATION_STATUSES[3:11])


@pytest.mark.parametrize("vec", [v for v in VECTORS if v.status in FORMAT_STATUSES],
                         ids=lambda v: v.name)
def test_decode_raises_naming_the_format_rule(vec):
    with pytest.raises(T.TableImageError) as e:
        T.decode(vec.data)
    assert e.value.status == vec.status
    assert str(e.value).startswith(vec.status + ":")


@pytest.mark.parametrize("vec", OK_VECTORS, ids=lambda v: v.name)
def test_valid_vectors_decode(vec):
    assert T.decode(vec.data).version == vec.table.version


def test_vectors_cover_every_validator_status():
    covered = {v.status for v in VECTORS}
    for status in T.VALIDATION_STATUSES:
        if status not in ("E_NULL", "E_LIMITS"):  # C-only / limits: tested separately
            assert status in covered, status


def test_stricter_limits_are_usable_and_each_refuses_the_base_table_differently():
    """The stricter limits the C store is recovered with: valid limits, each stricter than
    LIMITS in one field (or pair list), each refusing base_v4 by its own rule."""
    base = next(v for v in VECTORS if v.name == "base_v4")
    stricter = V.build_stricter()
    for x in stricter:
        assert x.limits.problems() == [], x.name
        assert T.validate(base.data, V.LIMITS, 0) == "OK"
        assert T.validate(base.data, x.limits, 0, V.KEY) == x.status != "OK", x.name
        changed = {k for k, val in x.limits.to_dict().items() if V.LIMITS.to_dict()[k] != val}
        assert changed and changed <= {"jet_count", "allowed_masks", "forbidden_pairs"} or len(changed) == 1, x.name
    assert len({x.status for x in stricter}) == len(stricter)


def test_required_fault_list_is_covered():
    # every fault the table format must reject, vector name -> status
    wanted = {
        "empty": "E_TOO_SHORT", "one_byte_short": "E_IMAGE_LENGTH",
        "one_byte_long": "E_IMAGE_LENGTH", "bad_magic": "E_MAGIC",
        "format_major_3": "E_FORMAT_VERSION", "wrong_spacecraft": "E_SPACECRAFT",
        "wrong_table_id": "E_TABLE_ID", "wrong_thruster_config": "E_THRUSTER_CONFIG",
        "version_equal": "E_VERSION_REPLAY", "version_older": "E_VERSION_REPLAY",
        "edge_count_ffffffff": "E_EDGE_COUNT", "jet_index_4": "E_JET_INDEX",
        "mask_not_allowed": "E_MASK", "tick_equal": "E_TICK_ORDER",
        "opposing_jets": "E_OPPOSING_JETS", "pulse_too_short": "E_MIN_ON",
        "jet_on_at_end": "E_JETS_ON_AT_END", "reserved_nonzero": "E_RESERVED",
    }
    for name, status in wanted.items():
        assert BY_NAME[name].status == status
        assert T.validate(BY_NAME[name].data, V.LIMITS, BY_NAME[name].floor) == status


def test_rules_apply_in_documented_order():
    lim = V.LIMITS
    # broken twice: the earlier rule wins
    both = replace(VALID.table, spacecraft_id=99, edges=((0, 0x3), (10, 0)))
    assert T.validate(T.encode(both), lim, 4) == "E_SPACECRAFT"
    assert T.validate(encode_faulty(VALID.table, reserved=1, crc=0), lim, 4) == "E_CRC"
    assert T.validate(encode_faulty(replace(VALID.table, format_major=9), magic=0), lim, 4) == "E_MAGIC"
    both = replace(VALID.table, version=1, tick_rate_hz=1)
    assert T.validate(T.encode(both), lim, 4) == "E_TICK_RATE"
    both = table(version=1, edges=())
    assert T.validate(T.encode(both), lim, 4) == "E_VERSION_REPLAY"
    # within one edge: order, jet index, opposing pair, allowed set, min on, min off
    assert T.validate(T.encode(table(edges=((5, 1), (5, 0x13), (9, 0)))), lim, 4) == "E_TICK_ORDER"
    assert T.validate(T.encode(table(edges=((0, 0x13), (9, 0)))), lim, 4) == "E_JET_INDEX"
    assert T.validate(T.encode(table(edges=((0, 0xB), (9, 0)))), lim, 4) == "E_OPPOSING_JETS"
    # jet 0 off after 2 ticks (min on) and jet 2 back on after 1 tick (min off): on first
    e = ((0, 0x4), (10, 0), (11, 0x1), (13, 0x4), (30, 0))
    assert T.validate(T.encode(table(edges=e)), lim, 4) == "E_MIN_ON"
    # an earlier edge's fault wins over a later edge's
    e = ((0, 0x1), (3, 0), (10, 0x3), (20, 0))
    assert T.validate(T.encode(table(edges=e)), lim, 4) == "E_MIN_ON"
    # jets on at the end wins over a wrong duration
    e = ((0, 0x1), (10, 0x2))
    assert T.validate(T.encode(table(edges=e, duration_ticks=11)), lim, 4) == "E_JETS_ON_AT_END"


def test_min_on_and_off_are_per_jet_and_inclusive():
    lim = V.LIMITS
    ok = ((0, 0x1), (5, 0), (10, 0x1), (15, 0))  # exactly 5 on, 5 off
    assert T.validate(T.encode(table(edges=ok)), lim, 4) == "OK"
    # jet 0 off, jet 2 on right away: a different jet, no off-time needed
    assert T.validate(T.encode(table(edges=((0, 0x1), (5, 0x4), (10, 0)))), lim, 4) == "OK"
    # jet 0 stays on across a mask change (0x5 -> 0x1): its pulse is 0..10
    assert T.validate(T.encode(table(edges=((0, 0x5), (7, 0x1), (10, 0)))), lim, 4) == "OK"
    # the first pulse of a jet needs no off-time before it
    assert T.validate(T.encode(table(edges=((1, 0x1), (6, 0)))), lim, 4) == "OK"


def test_version_floor():
    assert T.validate(VALID.data, V.LIMITS, 0) == "OK"
    assert T.validate(VALID.data, V.LIMITS, 4) == "OK"
    assert T.validate(VALID.data, V.LIMITS, 5) == "E_VERSION_REPLAY"
    assert T.validate(VALID.data, V.LIMITS, 2**32 - 1) == "E_VERSION_REPLAY"


BAD_LIMITS = {
    "max_edges_0": dict(max_edges=0),
    "max_edges_over_capacity": dict(max_edges=T.CAP_MAX_EDGES + 1),
    "jet_count_0": dict(jet_count=0),
    "jet_count_33": dict(jet_count=33),
    "mask_outside_jets": dict(allowed_masks=(0x10,)),
    "pair_outside_jets": dict(forbidden_pairs=((0, 4),)),
    "pair_same_jet": dict(forbidden_pairs=((2, 2),)),
    "duration_over_max_tick": dict(max_duration_ticks=T.CAP_MAX_DURATION + 1),
    "require_auth_not_bool": dict(require_authentication=1),
    "tick_rate_0": dict(tick_rate_hz=0),
    "too_many_masks": dict(allowed_masks=tuple(range(1, T.CAP_MAX_MASKS + 2))),
    "too_many_pairs": dict(jet_count=32, forbidden_pairs=tuple((a, b) for a in range(32) for b in range(a + 1, 32))[:T.CAP_MAX_PAIRS + 1]),
    "negative_id": dict(spacecraft_id=-1),
}


@pytest.mark.parametrize("name", BAD_LIMITS)
def test_invalid_limits(name):
    lim = replace(V.LIMITS, **BAD_LIMITS[name])
    assert lim.problems()
    assert T.validate(VALID.data, lim, 0) == "E_LIMITS"
    assert T.validate(b"", lim, 0) == "E_LIMITS"  # rule 0 comes first


def test_limits_round_trip_dict():
    assert T.OnboardLimits.from_dict(V.LIMITS.to_dict()) == V.LIMITS
    assert T.OnboardLimits.from_dict(V.LIMITS_AUTH.to_dict()) == V.LIMITS_AUTH
    with pytest.raises(ValueError, match="unknown"):
        T.OnboardLimits.from_dict({**V.LIMITS.to_dict(), "jets": 3})


LIMITS_JSON = json.dumps(V.LIMITS.to_dict())


@pytest.mark.parametrize("change, field", [
    ('"allowed_masks": [Infinity]', "allowed_masks[0]"),
    ('"allowed_masks": [1.5]', "allowed_masks[0]"),
    ('"allowed_masks": ["3"]', "allowed_masks[0]"),
    ('"allowed_masks": [true]', "allowed_masks[0]"),
    ('"allowed_masks": [4294967296]', "allowed_masks[0]"),
    ('"allowed_masks": 5', "allowed_masks"),
    ('"jet_count": true', "jet_count"),
    ('"jet_count": 4.0', "jet_count"),
    ('"jet_count": 33', "jet_count"),
    ('"max_edges": Infinity', "max_edges"),
    ('"min_on_ticks": NaN', "min_on_ticks"),
    ('"min_off_ticks": -1', "min_off_ticks"),
    ('"spacecraft_id": "42"', "spacecraft_id"),
    ('"max_duration_ticks": 1073741824', "max_duration_ticks"),
    ('"forbidden_pairs": [[0, 1.5]]', "forbidden_pairs[0]"),
    ('"forbidden_pairs": [[0]]', "forbidden_pairs[0]"),
    ('"forbidden_pairs": [[0, 9]]', "forbidden_pairs[0]"),
    ('"forbidden_pairs": "01"', "forbidden_pairs"),
    ('"require_authentication": 1', "require_authentication"),
])
def test_bad_limits_file_names_the_field_and_range(tmp_path, change, field):
    """A limits file is refused with a ValueError naming the field, never truncated or a traceback."""
    key = change.split(":", 1)[0].strip('"')
    doc = json.loads(LIMITS_JSON)
    doc.pop(key)
    path = tmp_path / "limits.json"
    path.write_text(json.dumps(doc)[:-1] + ", " + change + "}")
    with pytest.raises(T.LimitsError) as e:
        T.load_limits(path)
    assert e.value.field == field
    assert key in str(e.value)
    assert any(word in str(e.value) for word in ("0..", "1..", "true or false", "list", "at most"))


@pytest.mark.parametrize("text, field", [
    ("[1, 2]", "limits"),
    ("[" * 100000 + "]" * 100000, "file"),
    ("{not json", "file"),
    ('{"spacecraft_id": 1}', "table_id"),
])
def test_unusable_limits_files(tmp_path, text, field):
    path = tmp_path / "limits.json"
    path.write_text(text)
    with pytest.raises(T.LimitsError) as e:
        T.load_limits(path)
    assert e.value.field == field


def test_toml_limits_are_held_to_the_same_types(tmp_path):
    path = tmp_path / "limits.toml"
    lines = [f"{k} = {json.dumps(v)}" for k, v in V.LIMITS.to_dict().items() if k != "jet_count"]
    path.write_text("[onboard_limits]\njet_count = true\n" + "\n".join(lines) + "\n")
    with pytest.raises(T.LimitsError) as e:
        T.load_limits(path)
    assert e.value.field == "jet_count"


# --------------------------------------------------------------------------
# Robustness: every bit flip, every truncation, huge edge counts
# --------------------------------------------------------------------------


@pytest.mark.parametrize("vec", OK_VECTORS, ids=lambda v: v.name)
def test_every_single_bit_flip_is_rejected(vec):
    flips = 0
    for byte in range(len(vec.data)):
        for bit in range(8):
            flipped = bytearray(vec.data)
            flipped[byte] ^= 1 << bit
            assert T.validate(bytes(flipped), vec.limits, vec.floor, V.KEY) != "OK", (byte, bit)
            with pytest.raises(T.TableImageError):
                T.decode(bytes(flipped))
            flips += 1
    assert flips == 8 * len(vec.data)


@pytest.mark.parametrize("vec", OK_VECTORS, ids=lambda v: v.name)
def test_every_truncation_is_rejected(vec):
    for n in range(len(vec.data)):
        status = T.validate(vec.data[:n], vec.limits, vec.floor, V.KEY)
        assert status in ("E_TOO_SHORT", "E_IMAGE_LENGTH"), (n, status)
        with pytest.raises(T.TableImageError):
            T.decode(vec.data[:n])
    # and every extension
    for extra in (b"\x00", b"\x00" * 4, b"\x00" * 8, VALID.data[-4:]):
        assert T.validate(vec.data + extra, vec.limits, vec.floor, V.KEY) == "E_IMAGE_LENGTH"


@pytest.mark.parametrize("records", [0, 1, 9, 100])
def test_huge_edge_count_is_rejected_without_reading_or_allocating(records):
    data = encode_faulty(table(edges=tuple((i * 10, 0) for i in range(records))), edge_count=0xFFFFFFFF)
    assert len(data) == 52 + 8 * records
    tracemalloc.start()
    try:
        status = T.validate(data, V.LIMITS, 4)
        with pytest.raises(T.TableImageError) as e:
            T.decode(data)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert status == "E_EDGE_COUNT" and e.value.status == "E_EDGE_COUNT"
    assert peak < 256 * 1024  # nothing sized by the edge count was built


def test_huge_consistent_image_is_rejected_before_its_records_are_read():
    """An image whose length, edge count and CRC agree, with far more edges than
    max_edges: rule 16 refuses it from the header, as on board, without
    decoding (or allocating per) record."""
    n = 400_000  # 3.2 MB of records
    header = bytearray(encode_faulty(table(edges=()), edge_count=n, image_len=52 + 8 * n)[:48])
    data = bytes(header) + bytes(8 * n)
    data += T.crc32(data).to_bytes(4, "big")
    assert T._format_status(data) == ("OK", "format valid")
    tracemalloc.start()
    try:
        status, reason = T.validation_result(data, V.LIMITS, 4)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert status == "E_TOO_MANY_EDGES" and f"{n} edges" in reason
    assert peak < 256 * 1024  # decoding the records would take tens of MB


def test_inspect_of_a_huge_consistent_image_reads_only_its_header(tmp_path, capsys):
    """The command too: with or without limits, the records of an image no store could hold are not decoded."""
    from jetshape import cli

    n = 400_000
    header = bytearray(encode_faulty(table(edges=()), edge_count=n, image_len=52 + 8 * n)[:48])
    data = bytes(header) + bytes(8 * n)
    data += T.crc32(data).to_bytes(4, "big")
    image = tmp_path / "huge.bin"
    image.write_bytes(data)
    tracemalloc.start()
    try:
        found = T.inspect(data)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert found.image is None and found.edge_count == n and peak < 256 * 1024
    assert cli.main(["inspect", str(image)]) == 0  # the format rules hold; no limits, no capacity rule
    assert f"not decoded        {n} edges" in capsys.readouterr().out


def test_huge_lengths_in_header():
    # image length field at its maximum: the length rule catches it first
    data = encode_faulty(VALID.table, image_len=0xFFFFFFFF, edge_count=0xFFFFFFFF)
    assert T.validate(data, V.LIMITS, 4) == "E_IMAGE_LENGTH"


# --------------------------------------------------------------------------
# Vectors on disk
# --------------------------------------------------------------------------


def test_vectors_written_and_deterministic(tmp_path):
    assert V.main([str(tmp_path / "a")]) == 0
    assert V.main([str(tmp_path / "b")]) == 0
    a = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert a == sorted(p.name for p in (tmp_path / "b").iterdir())
    for name in a:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    lines = [l for l in (tmp_path / "a" / "index.txt").read_text().splitlines()
             if l and not l.startswith("#")]
    assert len(lines) == len(VECTORS)
    assert T.load_limits(tmp_path / "a" / "limits.json") == V.LIMITS
    assert T.load_limits(tmp_path / "a" / "limits_auth.json") == V.LIMITS_AUTH
    key = T.load_key(tmp_path / "a" / "key.toml")
    assert key == V.KEY
    for line in lines:
        name, status, floor, limits_file, file, _desc = line.split("\t")
        data = (tmp_path / "a" / file).read_bytes()
        assert data == BY_NAME[name].data
        limits = T.load_limits(tmp_path / "a" / limits_file)
        assert T.validate(data, limits, int(floor), key) == status
    header = (tmp_path / "a" / "jet_table_vectors.h").read_text()
    for v in VECTORS:
        assert f'"{v.name}", "{v.status}", JET_TABLE_{v.status},' in header


def test_vectors_usage_error(capsys):
    assert V.main([]) == 2
    assert "usage" in capsys.readouterr().err


# --------------------------------------------------------------------------
# write_image (uplink) and jetshape inspect
# --------------------------------------------------------------------------

IDS = dict(spacecraft_id=42, table_id=7, version=5, thruster_config_id=3, tick_rate_hz=1000)


def test_write_image(tmp_path):
    path = tmp_path / "table.bin"
    data = T.write_image(path, V.VALID_EDGES, **IDS)
    assert path.read_bytes() == data == VALID.data
    assert [p.name for p in tmp_path.iterdir()] == ["table.bin"]  # no temp file left


def test_write_image_with_limits_refuses_bad_table_and_keeps_old_file(tmp_path):
    path = tmp_path / "table.bin"
    path.write_bytes(b"old")
    with pytest.raises(T.TableImageError) as e:
        T.write_image(path, ((0, 0x3), (10, 0)), **IDS, limits=V.LIMITS, active_version=4)
    assert e.value.status == "E_OPPOSING_JETS"
    assert path.read_bytes() == b"old"
    assert T.write_image(path, V.VALID_EDGES, **IDS, limits=V.LIMITS, active_version=4) == VALID.data


def test_write_image_is_atomic_when_replace_fails(tmp_path, monkeypatch):
    path = tmp_path / "table.bin"
    path.write_bytes(b"old")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(T.os, "replace", boom)
    with pytest.raises(OSError):
        T.write_image(path, V.VALID_EDGES, **IDS)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["table.bin"]


@pytest.fixture
def vecdir(tmp_path):
    V.write_vectors(tmp_path)
    return tmp_path


def test_inspect_valid(vecdir, capsys):
    rc = cli.main(["inspect", str(vecdir / "valid.bin"), "--limits", str(vecdir / "limits.json"),
                         "--active-version", "4"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "status             OK" in out
    assert "version            5" in out
    assert "0x0000000a  1,3" in out  # edge 3 opens jets 1 and 3


# inspect has no key and checks against limits.json: the vectors that need neither
PLAIN_INVALID = [v for v in VECTORS if v.status != "OK" and not v.needs_key and not v.require_auth]


@pytest.mark.parametrize("vec", PLAIN_INVALID, ids=lambda v: v.name)
def test_inspect_invalid_exits_3_with_reason(vec, vecdir, capsys):
    rc = cli.main(["inspect", str(vecdir / f"{vec.name}.bin"), "--limits",
                         str(vecdir / "limits.json"), "--active-version", str(vec.floor), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 3
    assert doc["valid"] is False and doc["status"] == vec.status and doc["reason"]


def test_inspect_json_valid(vecdir, capsys):
    rc = cli.main(["inspect", str(vecdir / "valid.bin"), "--limits", str(vecdir / "limits.json"),
                         "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and doc["status"] == "OK" and doc["checked"] == "all"
    assert doc["table"]["edges"] == [{"tick": t, "mask": m} for t, m in V.VALID_EDGES]
    assert doc["crc32"] == f"{T.crc32(VALID.data[:-4]):#010x}"


def test_inspect_without_limits_checks_format_only(vecdir, capsys):
    assert cli.main(["inspect", str(vecdir / "wrong_spacecraft.bin"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["checked"] == "format"
    assert cli.main(["inspect", str(vecdir / "crc_flipped.bin")]) == 3
    assert "E_CRC" in capsys.readouterr().out


def test_inspect_toml_limits(vecdir, tmp_path, capsys):
    lim = V.LIMITS
    toml = tmp_path / "limits.toml"
    toml.write_text(
        "[onboard_limits]\n"
        + "".join(f"{k} = {json.dumps(v)}\n" for k, v in lim.to_dict().items()))
    assert cli.main(["inspect", str(vecdir / "opposing_jets.bin"), "--limits", str(toml),
                           "--active-version", "4"]) == 3
    assert "E_OPPOSING_JETS" in capsys.readouterr().out


def test_inspect_usage_errors(vecdir, tmp_path, capsys):
    for usage in ([], [str(vecdir / "valid.bin"), "--bogus"]):
        with pytest.raises(SystemExit) as e:
            cli.main(["inspect", *usage])
        assert e.value.code == 2
    assert cli.main(["inspect", str(tmp_path / "missing.bin")]) == 2
    bad = tmp_path / "bad.json"
    bad.write_text('{"spacecraft_id": 1}')
    assert cli.main(["inspect", str(vecdir / "valid.bin"), "--limits", str(bad)]) == 2
    capsys.readouterr()


# --------------------------------------------------------------------------
# Python <-> C: same bytes, same statuses
# --------------------------------------------------------------------------


def _c_encode(tool: CTool, out, img: T.TableImage) -> bytes:
    tool.run("encode", out, img.spacecraft_id, img.table_id, img.version, img.thruster_config_id,
             img.tick_rate_hz, img.duration_ticks, *[f"{t}:{m}" for t, m in img.edges])
    if img.format_major == T.FORMAT_V2:
        assert img.key_id == V.KEY.key_id
        tool.run("sign", out, out)
    return out.read_bytes()


def test_c_encoder_is_byte_identical(c_tool, tmp_path):
    rng = random.Random(99)
    cases = [v.table for v in VECTORS if v.table is not None]
    for _ in range(60):
        n = rng.randrange(0, 30)
        ticks = sorted(rng.sample(range(2**32), n))
        cases.append(T.TableImage(
            spacecraft_id=rng.randrange(2**32), table_id=rng.randrange(2**32),
            version=rng.randrange(2**32), thruster_config_id=rng.randrange(2**32),
            tick_rate_hz=rng.randrange(2**32), edges=tuple((t, rng.randrange(2**32)) for t in ticks),
            duration_ticks=rng.randrange(2**32),
            **(dict(format_major=T.FORMAT_V2, key_id=V.KEY.key_id) if rng.random() < 0.5 else {})))
    if not c_tool.auth:
        cases = [c for c in cases if c.format_major == T.FORMAT_V1]
    assert sum(c.format_major == T.FORMAT_V2 for c in cases) >= (20 if c_tool.auth else 0)
    for i, img in enumerate(cases):
        c_bytes = _c_encode(c_tool, tmp_path / f"c{i}.bin", img)
        assert c_bytes == T.encode(img, V.KEY), i
        assert T.decode(c_bytes) == img


def _random_table(rng: random.Random, auth: bool) -> bytes:
    """A CRC-correct image that breaks any of rules 9-20, or none; v2 (mostly with the test key) if auth."""
    masks = [0, 0, 0x1, 0x2, 0x4, 0x8, 0x5, 0xA, 0x3, 0xC, 0x9, 0x10, 0x80000000]
    n = rng.choice([0, 1, 2, 3, 5, 8, 16, 17])
    tick, edges = rng.randrange(0, 3), []
    for i in range(n):
        edges.append((tick, rng.choice(masks)))
        tick += rng.choice([0, 1, 3, 4, 5, 6, 20]) if rng.random() < 0.1 else rng.choice([4, 5, 6, 30])
    if edges and rng.random() < 0.8:
        edges[-1] = (edges[-1][0], 0)
    if rng.random() < 0.03:
        edges = [(60001 + t, m) for t, m in edges]
    img = table(edges=tuple(edges),
                version=rng.choice([3, 4, 5, 6, 2**32 - 1]),
                spacecraft_id=rng.choice([42] * 20 + [43]),
                table_id=rng.choice([7] * 20 + [8]),
                thruster_config_id=rng.choice([3] * 20 + [2]),
                tick_rate_hz=rng.choice([1000] * 20 + [999]))
    if rng.random() < 0.1:
        img = replace(img, duration_ticks=img.duration_ticks + rng.choice([-1, 1]) if img.duration_ticks else 1)
    if auth and rng.random() < 0.5:
        key = rng.choice([V.KEY] * 8 + [V.OTHER_KEY, V.WRONG_SECRET])
        return T.encode(replace(img, format_major=T.FORMAT_V2, key_id=key.key_id), key)
    return T.encode(img)


def _resign(data: bytes) -> bytes:
    """A v2 image's MAC (with the test key) and CRC made consistent with its bytes."""
    body = data[:-T.MAC_LEN - T.CRC_LEN]
    return V._recrc(body + V.KEY.mac(body) + data[-T.CRC_LEN:])


def _mutate(rng: random.Random, data: bytes) -> bytes:
    b = bytearray(data)
    kind = rng.randrange(6)
    if kind == 0 and b:  # random bit flips
        for _ in range(rng.randrange(1, 4)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
    elif kind == 1:  # truncate or extend
        b = b[:rng.randrange(len(b) + 1)] if rng.random() < 0.5 else b + bytes(rng.randrange(1, 9))
    elif kind == 2 and len(b) >= 52:  # header field set, CRC fixed
        off = rng.choice([4, 6, 8, 10, 12, 40, 44])
        width = 2 if off in (4, 6, 8, 10) else 4
        b[off:off + width] = rng.choice([0, 1, 2, 0xFF, 0xFFFFFFFF]).to_bytes(8, "big")[-width:]
        b = bytearray(V._recrc(bytes(b)))
    elif kind == 3 and len(b) > 56:  # record byte set, CRC fixed
        i = rng.randrange(48, len(b) - 4)
        b[i] = rng.randrange(256)
        b = bytearray(V._recrc(bytes(b)))
    elif kind == 4:
        b = bytearray(rng.randbytes(rng.randrange(0, 80)))
    elif kind == 5 and len(b) > 88 and b[4:6] == b"\x00\x02":  # v2 record byte set, MAC and CRC fixed
        i = rng.randrange(48, len(b) - 36)
        b[i] = rng.randrange(256)
        b = bytearray(_resign(bytes(b)))
    return bytes(b)


def test_c_and_python_validators_agree(c_tool, tmp_path):
    rng = random.Random(2024)
    key = V.KEY if c_tool.auth else None  # what the C tool holds
    images = [v.data for v in VECTORS]
    for _ in range(1500):
        images.append(_random_table(rng, c_tool.auth))
    for _ in range(1500):
        images.append(_mutate(rng, rng.choice(images[:len(VECTORS)] + images[-50:])))
    files = []
    for i, data in enumerate(images):
        p = tmp_path / f"{i}.bin"
        p.write_bytes(data)
        files.append(p)
    seen = set()
    for floor, limits, flag in ((0, V.LIMITS, ()), (4, V.LIMITS, ()), (4, V.LIMITS_AUTH, ("--require-auth",))):
        out = c_tool.run("validate", floor, *flag, *files).split()
        assert len(out) == len(images)
        py = [T.validate(d, limits, floor, key) for d in images]
        mismatches = [(i, c, p) for i, (c, p) in enumerate(zip(out, py)) if c != p]
        assert not mismatches, mismatches[:10]
        seen |= set(py)
    # the random images reach every rule (the MAC rule only where the C tool holds the key)
    expected = set(T.VALIDATION_STATUSES) - {"E_NULL", "E_LIMITS"} - (set() if c_tool.auth else {"E_MAC"})
    assert expected <= seen, expected - seen


def test_documented_example_bytes():
    doc = (ROOT / "docs" / "table-format.md").read_text()
    table_ = T.TableImage(spacecraft_id=42, table_id=7, version=5, thruster_config_id=3,
                          tick_rate_hz=1000, edges=((0, 0x1), (100, 0x0)))
    blocks = doc.split("### Example", 1)[1].split("```")
    for block, img in ((blocks[1], T.encode(table_)),
                       (blocks[3], T.encode(replace(table_, format_major=2, key_id=9), V.KEY))):
        hexdigits = "".join(line.split("  ")[0].replace(" ", "") for line in block.strip().splitlines())
        assert bytes.fromhex(hexdigits) == img
    assert V.KEY.secret.hex() in doc and V.KEY.secret == hashlib.sha256(
        b"jetshape public test key - never a flight key").digest()
