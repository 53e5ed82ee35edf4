"""jetshape sweep: a family of certified solutions, every point listed."""
import json

import pytest

from conftest import EXAMPLES
from jetshape import cli
from jetshape.campaigns.cluster import IN_PROCESS

pytestmark = pytest.mark.numerical

SPEC = str(EXAMPLES / "paper_case1_robust.toml")
PAPER_TF = 5.8660  # Liu & Wie (1992), robust case 1, unit masses, unit spring, unit move


def _sweep(out, *vary, extra=()):
    args = ["sweep", SPEC, *(a for v in vary for a in ("--vary", v)), "-o", str(out), "--scheduler", IN_PROCESS,
            "--no-progress", *extra]
    return cli.main(args)


def test_a_grid_of_moves_and_stiffnesses_follows_the_time_scaling_law(tmp_path, capsys):
    out = tmp_path / "family"
    assert _sweep(out, "maneuver.final_position=1:4:2", "plant.springs=1:0.25:2") == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4  # one line per point, on success too
    assert lines[0].startswith("point-00000.json  maneuver.final_position (scale) = 1, plant.springs (scale) = 1: "
                               "certified  t_f 5.86"), lines[0]
    index = json.loads((out / "index.json").read_text())
    assert index["points"] == 4 and index["solved"] == 4 and index["failed"] == []
    assert [a["applied"] for a in index["axes"]] == ["scaled", "scaled"]
    tf = {tuple(row["values"].values()): row["tf"] for row in index["grid"]}
    assert tf[(1.0, 1.0)] == pytest.approx(PAPER_TF, abs=5e-5)
    # A force-limited move D with frequency w takes c times as long as the move
    # D c^2 with frequency w / c (spring k / c^2): here c = 2.
    assert tf[(4.0, 0.25)] == pytest.approx(2 * tf[(1.0, 1.0)], rel=1e-8)
    for row in index["grid"]:
        solution = json.loads((out / row["file"]).read_text())
        assert row["status"] == "certified" and solution["tf"] == row["tf"]
        assert solution["certificate"]["certified"]
    assert (out / "tf.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / ".jetshape-sweep").is_file()


def test_a_point_that_fails_is_listed_not_dropped(tmp_path, capsys):
    out = tmp_path / "family"
    assert _sweep(out, "plant.springs=0:1:2", extra=["--no-bound"]) == 4
    index = json.loads((out / "index.json").read_text())
    assert index["points"] == 2 and index["failed"] == [0]
    bad, good = index["grid"]
    assert bad["status"] == "spec error" and "plant.springs[0]" in bad["error"] and bad["file"] is None
    assert good["status"] == "certified" and good["tf"] == pytest.approx(PAPER_TF, abs=5e-5)
    assert "1 points not solved or not certified" in capsys.readouterr().err


@pytest.mark.parametrize("vary, named", [
    ("maneuver.final_position=1:2", "--vary maneuver.final_position=1:2"),
    ("nosuch.key=1:2:3", "--vary nosuch.key"),
    ("actuator.type=1:2:3", "--vary actuator.type"),
    ("robustness.order=0:1:3", "--vary robustness.order=0:1:3"),
    ("plant.springs=1:2:0", "--vary plant.springs=1:2:0"),
    ("plant.springs=1:inf:2", "--vary plant.springs=1:inf:2"),
])
def test_a_bad_axis_exits_2_naming_it_and_writes_nothing(tmp_path, capsys, vary, named):
    out = tmp_path / "family"
    assert _sweep(out, vary) == 2
    err = capsys.readouterr().err
    assert f"usage error: {named}:" in err and "spec error" not in err
    assert not out.exists()


def test_a_folder_that_is_not_a_sweep_is_refused(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("mine")
    assert _sweep(tmp_path, "plant.springs=1:1:1") == 2
    assert "not an earlier jetshape sweep" in capsys.readouterr().err
    assert (tmp_path / "keep.txt").read_text() == "mine"
