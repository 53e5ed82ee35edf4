"""`jetshape report`: figures produced, labelled, deterministic; bad specs leave nothing."""
import re
import struct

import pytest

from jetshape import cli, report

from conftest import EXAMPLES

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EXPECTED = {
    "index.html",
    "responses_time_optimal.png",
    "responses_robust.png",
    "sensitivity_frequency.png",
    "sensitivity_stiffness.png",
    "maneuver_time.png",
}


def png_size(path):
    """(width, height) from the IHDR chunk, which the PNG format puts first."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The robust paper case, reported once; every figure the build draws is recorded."""
    figures = []
    original = report._save

    def recording_save(fig, path):
        figures.append((path.name, fig))
        original(fig, path)

    mp = pytest.MonkeyPatch()
    mp.setattr(report, "_save", recording_save)
    out = tmp_path_factory.mktemp("r") / "build" / "report"
    try:
        rc = cli.main(["report", str(EXAMPLES / "paper_case1_robust.toml"), "-o", str(out)])
    finally:
        mp.undo()
    assert rc == 0
    return out, figures


def test_every_file_written_with_sensible_size(built):
    out, _ = built
    assert {p.name for p in out.iterdir()} == EXPECTED
    for p in out.glob("*.png"):
        w, h = png_size(p)
        assert 600 <= w <= 2000 and 300 <= h <= 2000, (p.name, w, h)
        assert p.stat().st_size > 20_000, p.name  # a blank canvas compresses to a few KB
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temp dirs left


def test_every_figure_has_labels_units_and_legend(built):
    _, figures = built
    assert {name for name, _ in figures} == EXPECTED - {"index.html"}
    for name, fig in figures:
        axes = fig.get_axes()
        assert re.search(r"\(.+\)", axes[-1].get_xlabel()), name  # a unit in parentheses
        for ax in axes:
            assert re.search(r"\(.+\)", ax.get_ylabel()) or name == "maneuver_time.png", (name, ax.get_ylabel())
            assert ax.get_legend() is not None, name


def test_index_shows_figures_and_summary(built, capsys):
    out, _ = built
    page = (out / "index.html").read_text()
    for png in EXPECTED - {"index.html"}:
        assert f'src="{png}"' in page
    # reference numbers of the table (README of the reference)
    for tf in ("4.2179", "5.8660", "5.0499", "7.2713", "9.4928", "6.4393", "2.8284"):
        assert tf in page
    assert page.count("certified time-optimal") == 2
    assert "5 % width" in page


def test_deterministic_output(built, tmp_path):
    out, _ = built
    again = tmp_path / "again"
    assert cli.main(["report", str(EXAMPLES / "paper_case1_robust.toml"), "-o", str(again)]) == 0
    for p in out.iterdir():
        assert (again / p.name).read_bytes() == p.read_bytes(), p.name


def test_existing_directory_is_replaced(tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "stale.txt").write_text("old")
    spec = tmp_path / "modal.toml"
    spec.write_text(
        '[plant]\nform = "modal"\nrigid_gain = 1.0\n[[plant.mode]]\nomega = 2.0\ngain = 0.8\n'
        '[actuator]\ntype = "two-sided"\n[maneuver]\nrigid_displacement = 1.5\n'
    )
    assert cli.main(["report", str(spec), "-o", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    # a modal, non-robust plant: one response figure, no stiffness axis
    assert names == {"index.html", "responses_time_optimal.png", "sensitivity_frequency.png", "maneuver_time.png"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["modal.toml", "rep"]


def test_bad_spec_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "paper_case1.toml").read_text() + "\n[bogus]\nx = 1\n")
    out = tmp_path / "deep" / "report"
    assert cli.main(["report", str(bad), "-o", str(out)]) == 2
    assert "spec error" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]
