"""`jetshape report`: figures produced, labelled, deterministic; bad specs leave nothing."""
import math
import re
import struct

import numpy as np
import pytest

from jetshape.solver import certify
from jetshape import cli
from jetshape.schedule import quantize
from jetshape.report import report
from jetshape.model import response, spec

from conftest import EXAMPLES

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EXPECTED = {
    "index.html",
    "responses_time_optimal.png",
    "responses_robust.png",
    "sensitivity_frequency.png",
    "sensitivity_stiffness.png",
    "maneuver_time.png",
    "quantized_schedule.png",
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
    assert {p.name for p in out.iterdir()} == EXPECTED | {report.MARKER}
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
    assert page.count("certified time-optimal") == 3  # two summary rows and the least-time table
    assert "5 % width" in page
    assert "<h2>Least time</h2>" in page and "LP bound" in page and "t_f within it" in page


def test_deterministic_output(built, tmp_path):
    out, _ = built
    again = tmp_path / "again"
    assert cli.main(["report", str(EXAMPLES / "paper_case1_robust.toml"), "-o", str(again)]) == 0
    for p in out.iterdir():
        assert (again / p.name).read_bytes() == p.read_bytes(), p.name


def test_an_earlier_report_is_replaced(tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / report.MARKER).write_text("")  # as an earlier report left it
    (out / "stale.png").write_text("old")
    spec = tmp_path / "modal.toml"
    spec.write_text(
        '[plant]\nform = "modal"\nrigid_gain = 1.0\n[[plant.mode]]\nomega = 2.0\ngain = 0.8\n'
        '[actuator]\ntype = "two-sided"\n[maneuver]\nrigid_displacement = 1.5\n'
    )
    assert cli.main(["report", str(spec), "-o", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    # a modal, non-robust plant: one response figure, no stiffness axis
    assert names == {"index.html", "responses_time_optimal.png", "sensitivity_frequency.png", "maneuver_time.png", report.MARKER}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["modal.toml", "rep"]


def test_bad_spec_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "paper_case1.toml").read_text() + "\n[bogus]\nx = 1\n")
    out = tmp_path / "deep" / "report"
    assert cli.main(["report", str(bad), "-o", str(out)]) == 2
    assert "spec error" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def _line(ax, label_start):
    lines = [ln for ln in ax.get_lines() if ln.get_label().startswith(label_start)]
    assert len(lines) == 1, [ln.get_label() for ln in ax.get_lines()]
    return lines[0]


def test_quantized_residual_curve_matches_the_schedule(built, paper_solutions):
    """The plotted quantized curve at ω/ω0 = 1 is the Schedule's `after` nominal vibration."""
    _, figures = built
    fig = dict(figures)["quantized_schedule.png"]
    ax = fig.get_axes()[-1]
    s = spec.load(EXAMPLES / "paper_case1_robust.toml")
    sched = quantize.quantize(s, paper_solutions["paper_case1_robust"])
    d = abs(s.plant.rigid_target)
    # independent of the report: the exact residual of the physical input at the nominal plant
    nominal = np.linalg.norm(response.residual_amplitude(s.plant, sched.input_times, sched.input_levels)) / d
    assert nominal == pytest.approx(math.sqrt(sum(v * v for v in sched.after.vibration)), rel=1e-12)
    assert nominal > 1e-5  # quantization leaves something, or the comparison says nothing
    for label, expected in (("quantized", nominal), ("continuous", math.sqrt(sum(v * v for v in sched.before.vibration)))):
        ln = _line(ax, label)
        x, y = np.asarray(ln.get_xdata()), np.asarray(ln.get_ydata())
        (i,) = np.flatnonzero(x == 1.0)
        assert y[i] == pytest.approx(max(100 * expected, report.QUANTIZED_YMIN), rel=1e-9)
    # the physical input is drawn as it is, both jets of the step plot on one axes for case 1
    step = _line(fig.get_axes()[0], "quantized")
    assert np.allclose(step.get_xdata()[:-1], sched.input_times)


def test_quantized_figures_in_the_summary(built, paper_solutions):
    out, _ = built
    page = (out / "index.html").read_text()
    s = spec.load(EXAMPLES / "paper_case1_robust.toml")
    sched = quantize.quantize(s, paper_solutions["paper_case1_robust"])
    assert "Quantized schedule" in page
    for f in (sched.before, sched.after):
        assert f"{f.band_rms:.3e}" in page and f"{f.position_error:+.3e}" in page
    assert "No continuous-against-quantized figure" not in page


def test_case2_quantized_figure_has_both_inputs(tmp_path):
    out = tmp_path / "r2"
    assert cli.main(["report", str(EXAMPLES / "paper_case2_robust.toml"), "-o", str(out)]) == 0
    w, h = png_size(out / "quantized_schedule.png")
    assert 600 <= w <= 2000 and 600 <= h <= 2000
    assert (out / "quantized_schedule.png").stat().st_size > 20_000


def test_no_timing_no_quantized_figure_and_says_why(tmp_path):
    out = tmp_path / "chain4"
    assert cli.main(["report", str(EXAMPLES / "chain4_robust.toml"), "-o", str(out)]) == 0
    assert not (out / "quantized_schedule.png").exists()
    page = (out / "index.html").read_text()
    assert "quantized_schedule.png" not in page
    assert "No continuous-against-quantized figure: the spec has no [timing] and [jets] sections" in page


MODAL = (
    '[plant]\nform = "modal"\nrigid_gain = 1.0\n[[plant.mode]]\nomega = 2.0\ngain = 0.8\n'
    '[actuator]\ntype = "two-sided"\n[maneuver]\nrigid_displacement = 1.5\n'
)


def test_uncertified_is_refused_unless_allowed_then_warns_loudly(tmp_path, monkeypatch, capsys):
    def refuse(*args, **kwargs):
        return certify.Certificate(False, -1.0, 0.0, 1.0, 0.0, 1, 4, "forced for the test")

    monkeypatch.setattr(certify, "certify", refuse)
    spec_file = tmp_path / "modal.toml"
    spec_file.write_text(MODAL)
    strict = tmp_path / "strict"
    assert cli.main(["report", str(spec_file), "-o", str(strict)]) == 4
    assert "forced for the test" in capsys.readouterr().err
    assert not strict.exists()
    out = tmp_path / "rep"
    assert cli.main(["report", str(spec_file), "-o", str(out), "--allow-uncertified"]) == 0
    err = capsys.readouterr().err
    assert "WARNING (--allow-uncertified)" in err and "forced for the test" in err
    page = (out / "index.html").read_text()
    assert 'class="warn">WARNING: the solution may not ship: best t_f' in page
    assert "NOT certified" in page  # the summary row


def test_certified_report_is_quiet(tmp_path, capsys):
    spec_file = tmp_path / "modal.toml"
    spec_file.write_text(MODAL)
    assert cli.main(["report", str(spec_file), "-o", str(tmp_path / "rep")]) == 0
    assert "NOT CERTIFIED" not in capsys.readouterr().err
    assert "WARNING" not in (tmp_path / "rep" / "index.html").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("example, band", [("paper_case1_band", (0.87, 1.12)), ("paper_case2_band", (0.86, 1.11))])
def test_si_report_compares_with_robust_orders_and_shapers_on_one_plot(tmp_path, monkeypatch, example, band):
    """The SI table against the robust orders 1 and 2 and the ZVD/EI-shaped bang-bang, each curve on one figure.

    Case 1 (bang-bang) and case 2 (the one-sided pair's pulse train).
    """
    figures = {}
    original = report._save

    def recording_save(fig, path):
        figures[path.name] = fig
        original(fig, path)

    monkeypatch.setattr(report, "_save", recording_save)
    out = tmp_path / "si"
    assert cli.main(["report", str(EXAMPLES / f"{example}.toml"), "-o", str(out)]) == 0
    ax = figures["sensitivity_frequency.png"].get_axes()[0]
    curves = {}
    for start in ("specified insensitivity", "robust time-optimal (order 1)", "robust time-optimal (order 2)",
                  "bang-bang + ZVD (", "bang-bang + EI"):
        line = _line(ax, start)
        tf = float(re.search(r"t_f ([0-9.]+) s", line.get_label()).group(1))
        curves[start] = (tf, line)
    assert curves["specified insensitivity"][0] < min(tf for k, (tf, _) in curves.items() if k != "specified insensitivity")
    # The SI curve stays at or under 5 % over its band, the plotted data say.
    x, y = curves["specified insensitivity"][1].get_data()
    inside = (x >= band[0]) & (x <= band[1])
    assert np.max(y[inside]) <= 5.0 + 1e-9
    page = (out / "index.html").read_text()
    assert "Least time with specified insensitivity" in page and "band achieved" in page
    assert "certified (KKT + LP bound)" in page


@pytest.mark.slow
def test_damped_report_has_a_damped_ei_baseline(tmp_path):
    out = tmp_path / "d"
    assert cli.main(["report", str(EXAMPLES / "paper_case1_robust_damped.toml"), "-o", str(out)]) == 0
    assert "bang-bang + EI (5 %)" in (out / "index.html").read_text()


def test_the_page_escapes_text_as_html_escape_does_and_the_c_templates_do_not():
    from jetshape.emit import codegen

    env = codegen.environment()
    reason = "no <timing> & \"jets\" in 'x'"
    section = str(env.get_template("report_sections.html.j2").module.quantized({"reason": reason}))
    assert section == ("<h2>Quantized schedule</h2>\n<p>No continuous-against-quantized figure: "
                       "no &lt;timing&gt; &amp; &quot;jets&quot; in &#x27;x&#x27;.</p>")
    shim = env.get_template("envelope_shim.c.j2").render(prefix="pc1r", PREFIX="PC1R")
    assert "&jetshape_envelope_work, &out);" in shim and "pc1r_real_t f[PC1R_RESOLVE_N_FLEX];" in shim
