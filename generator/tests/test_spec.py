"""Bad specs: exit status 2, a message naming the key path and what is allowed, no output left."""
import copy
import json
import math
import re
import tomllib

import pytest

from jetshape import cli
from jetshape.model import spec as spec_mod
from conftest import EXAMPLES, ROOT

BASE = tomllib.loads((EXAMPLES / "paper_case1.toml").read_text())
PAIR = tomllib.loads((EXAMPLES / "paper_case2.toml").read_text())
MODAL = {
    "plant": {"form": "modal", "rigid_gain": 0.5, "mode": [{"omega": 1.4142135623730951, "gain": 0.5}]},
    "actuator": {"type": "two-sided"},
    "maneuver": {"rigid_displacement": 1.0},
}


def edit(base, path, value):
    doc = copy.deepcopy(base)
    *parents, last = path
    node = doc
    for key in parents:
        node = node.setdefault(key, {}) if isinstance(key, str) else node[key]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return doc


DELETE = object()

# (document, key path the message must name, words that say what is allowed)
BAD = [
    (edit(BASE, ["plant", "form"], "beam"), "plant.form", "one of 'chain', 'matrices', 'modal'"),
    (edit(BASE, ["plant", "masses"], [1.0, -1.0]), "plant.masses[1]", ">= 1e-09 and <= 1e+09"),
    (edit(BASE, ["plant", "masses"], [1.0, "heavy"]), "plant.masses[1]", "finite number"),
    (edit(BASE, ["plant", "springs"], [1.0, 2.0]), "plant.springs", "len(masses) - 1 = 1"),
    (edit(BASE, ["plant", "mass"], [1.0]), "plant.mass", "unknown key; allowed:"),
    (edit(BASE, ["plants"], {}), "plants", "unknown section; allowed:"),
    (edit(BASE, ["maneuver"], DELETE), "maneuver", "required"),
    (edit(BASE, ["actuator", "type"], "three-sided"), "actuator.type", "'two-sided', 'one-sided-pair'"),
    (edit(BASE, ["actuator", "body"], 3), "actuator.body", "1..2"),
    (edit(BASE, ["actuator", "body"], DELETE), "actuator.body", "required"),
    (edit(PAIR, ["actuator", "bodies"], [1]), "actuator.bodies", "must list 2 bodies"),
    (edit(BASE, ["maneuver", "final_position"], [1.0, 2.0]), "maneuver.final_position", "rigid-body motion"),
    (edit(BASE, ["maneuver", "final_position"], [1.0]), "maneuver.final_position", "one position per body (2"),
    (edit(BASE, ["maneuver", "final_position"], [0.0, 0.0]), "maneuver", "zero rigid displacement"),
    (edit(BASE, ["robustness", "order"], 5), "robustness.order", "<= 4"),
    (edit(BASE, ["robustness", "order"], 1.5), "robustness.order", "integer"),
    (edit(BASE, ["robustness", "order"], [1, 1]), "robustness.order", "one order per flexible mode (1"),
    (edit(BASE, ["plant", "zeta"], [1.0]), "plant.zeta[0]", ">= 0 and <= 0.99"),
    (edit(BASE, ["plant", "zeta"], [-0.01]), "plant.zeta[0]", ">= 0 and <= 0.99"),
    (edit(BASE, ["plant", "zeta"], [0.02, 0.02]), "plant.zeta", "one damping ratio per flexible mode (1)"),
    (edit(BASE, ["solver"], {"seeds": 0}), "solver.seeds", ">= 8"),
    (edit(BASE, ["solver"], {"pulses_per_jet": 2}), "solver.pulses_per_jet", "only for a one-sided-pair"),
    (
        {"plant": {"form": "matrices", "M": [[1, 0], [0, 1]], "K": [[1, -1], [-2, 1]], "G": [[1], [0]]},
         "actuator": {"type": "two-sided"}, "maneuver": {"final_position": [1, 1]}},
        "plant.K", "symmetric",
    ),
    (
        {"plant": {"form": "matrices", "M": [[1, 0], [0, 1]], "K": [[0, 0], [0, 0]], "G": [[1], [0]]},
         "actuator": {"type": "two-sided"}, "maneuver": {"final_position": [1, 1]}},
        "plant", "exactly one",
    ),
    (edit(MODAL, ["plant", "mode", 0, "gain"], [0.5, 0.5]), "plant.mode[0].gain", "1 gain(s)"),
    (edit(MODAL, ["plant", "mode", 0, "omega"], -1.0), "plant.mode[0].omega", ">= 1e-09"),
    (edit(MODAL, ["plant", "mode", 0, "zeta"], 1.5), "plant.mode[0].zeta", ">= 0 and <= 0.99"),
    (edit(MODAL, ["maneuver"], {"final_position": [1.0]}), "maneuver.final_position", "not allowed"),
    (edit(BASE, ["maneuver", "unit"], "inch"), "maneuver.unit", "one of 'rad', 'deg', 'm'"),
    (edit(edit(BASE, ["maneuver", "unit"], "deg"), ["maneuver", "final_position"], [400.0, 400.0]),
     "maneuver.final_position[0]", "allow_multi_revolution = true"),
    (edit(edit(BASE, ["maneuver", "unit"], "rad"), ["maneuver", "final_position"], [30.0, 30.0]),
     "maneuver.final_position[0]", "within one revolution"),
    (edit(BASE, ["maneuver", "allow_multi_revolution"], True), "maneuver.allow_multi_revolution", "only with maneuver.unit"),
    (edit(MODAL, ["maneuver", "unit"], "rad"), "maneuver.unit", "not allowed for form = 'modal'"),
    (edit(BASE, ["plant", "names"], ["hub"]), "plant.names", "one name per body or coordinate (2"),
    (edit(BASE, ["plant", "names"], ["hub", "HUB"]), "plant.names", "distinct"),
]


@pytest.mark.parametrize("doc, path, allowed", BAD, ids=[b[1] + ":" + b[2][:20] for b in BAD])
def test_bad_spec_exits_2_names_key_and_leaves_nothing(tmp_path, capsys, doc, path, allowed):
    spec_file = tmp_path / "bad.toml"
    spec_file.write_text(_to_toml(doc))
    out = tmp_path / "out.json"
    assert cli.main(["solve", str(spec_file), "--json", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"spec error: {path}:" in err or f"spec error: {path} " in err, err
    assert allowed in err, err
    assert list(tmp_path.iterdir()) == [spec_file]


def test_at_least_twelve_kinds():
    assert len({b[1] for b in BAD}) >= 12


def test_not_toml_and_missing_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\nform = 1")
    assert cli.main(["solve", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    assert cli.main(["solve", str(tmp_path / "missing.toml")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_every_schema_key_is_documented():
    doc = (ROOT / "docs" / "spec.md").read_text()
    for section, fields in spec_mod.SCHEMA.items():
        heading = f"[[{section}]]" if section == "plant.mode" else f"[{section}]"
        assert heading in doc, section
        for key in fields:
            assert re.search(rf"\| `{re.escape(key)}` \|", doc), f"{section}.{key} missing in docs/spec.md"


def test_hash_ignores_formatting_not_content(tmp_path):
    a = spec_mod.load(EXAMPLES / "paper_case1.toml")
    text = (EXAMPLES / "paper_case1.toml").read_text()
    reformatted = tmp_path / "b.toml"
    reformatted.write_text("# another comment\n" + text.replace(" = ", "="))
    assert spec_mod.load(reformatted).sha256 == a.sha256
    moved = tmp_path / "c.toml"
    moved.write_text(text.replace("final_position = [1.0, 1.0]", "final_position = [2.0, 2.0]"))
    assert spec_mod.load(moved).sha256 != a.sha256


def _to_toml(doc) -> str:
    """Minimal TOML writer for the test documents (tables, arrays of tables, scalars, lists)."""
    lines = []

    def value(v):
        if isinstance(v, str):
            return '"' + v + '"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    def table(name, t):
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict) and not _is_table_array(v)}
        lines.append(f"[{name}]")
        lines.extend(f"{k} = {value(v)}" for k, v in scalars.items())
        for k, v in t.items():
            if isinstance(v, dict):
                table(f"{name}.{k}", v)
            elif _is_table_array(v):
                for item in v:
                    lines.append(f"[[{name}.{k}]]")
                    lines.extend(f"{kk} = {value(vv)}" for kk, vv in item.items())

    for name, t in doc.items():
        table(name, t)
    return "\n".join(lines) + "\n"


def _is_table_array(v):
    return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)


# --------------------------------------------------------- hostile files


def _solve_exits_2(tmp_path, capsys, content: bytes, key: str, words: str):
    spec_file = tmp_path / "hostile.toml"
    spec_file.write_bytes(content)
    out = tmp_path / "out.json"
    assert cli.main(["solve", str(spec_file), "--json", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and key in err and words in err, err
    assert list(tmp_path.iterdir()) == [spec_file]
    return err


def test_a_spec_that_is_not_utf8_names_the_key_and_line(tmp_path, capsys):
    text = (EXAMPLES / "paper_case1.toml").read_bytes().replace(b"masses = [1.0, 1.0]", b"masses = [1.0, 1.0] # \xff\xfe kg")
    _solve_exits_2(tmp_path, capsys, text, "plant.masses", "not UTF-8 text: byte 0xff on line")


def test_arrays_nested_too_deeply_to_parse_name_the_key(tmp_path, capsys):
    text = (EXAMPLES / "paper_case1.toml").read_text().replace("springs = [1.0]", "springs = " + "[" * 5000 + "]" * 5000)
    _solve_exits_2(tmp_path, capsys, text.encode(), "plant.springs", "nested too deeply")


def test_an_integer_too_long_to_read_names_the_key(tmp_path, capsys):
    text = (EXAMPLES / "paper_case1.toml").read_text().replace("final_position = [1.0, 1.0]", "final_position = [1" + "0" * 5000 + "]")
    _solve_exits_2(tmp_path, capsys, text.encode(), "maneuver.final_position", "cannot read")


def test_a_spec_larger_than_4_mib_is_refused(tmp_path, capsys):
    text = (EXAMPLES / "paper_case1.toml").read_bytes() + b"#" * (4 << 20)
    _solve_exits_2(tmp_path, capsys, text, "hostile.toml", "larger than 4 MiB")


def test_messages_quote_values_cut_to_a_line(tmp_path, capsys):
    text = (EXAMPLES / "paper_case1.toml").read_text().replace('type = "two-sided"', "type = [" + "1, " * 100000 + "1]")
    err = _solve_exits_2(tmp_path, capsys, text.encode(), "actuator.type", "one of 'two-sided'")
    assert len(err) < 300, err


# ----------------------------------------------------- numeric envelope

HUGE = [
    (edit(BASE, ["maneuver", "final_position"], [1e308, 1e308]), "maneuver.final_position[0]", "<= 1e+09"),
    (edit(BASE, ["maneuver", "final_position"], [10**400, 10**400]), "maneuver.final_position[0]", "finite number"),
    (edit(BASE, ["plant", "masses"], [1e-30, 1e-30]), "plant.masses[0]", ">= 1e-09"),
    (edit(BASE, ["plant", "springs"], [1e300]), "plant.springs[0]", "<= 1e+09"),
    (edit(MODAL, ["plant", "mode", 0, "omega"], 5e-324), "plant.mode[0].omega", ">= 1e-09"),
    (edit(MODAL, ["plant", "mode", 0, "gain"], -1e300), "plant.mode[0].gain", ">= -1e+09"),
    (edit(MODAL, ["maneuver", "rigid_displacement"], 1e300), "maneuver.rigid_displacement", "<= 1e+09"),
    (edit(BASE, ["timing", "rounding_band"], [5e-324, 10.0]), "timing.rounding_band[0]", ">= 0.1"),
    (edit(BASE, ["timing", "max_residual_vibration"], 0.0), "timing.max_residual_vibration", "> 0"),
]


@pytest.mark.parametrize("doc, path, allowed", HUGE, ids=[h[1] + ":" + h[2] for h in HUGE])
def test_numbers_that_would_overflow_exit_2_naming_the_key(tmp_path, capsys, doc, path, allowed):
    test_bad_spec_exits_2_names_key_and_leaves_nothing(tmp_path, capsys, doc, path, allowed)


def _modal(gain, displacement, omega):
    doc = edit(MODAL, ["plant", "rigid_gain"], gain)
    doc = edit(doc, ["plant", "mode", 0, "omega"], omega)
    return edit(doc, ["maneuver", "rigid_displacement"], displacement)


# (rigid gain, move, omega): t_r = 2 sqrt(|move / gain|) and omega t_r, worked out by hand
OUTSIDE = [
    (1e9, 1e-9, 1.0, "lasts 2e-09 s"),  # t_r = 2e-9 s < 1e-6 s
    (5e-324, 1.0, 1.0, "lasts inf s"),  # t_r overflows
    (1e-9, 1e9, 1.0, "lasts 2e+09 s"),  # t_r = 2e9 s > 1e7 s
    (0.5, 2e6, 3.0, "fastest excited mode"),  # t_r = 4000 s, omega t_r = 12000 > 1e4
]


@pytest.mark.parametrize("gain, displacement, omega, words", OUTSIDE, ids=[o[3] for o in OUTSIDE])
def test_moves_outside_the_solvers_time_scale_name_the_move(tmp_path, capsys, gain, displacement, omega, words):
    doc = _modal(gain, displacement, omega)
    test_bad_spec_exits_2_names_key_and_leaves_nothing(tmp_path, capsys, doc, "maneuver.rigid_displacement", words)


def test_the_time_scale_checks_pass_inside_the_envelope():
    # t_r = 4000 s, omega t_r = 1.414 * 4000 = 5657 rad
    assert spec_mod.parse(_modal(0.5, 2e6, 1.4142135623730951)).plant.rigid_target == 2e6


# ----------------------------------------------------- renamed keys

ROUNDING_BAND = {"new": "rounding_band = [0.85, 1.15]\nrounding_band_points = 7\n",
                 "old": "band = [0.85, 1.15]\nband_points = 7\n"}


def _rounding_spec(spec_file, keys: str):
    """paper_case1 with optimized rounding over a band other than the default, under `keys`."""
    text = (EXAMPLES / "paper_case1.toml").read_text()
    assert 'quantization = "nearest"\n' in text
    spec_file.write_text(text.replace('quantization = "nearest"\n', 'quantization = "optimized"\n' + keys))
    return spec_file


def _generated(tmp_path, capsys, name: str, keys: str) -> tuple[dict[str, bytes], str]:
    out = tmp_path / name
    assert cli.main(["generate", str(_rounding_spec(tmp_path / f"{name}.toml", keys)), "-o", str(out)]) == 0
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}, capsys.readouterr().err


def test_old_timing_band_keys_give_the_same_files_with_one_warning_each(tmp_path, capsys):
    new, new_err = _generated(tmp_path, capsys, "new", ROUNDING_BAND["new"])
    old, old_err = _generated(tmp_path, capsys, "old", ROUNDING_BAND["old"])
    assert "warning" not in new_err
    assert old == new  # the spec's hash too: the banner and the manifest carry it
    assert json.loads(new["manifest.json"])["timing"]["band"] == [0.85, 1.15]  # read, not left at the default
    warnings = [line for line in old_err.splitlines() if "warning" in line]
    assert warnings == [
        "jetshape: warning: timing.band is deprecated: it is now timing.rounding_band (read as that)",
        "jetshape: warning: timing.band_points is deprecated: it is now timing.rounding_band_points (read as that)",
    ]


@pytest.mark.parametrize("old, new", [("band", "rounding_band"), ("band_points", "rounding_band_points")])
def test_a_key_under_both_names_exits_2_naming_both(tmp_path, capsys, old, new):
    doc = edit(BASE, ["timing", new], [0.9, 1.1] if old == "band" else 21)
    doc = edit(doc, ["timing", old], doc["timing"][new])
    test_bad_spec_exits_2_names_key_and_leaves_nothing(tmp_path, capsys, doc, f"timing.{old}, timing.{new}",
                                                       f"timing.{old} is the old name of timing.{new}")


def test_solver_bound_false_is_read_and_skips_the_lp_bound():
    """[solver].bound (Spec.check_bound) switches the LP bound (Solution.bound) off; paper_case1's root certifies."""
    from jetshape.solver.solve import solve

    off = spec_mod.parse(edit(BASE, ["solver", "bound"], False))
    assert off.check_bound is False and spec_mod.parse(BASE).check_bound is True
    assert solve(off).bound is None
    assert solve(spec_mod.parse(BASE)).bound.within
