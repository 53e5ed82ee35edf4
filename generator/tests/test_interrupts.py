"""SIGINT and SIGTERM: exit 130 and 143, one line on stderr, no traceback, no output half written.

The long runs (a Monte Carlo campaign, a sweep) are real processes signalled
while they work; the rest run in this process, the signal raised from inside
the step it must interrupt.
"""
import os
import select
import signal
import subprocess
import sys
import time

import pytest

from conftest import EXAMPLES
from jetshape import cli
from jetshape.emit import codegen
from jetshape.util import outputs

SPEC = EXAMPLES / "paper_case1.toml"
EXITS = {signal.SIGINT: 130, signal.SIGTERM: 143}
NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}


def _wait_for(p, marker: str, limit_s: float = 300) -> str:
    """stderr of p up to `marker` (the progress bar's label: the run has started its work)."""
    seen, end = "", time.monotonic() + limit_s
    while marker not in seen:
        if time.monotonic() > end or p.poll() is not None:
            p.kill()
            pytest.fail(f"no {marker!r} on stderr: {seen}")
        ready, _, _ = select.select([p.stderr], [], [], 1.0)
        if ready:
            seen += os.read(p.stderr.fileno(), 4096).decode(errors="replace")
    return seen


# command -> (its arguments, what stderr shows once it works)
LONG_RUNS = {
    "montecarlo": (lambda tmp: ["montecarlo", SPEC, "--samples", "1000000000", "--scheduler", "in-process",
                                "--json", "-o", tmp / "mc.json"], "in process"),
    "montecarlo on a local cluster": (lambda tmp: ["montecarlo", SPEC, "--samples", "1000000000", "--workers", "1",
                                                   "-o", tmp / "mc.txt"], "a local cluster"),
    "sweep": (lambda tmp: ["sweep", SPEC, "--vary", "maneuver.final_position=0.5:2:10000", "--scheduler", "in-process",
                           "--no-bound", "-o", tmp / "family"], "in process"),
}


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("command", LONG_RUNS)
def test_a_signalled_run_exits_128_plus_the_signal_in_one_line_writing_nothing(tmp_path, command, signum):
    argv, marker = LONG_RUNS[command]
    p = subprocess.Popen([sys.executable, "-m", "jetshape", *map(str, argv(tmp_path))],
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _wait_for(p, marker)
    time.sleep(0.5)  # well inside the work
    p.send_signal(signum)
    try:
        _, rest = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        p.kill()
        pytest.fail(f"{command} did not stop within 120 s of {NAMES[signum]}")
    lines = [line for line in rest.decode().replace("\r", "\n").splitlines() if line.startswith("jetshape")]
    # 128 + N, or killed by N itself after its line: a shell sees 128 + N either way. About one in-process sweep
    # in sixteen ends the second way (IPOPT, inside CasADi, has a SIGINT handler of its own during each solve).
    assert p.returncode in (EXITS[signum], -signum), rest
    assert "Traceback" not in rest.decode() and lines == [f"jetshape: stopped by {NAMES[signum]}; nothing half written"]
    assert list(tmp_path.iterdir()) == []


def _raise(signum):
    def step(*args, **kwargs):
        signal.raise_signal(signum)  # as the signal would arrive at this moment
        pytest.fail("the signal did not stop the run")
    return step


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_the_work_of_an_in_process_generate_writes_nothing(tmp_path, capsys, monkeypatch, signum):
    monkeypatch.setattr(codegen, "generate", _raise(signum))
    assert cli.main(["generate", str(SPEC), "-o", str(tmp_path / "out")]) == EXITS[signum]
    err = capsys.readouterr().err
    assert err == f"jetshape: stopped by {NAMES[signum]}; nothing half written\n", err
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the command's handler is gone with it


def test_a_signal_while_generate_publishes_lets_the_publication_complete(tmp_path, capsys, monkeypatch):
    """SIGTERM at the first rename: every file of the run is in place, then the command stops with 143."""
    out = tmp_path / "out"
    real, renames = os.replace, []

    def replace(src, dst):
        if not renames:
            signal.raise_signal(signal.SIGTERM)
        renames.append(os.path.basename(dst))
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", replace)
    assert cli.main(["generate", str(SPEC), "-o", str(out), "--no-bound"]) == 143
    assert "stopped by SIGTERM" in capsys.readouterr().err
    names = {p.name for p in out.iterdir()}
    assert names == set(renames) == {"pc1_table.c", "pc1_table.h", "pc1_config.h", "manifest.json"}


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the swallowed exception, as intended
def test_a_signal_whose_exception_a_finalizer_swallowed_still_stops_the_run(tmp_path, capsys, monkeypatch):
    """Python runs handlers between any two bytecodes, also in a __del__, where the exception is printed and
    dropped (as in a dask future's finalizer): the campaign must stop all the same, at its next task."""
    from jetshape.campaigns import montecarlo

    real, calls = montecarlo.evaluate_blocks, []

    class Finalizer:
        def __del__(self):
            signal.raise_signal(signal.SIGTERM)

    def evaluate_blocks(*args):
        calls.append(args)
        if len(calls) == 1:
            Finalizer()  # dropped at once: the signal arrives inside its __del__
        return real(*args)

    monkeypatch.setattr(montecarlo, "evaluate_blocks", evaluate_blocks)
    out = tmp_path / "mc.json"
    rc = cli.main(["montecarlo", str(SPEC), "--samples", str(4 * 8 * 4096), "--scheduler", "in-process",
                   "--no-progress", "--no-bound", "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 143 and "jetshape: stopped by SIGTERM; nothing half written" in err, err
    assert len(calls) == 1 and not out.exists()


def test_sigint_while_generate_verifies_the_envelope_leaves_the_earlier_outputs(tmp_path):
    """Ctrl-C in the envelope check (the progress line counting points): exit 130, the progress line
    erased and one line said, the output folder exactly as the earlier run left it."""
    spec = tmp_path / "spec.toml"
    spec.write_text((EXAMPLES / "paper_case1_robust.toml").read_text().replace("[onboard]\n", "[onboard]\nverify_grid = 60\n"))
    out = tmp_path / "out"
    out.mkdir()
    earlier = {"pc1r_table.c": b"/* an earlier run's */\n",
               "manifest.json": b'{"schema": "jetshape.manifest/1", "files": {"pc1r_table.c": "0"}}\n'}
    for name, data in earlier.items():
        (out / name).write_bytes(data)
    p = subprocess.Popen([sys.executable, "-m", "jetshape", "generate", str(spec), "-o", str(out), "--no-bound",
                          "--progress", "--no-cache"],
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    seen = _wait_for(p, "points verified")
    p.send_signal(signal.SIGINT)
    try:
        stdout, rest = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        p.kill()
        pytest.fail("generate did not stop within 120 s of SIGINT")
    err = (seen + rest.decode()).replace("\x1b[K", "")
    assert p.returncode == 130 and stdout == b"", err
    assert "Traceback" not in err and err.count("\n") == 1
    assert err.split("\r")[-1] == "jetshape: stopped by SIGINT; nothing half written\n", err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == earlier
