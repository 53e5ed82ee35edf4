"""Property tests of the spec parser: generated TOML documents and bytes never raise
anything but SpecError, whose path names a key (or the file, for text that is not
TOML), and the command line answers them with one line, exit 2 and no output."""
import contextlib
import io
import json
import math
import re
import tempfile
import tomllib
from datetime import datetime
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jetshape import cli
from jetshape.model import spec as spec_mod
from jetshape.util.errors import SpecError
from conftest import EXAMPLES

EXAMPLE_FILES = sorted(EXAMPLES.glob("*.toml"))
EXAMPLE_DOCS = [tomllib.loads(p.read_text()) for p in EXAMPLE_FILES]
# Repeatable in CI: derandomized, no example database written into the checkout.
PROPERTY = settings(max_examples=300, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

# ------------------------------------------------------------- generated values

EDGES = [0, -0.0, 5e-324, 1e-300, 1e-9, 0.1, 1.0, 10.0, 1e9, 1.0000001e9, 1e308, 2**31 - 1, 2**32, -(2**63), 10**400]
numbers = st.one_of(st.floats(), st.integers(-(10**30), 10**30), st.sampled_from(EDGES))
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=12), st.datetimes(datetime(1, 1, 1), datetime(9999, 1, 1)))
keys = st.one_of(st.sampled_from(sorted({k for f in spec_mod.SCHEMA.values() for k in f}) + ["mode", "x"]),
                 st.text(min_size=1, max_size=60))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=5) | st.dictionaries(keys, inner, max_size=3),
                      max_leaves=12)


def toml_string(text: str) -> str:
    """A TOML basic string: quote and backslash escaped, control characters as \\uXXXX."""
    def char(c):
        if c in '"\\':
            return "\\" + c
        return f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else c
    return '"' + "".join(char(c) for c in text) + '"'


def toml_value(v) -> str:
    """One TOML value, inline (arrays and inline tables nest as deep as v does)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, datetime):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_string(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_text(doc: dict) -> str:
    lines = []
    for section, table in doc.items():
        if isinstance(table, dict):
            lines.append(f"[{toml_string(section)}]")
            lines += [f"{toml_string(k)} = {toml_value(v)}" for k, v in table.items()]
        else:
            lines.insert(0, f"{toml_string(section)} = {toml_value(table)}")
    return "\n".join(lines) + "\n"


SCALES = [5e-324, 1e-300, 1e-30, 1e-12, 1e-9, 1e-6, 1e6, 1e9, 1e12, 1e30, 1e300, 1e308]


def _floats(v) -> bool:
    if isinstance(v, list):
        return bool(v) and all(_floats(x) for x in v)
    return isinstance(v, float)


def _scaled(v, factor):
    return [_scaled(x, factor) for x in v] if isinstance(v, list) else v * factor


@st.composite
def documents(draw, actions=("replace", "replace", "remove", "add", "scale")) -> dict:
    """An example spec with one to four keys replaced, removed, added or scaled."""
    doc = json.loads(json.dumps(draw(st.sampled_from(EXAMPLE_DOCS))))
    for _ in range(draw(st.integers(1, 4))):
        action = draw(st.sampled_from(actions))
        section = draw(st.sampled_from(sorted(doc) + (["plants", "timing", "onboard"] if action == "add" else [])))
        table = doc.setdefault(section, {})
        if not isinstance(table, dict):
            continue
        scalable = sorted(k for k, v in table.items() if _floats(v))
        if action == "scale" and scalable:
            # every number of one key times one factor: a rigid move stays rigid, a chain a chain
            key, factor = draw(st.sampled_from(scalable)), draw(st.sampled_from(SCALES) | st.floats(1e-12, 1e12))
            table[key] = _scaled(table[key], factor)
        elif action == "remove" and table:
            del table[draw(st.sampled_from(sorted(table)))]
        elif action == "replace" and table:
            key = draw(st.sampled_from(sorted(table)))
            old = table[key]
            if isinstance(old, list) and old and draw(st.booleans()):
                old[draw(st.integers(0, len(old) - 1))] = draw(values)  # one bad entry in a good list
            else:
                table[key] = draw(values)
        elif action == "add":
            table[draw(keys)] = draw(values)
    return doc


@st.composite
def corrupted_texts(draw) -> bytes:
    """An example spec's bytes with a few bytes replaced or inserted, or a value nested deep."""
    data = bytearray(draw(st.sampled_from(EXAMPLE_FILES)).read_bytes())
    if draw(st.booleans()):
        depth = draw(st.integers(1, 3000))
        at = draw(st.sampled_from([m.end() for m in re.finditer(rb"= ", bytes(data))]))
        data[at:at] = b"[" * depth + b"]" * depth + b", "
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(data)))
        new = draw(st.binary(min_size=1, max_size=4))
        if draw(st.booleans()):
            data[at:at + len(new)] = new
        else:
            data[at:at] = new
    return bytes(data)


# ------------------------------------------------------------------ the property


def _names_a_key(path: str, top_keys, file: Path) -> bool:
    """SpecError.path is a dotted key path of the document or schema, or starts with the file."""
    if path.startswith(str(file)):
        return True
    if any(len(k) > 48 and path.startswith(k[:45]) for k in top_keys):  # a long unknown key, cut
        return True
    candidates = set(spec_mod.SCHEMA) | set(top_keys)
    return any(path == c or path.startswith(c + ".") or path.startswith(c + "[") for c in candidates)


def _command(argv) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = cli.main(argv)
        except SystemExit as e:
            rc = e.code
    return rc, err.getvalue()


def check(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        file = tmp / "spec.toml"
        file.write_bytes(data)
        try:
            top_keys = list(tomllib.loads(data.decode("utf-8")))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError, ValueError):
            top_keys = []
        try:
            spec = spec_mod.load(file)  # anything but SpecError fails the test
        except SpecError as e:
            message = str(e)
            assert "\n" not in message and len(message) < 1000, message
            assert _names_a_key(e.path, top_keys, file), message
            if e.path == str(file):  # the file as a whole: TOML syntax or size
                assert re.search(r"line \d+|larger than", message), message
            # The command line: exit 2, one line naming the same key, nothing written.
            for argv in (["solve", str(file), "--json", "-o", str(tmp / "s.json")],
                         ["generate", str(file), "-o", str(tmp / "gen")]):
                rc, err = _command(argv)
                # A renamed key (an added `band` in [timing]) warns once before the error.
                err = "".join(line for line in err.splitlines(keepends=True)
                              if not re.fullmatch(r"jetshape: warning: \S+ is deprecated: .*\n", line))
                assert rc == 2 and err == f"jetshape: spec error: {message}\n", (argv, err)
            assert sorted(p.name for p in tmp.iterdir()) == ["spec.toml"]
        else:
            assert re.fullmatch(r"[0-9a-f]{64}", spec.sha256)
            assert spec.plant.n_inputs == (1 if spec.actuator == "two-sided" else 2)
            _rigid_bang_bang_is_finite(spec.plant)


def _rigid_bang_bang_is_finite(plant) -> None:
    """A spec that parses gives the solver finite numbers: the rigid bang-bang of its move
    (2 sqrt(|D / phi|), switching halfway), simulated exactly, ends finite and on target."""
    from jetshape.model import response

    gain = plant.rigid_gain[0]
    t = 2 * math.sqrt(abs(plant.rigid_target / gain))
    sign = math.copysign(1.0, plant.rigid_target / gain)
    levels = np.zeros((3, plant.n_inputs))
    levels[0, 0], levels[1, 0] = sign, -sign
    times = np.array([0.0, t / 2, t])
    pos, vel = response.rigid_error(plant, times, levels)
    amplitude = response.residual_amplitude(plant, times, levels) if plant.n_flex else np.zeros(0)
    assert math.isfinite(t) and np.all(np.isfinite(amplitude)), (t, amplitude)
    assert abs(pos) <= 1e-6 * abs(plant.rigid_target) and abs(vel) * t <= 1e-6 * abs(plant.rigid_target), (pos, vel)


@PROPERTY
@given(documents())
def test_generated_documents_are_parsed_or_refused_naming_a_key(doc):
    check(toml_text(doc).encode())


@PROPERTY
@given(documents(actions=("scale",)))
def test_scaled_documents_are_parsed_or_refused_naming_a_key(doc):
    # Mostly well-formed specs whose numbers span the float range: these reach the numerics.
    check(toml_text(doc).encode())


@PROPERTY
@given(corrupted_texts())
def test_corrupted_files_are_parsed_or_refused_naming_a_key(data):
    check(data)
