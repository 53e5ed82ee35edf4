"""The re-solver's flash budget: onboard.max_table_bytes and the manifest's size records (flash.py)."""
import json
import re
import shutil
import subprocess

import pytest

from jetshape import cli

from conftest import EXAMPLES, ROOT
from test_envelope import _spec

pytestmark = pytest.mark.numerical

ARM = ["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
needs_arm = pytest.mark.skipif(not (shutil.which("arm-none-eabi-gcc") and shutil.which("arm-none-eabi-size")),
                               reason="arm-none-eabi-gcc / arm-none-eabi-size not installed")
CELLS2 = "cells = 2\nverify_grid = 3\nverify_random = 0\n"


def _macro(header: str, name: str) -> int:
    return int(re.search(rf"#define {name} (\d+)u", header).group(1))


@needs_arm
def test_manifest_sizes_are_what_arm_size_reports(tmp_path, capsys):
    """Two start cells per axis: the start table's bytes are the C's arrays as its header sizes them
    (per start: anchor, root and dz/dp in double, its structure in one byte; per leaf a uint16; per
    tree node, if any, a uint16 and a uint8 padded to 4 bytes), and
    the structures plus their shared constants are every byte arm-none-eabi-size counts in the CasADi object."""
    spec = _spec(tmp_path, EXAMPLES / "paper_case1_robust.toml", CELLS2)
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out), "--no-bound"]) == 0
    v = json.loads((out / "manifest.json").read_text())["onboard_verification"]
    f = v["flash"]
    assert f"; re-solver data {f['total_bytes']} bytes\n" in capsys.readouterr().err
    h = (out / "pc1r_resolve.h").read_text()
    n_starts, n_p, n_z = (_macro(h, f"PC1R_RESOLVE_{m}") for m in ("N_STARTS", "N_P", "N_Z"))
    cells, leaves, nodes = (_macro(h, f"PC1R_RESOLVE_{m}") for m in ("CELLS_TOTAL", "N_LEAVES", "N_NODES"))
    assert cells == 4 and n_starts >= 4 and f["starts"] == n_starts and v["start_cells_per_axis"] == 2
    assert leaves == v["start_leaves"] >= cells and (nodes == 0) == (leaves == cells)
    assert f["start_table_bytes"] == n_starts * ((n_p + n_z * (1 + n_p)) * 8 + 1) + (leaves + 1) * 2 + nodes * 4
    assert len(f["structure_bytes"]) == v["switch_structures"] and min(f["structure_bytes"]) > 0
    obj = tmp_path / "casadi.o"
    subprocess.run([*ARM, "-std=c99", "-Os", "-ffunction-sections", "-fdata-sections", f"-I{ROOT / 'firmware'}",
                    "-c", str(out / "pc1r_resolve_casadi.c"), "-o", str(obj)], check=True)
    text, data, _bss = map(int, subprocess.run(["arm-none-eabi-size", str(obj)], capture_output=True, text=True,
                                               check=True).stdout.splitlines()[1].split()[:3])
    assert sum(f["structure_bytes"]) + f["shared_bytes"] == text + data
    assert f["total_bytes"] == f["start_table_bytes"] + text + data + f["descriptor_bytes"]
    assert v["max_table_bytes"] is None and 1 <= v["max_iterations"] <= v["iterations_allowed"] == 4


def test_over_the_budget_exits_3_naming_budget_size_and_envelope(tmp_path, capsys):
    spec = _spec(tmp_path, EXAMPLES / "paper_case1_robust.toml", CELLS2 + "max_table_bytes = 1000\n")
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out), "--no-bound"]) == 3
    err = capsys.readouterr().err
    m = re.search(r"onboard.max_table_bytes = 1000: the re-solver would need (\d+) bytes \(start table (\d+) bytes "
                  r"for 2 cells per axis", err)
    assert m and int(m.group(1)) > 1000, err
    assert "for the envelope frequency_scale[0] = [0.8, 1.25], displacement_scale = [0.5, 2]" in err
    assert not out.exists()


@pytest.mark.slow
def test_budget_stops_the_finer_table_and_shrink_fits_it(tmp_path, capsys):
    """A wide envelope that one start cell does not verify (Newton needs more than 4 iterations far from
    its centre): with a budget that holds one cell's table but no refinement of it, generation names the
    budget and the failing points; --shrink-envelope writes the largest verified box whose table fits."""
    wide = "frequency_scale = [0.5, 2.5]\nverify_grid = 5\nverify_random = 0\n"
    tiny = _spec(tmp_path, EXAMPLES / "paper_case1_robust.toml", wide + "max_table_bytes = 1\n")
    assert cli.main(["generate", str(tiny), "-o", str(tmp_path / "tiny"), "--no-bound"]) == 3
    # the one-cell table's size, as the refusal reports it: the budget that holds it and nothing finer
    budget = int(re.search(r"would need (\d+) bytes \(start table \d+ bytes for 1 cell per axis",
                           capsys.readouterr().err).group(1))
    spec = _spec(tmp_path, EXAMPLES / "paper_case1_robust.toml", wide + f"max_table_bytes = {budget}\n")
    assert cli.main(["generate", str(spec), "-o", str(tmp_path / "refused"), "--no-bound"]) == 3
    err = capsys.readouterr().err
    assert f"onboard.max_table_bytes = {budget}: the re-solver would need" in err
    assert re.search(r"for 1 cell per axis, \d+ leaves at most \d+ splits deep, \d+ starts; .* to refine the start "
                     r"table where it fails", err), err
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out), "--no-bound", "--shrink-envelope"]) == 0
    v = json.loads((out / "manifest.json").read_text())["onboard_verification"]
    assert v["shrunk"] and v["start_cells_per_axis"] == 1
    assert v["flash"]["total_bytes"] <= v["max_table_bytes"] == budget
