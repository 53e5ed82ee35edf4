"""Property tests of the table image and of the flight path that plays it.

Generated images (mostly near-valid for the vectors' limits, so that every
rule is reached) and arbitrary bytes. The invariants:
- encode/decode: a round trip gives the image back, byte for byte the same
  image each time; decode of any bytes gives an image or a TableImageError
  naming a documented status, never another exception;
- validation: any bytes get a documented status; an image that passes keeps
  every on-board rule, read here from its records alone;
- the flight path in C (store stage -> activate -> jet_table_start ->
  jet_scheduler_tick, host_tests/test_table_tool.c `play`) returns the
  status the Python validator gives, fires nothing for an image that fails,
  and for one that passes plays the masks of the reference model below at
  every call: opposing jets never open together, all jets are off once the
  last edge is reached.
"""
from __future__ import annotations

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from jetshape.schedule import pulses
from jetshape.image import table as T
from jetshape_testing import vectors as V

PROPERTY = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
L = V.LIMITS
U32 = st.integers(0, 2**32 - 1)
WRAP = 2**32

# ------------------------------------------------------------------ strategies

good_masks = st.sampled_from((0,) + L.allowed_masks)
bad_masks = st.sampled_from([0x3, 0xC, 0x9, 0x10, 0x80000000])
good_gaps = st.integers(L.min_on_ticks, 80)
short_gaps = st.integers(1, L.min_on_ticks - 1)


@st.composite
def edge_lists(draw, max_edges=L.max_edges + 1):
    """Strictly increasing ticks from 0 (1 when flawed), ending closed; one in four lists with a flaw."""
    n = draw(st.integers(1, max_edges))
    flawed = draw(st.integers(0, 3)) == 0
    tick, edges = 0, []
    for _ in range(n):
        bad = flawed and draw(st.integers(0, 4)) == 0
        edges.append((tick, draw(bad_masks if bad else good_masks)))
        tick += draw(short_gaps if bad and draw(st.booleans()) else good_gaps)
    if not (flawed and draw(st.booleans())):
        edges[-1] = (edges[-1][0], 0)
    if flawed and draw(st.integers(0, 4)) == 0:
        edges = [(t + 1, m) for t, m in edges]
    return tuple(edges)


@st.composite
def near_valid_images(draw) -> T.TableImage:
    """The vectors' identity mostly; each field sometimes off by one."""
    def usually(value, other):
        return draw(st.sampled_from([value] * 9 + [other]))

    edges = draw(edge_lists())
    img = T.TableImage(
        spacecraft_id=usually(L.spacecraft_id, L.spacecraft_id + 1),
        table_id=usually(L.table_id, L.table_id + 1),
        version=draw(st.integers(1, 9) | st.just(2**32 - 1)),
        thruster_config_id=usually(L.thruster_config_id, 0),
        tick_rate_hz=usually(L.tick_rate_hz, L.tick_rate_hz - 1),
        edges=edges,
        duration_ticks=usually(edges[-1][0], edges[-1][0] + 1))
    return img


@st.composite
def any_images(draw) -> T.TableImage:
    """Every field anywhere in its range, v1 or v2."""
    n = draw(st.integers(0, 20))
    ticks = sorted(draw(st.sets(U32, min_size=n, max_size=n)))
    signed = draw(st.booleans())
    return T.TableImage(
        spacecraft_id=draw(U32), table_id=draw(U32), version=draw(U32), thruster_config_id=draw(U32),
        tick_rate_hz=draw(U32), edges=tuple((t, draw(U32)) for t in ticks), duration_ticks=draw(U32),
        **(dict(format_major=T.FORMAT_V2, key_id=V.KEY.key_id) if signed else {}))


@st.composite
def damaged(draw, images=near_valid_images()) -> bytes:
    """An encoded image with a byte changed, cut short or extended, CRC fixed or not."""
    data = bytearray(T.encode(draw(images)))
    kind = draw(st.integers(0, 3))
    if kind == 0:
        i = draw(st.integers(0, len(data) - 1))
        data[i] ^= draw(st.integers(1, 255))
    elif kind == 1:
        data = data[:draw(st.integers(0, len(data) - 1))]
    elif kind == 2:
        data += bytes(draw(st.integers(1, 16)))
    else:
        i = draw(st.integers(0, len(data) - 5))
        data[i] = draw(st.integers(0, 255))
        data = bytearray(V._recrc(bytes(data)))
    return bytes(data)


byte_strings = st.binary(max_size=T.HEADER_LEN + 24 * T.RECORD_LEN) | damaged()

# ------------------------------------------------------------------ the codec


@PROPERTY
@given(any_images())
def test_encode_decode_round_trip(img):
    data = T.encode(img, V.KEY)
    assert T.encode(img, V.KEY) == data
    assert T.decode(data) == img
    trailer = T.CRC_LEN + (T.MAC_LEN if img.authenticated else 0)
    assert len(data) == T.HEADER_LEN + T.RECORD_LEN * len(img.edges) + trailer


@PROPERTY
@given(byte_strings)
def test_any_bytes_decode_to_an_image_or_a_named_rule(data):
    try:
        img = T.decode(data)
    except T.TableImageError as e:
        assert e.status in T.VALIDATION_STATUSES
    else:
        assert T.encode(img, V.KEY if img.authenticated else None)[:-T.CRC_LEN] == data[:-T.CRC_LEN]
    status, reason = T.validation_result(data, L, V.FLOOR)
    assert status in T.VALIDATION_STATUSES and reason


@PROPERTY
@given(near_valid_images() | any_images())
def test_a_valid_image_keeps_every_on_board_rule(img):
    data = T.encode(img, V.KEY)
    status, _ = T.validation_result(data, L, 0, V.KEY)
    if status != "OK":
        return
    edges = T.decode(data).edges
    assert 0 < len(edges) <= L.max_edges and edges[-1][1] == 0
    assert all(a[0] < b[0] for a, b in zip(edges, edges[1:]))
    assert edges[-1][0] <= L.max_duration_ticks
    assert all(m == 0 or m in L.allowed_masks for _, m in edges)
    tracker = pulses.PulseTracker(L.jet_count, L.min_on_ticks, L.min_off_ticks)
    for tick, mask in edges:
        assert not any(mask >> a & 1 and mask >> b & 1 for a, b in L.forbidden_pairs)
        assert tracker.step(tick, mask) is None

# ------------------------------------------------------------------ the flight path, C against Python


def model_play(edges, start: int, nows) -> tuple[list[int], str]:
    """jet_scheduler.h's contract for calls in time order: the mask of the last edge
    reached at (now - start) mod 2^32; 0, DONE, from the last edge on."""
    mask, reached = 0, 0
    out = []
    for now in nows:
        elapsed = (now - start) % WRAP
        while reached < len(edges) and edges[reached][0] <= elapsed:
            mask = edges[reached][1]
            reached += 1
        out.append(mask)
    return out, "DONE" if reached == len(edges) else "RUNNING"


@st.composite
def plays(draw):
    """(image bytes, start tick, call ticks in time order): intact or damaged, across the 2^32 wrap."""
    img = draw(near_valid_images())
    data = draw(st.sampled_from([T.encode(img)] * 4 + [draw(damaged(st.just(img)))]))
    start = draw(U32 | st.sampled_from([0, WRAP - 1, WRAP - 50]))
    end = img.edges[-1][0]
    offsets = sorted(draw(st.lists(st.integers(0, end + 10), min_size=1, max_size=30)))
    if draw(st.booleans()):
        offsets.append(end + draw(st.integers(0, 5)))
    return data, start, [(start + k) % WRAP for k in offsets]


@settings(PROPERTY, max_examples=60)
@given(st.lists(plays(), min_size=1, max_size=8))
def test_c_flight_path_plays_what_python_validates_and_nothing_else(c_tool, tmp_path, cases):
    for i, (data, start, nows) in enumerate(cases):
        path = tmp_path / f"play{i}.bin"
        path.write_bytes(data)
        status, *masks, state = c_tool.run("play", path, start, *nows).split()
        expected, _ = T.validation_result(data, L, 0)
        event(f"status {expected}")
        assert status == expected
        masks = [int(m) for m in masks]
        if status != "OK":
            assert set(masks) == {0} and state == "IDLE"
            continue
        want, want_state = model_play(T.decode(data).edges, start, nows)
        assert (masks, state) == (want, want_state)
        event(f"played to {state}")
        assert not any(m >> a & 1 and m >> b & 1 for m in masks for a, b in L.forbidden_pairs)
        if state == "DONE":
            assert masks[-1] == 0
