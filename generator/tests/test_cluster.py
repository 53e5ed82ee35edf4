"""Campaigns on a real dask LocalCluster (scheduler and worker processes) equal the in-process run bit for bit."""
import json
import logging
import os
import signal

import pytest

from conftest import EXAMPLES
from jetshape import cli
from jetshape.campaigns import montecarlo
from jetshape.campaigns.cluster import IN_PROCESS, Engine
from jetshape.model.dispersion import BLOCK
from test_montecarlo import WIDE, _campaign, _doc, assert_same_result


@pytest.fixture(scope="module")
def local_cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def case1():
    return _campaign(_doc("paper_case1_robust.toml"), WIDE)


def _in_process(c, samples):
    with Engine(IN_PROCESS) as engine:
        return montecarlo.run(c, samples, engine)


def test_the_cluster_result_equals_the_in_process_one_bit_for_bit(local_cluster, case1):
    spec, schedule, c = case1
    samples = 5 * BLOCK + 17
    most_futures = []
    with Engine(local_cluster.scheduler_address) as engine:
        def progress(_):
            most_futures.append(len(engine.client.futures))

        on_cluster = montecarlo.run(c, samples, engine, blocks_per_chunk=1, progress=progress)
        window = 2 * sum(w["nthreads"] for w in engine.client.scheduler_info()["workers"].values())
    assert_same_result(on_cluster, _in_process(c, samples), spec, schedule)
    assert len(most_futures) == 6  # one task per block
    assert max(most_futures) <= window  # never a future per task, let alone per sample


@pytest.mark.slow
def test_a_worker_killed_mid_run_loses_no_sample(local_cluster, case1):
    spec, schedule, c = case1
    samples = 16 * BLOCK
    killed = {}
    with Engine(local_cluster.scheduler_address) as engine:
        client = engine.client

        def kill_a_busy_worker(_):
            if killed:
                return
            busy = {w: keys for w, keys in client.processing().items() if keys}
            if busy:
                worker, keys = next(iter(busy.items()))
                pid = client.run(os.getpid, workers=[worker])[worker]
                os.kill(pid, signal.SIGKILL)  # its tasks (running, queued or finished but not fetched) are lost
                killed[worker] = (pid, len(keys))

        on_cluster = montecarlo.run(c, samples, engine, blocks_per_chunk=1, progress=kill_a_busy_worker)
        client.wait_for_workers(2, timeout=60)  # the nanny restarts the worker
        pids = set(client.run(os.getpid).values())
    assert killed, "no worker was busy when the first task finished"
    (pid, in_flight), = killed.values()
    assert in_flight >= 1 and pid not in pids
    assert_same_result(on_cluster, _in_process(c, samples), spec, schedule)


def test_montecarlo_command_on_a_cluster_equals_in_process(tmp_path, local_cluster):
    spec = EXAMPLES / "paper_case1_robust.toml"
    out = {}
    for where in (local_cluster.scheduler_address, IN_PROCESS):
        out[where] = tmp_path / f"{len(out)}.json"
        assert cli.main(["montecarlo", str(spec), "--samples", "20000", "--json", "--no-progress",
                         "--scheduler", where, "-o", str(out[where])]) == 0
    a, b = (json.loads(p.read_text()) for p in out.values())
    assert a == b and a["samples"] == 20000


@pytest.mark.slow
def test_montecarlo_command_starts_its_own_local_cluster(tmp_path, capsys):
    out = tmp_path / "mc.txt"
    assert cli.main(["montecarlo", str(EXAMPLES / "paper_case1_robust.toml"), "--samples", "3000", "--workers", "1",
                     "-o", str(out)]) == 0
    assert "a local cluster (1 workers)" in capsys.readouterr().err  # the progress bar's label
    assert "99.73 %" in out.read_text()


@pytest.mark.slow
def test_a_sweep_on_the_cluster_writes_the_same_family_as_in_process(tmp_path, local_cluster):
    spec = str(EXAMPLES / "paper_case1_robust.toml")
    folders = []
    for where in (local_cluster.scheduler_address, IN_PROCESS):
        folders.append(tmp_path / f"family{len(folders)}")
        assert cli.main(["sweep", spec, "--vary", "maneuver.final_position=0.5:1.5:3", "-o", str(folders[-1]),
                         "--scheduler", where, "--no-progress", "--no-bound"]) == 0
    names = sorted(p.name for p in folders[0].iterdir())
    assert names == sorted(p.name for p in folders[1].iterdir())
    for name in names:
        if name.endswith(".json"):
            assert (folders[0] / name).read_bytes() == (folders[1] / name).read_bytes(), name


def test_a_scheduler_that_cannot_be_used_exits_2_before_the_solve(tmp_path, capsys, monkeypatch):
    from jetshape.solver import solve

    monkeypatch.setattr(solve, "solve", lambda *a, **k: pytest.fail("solved before the scheduler was checked"))
    out = tmp_path / "mc.json"
    assert cli.main(["montecarlo", str(EXAMPLES / "paper_case1_robust.toml"), "--samples", "10",
                     "--scheduler", "nonsense://x", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "jetshape: --scheduler: cannot use the dask scheduler nonsense://x: " in err and "spec error" not in err
    assert not out.exists()


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _in_a_thread(argv, limit_s: float):
    """(exit status, seconds) of cli.main(argv), which must end within limit_s (a hang fails the test, not the session)."""
    import threading
    import time

    out = {}

    def target():
        out["rc"] = cli.main(argv)

    start = time.monotonic()
    t = threading.Thread(target=target, daemon=True)
    t.start()
    t.join(limit_s)
    assert not t.is_alive(), f"{argv[0]} still waiting after {limit_s} s"
    return out["rc"], time.monotonic() - start


@pytest.fixture(scope="module")
def no_workers():
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=True, dashboard_address=":0", silence_logs=logging.ERROR) as cluster:
        yield cluster.scheduler_address


@pytest.mark.parametrize("command", ["montecarlo", "sweep"])
def test_a_scheduler_without_workers_times_out_with_a_clear_error(tmp_path, capsys, monkeypatch, no_workers, command):
    from jetshape.campaigns import cluster

    monkeypatch.setattr(cluster, "WORKER_TIMEOUT_S", 3)
    spec = str(EXAMPLES / "paper_case1_robust.toml")
    argv = {"montecarlo": ["montecarlo", spec, "--samples", "10", "-o", str(tmp_path / "mc.json")],
            "sweep": ["sweep", spec, "--vary", "maneuver.final_position=1:2:2", "-o", str(tmp_path / "family")]}[command]
    rc, seconds = _in_a_thread([*argv, "--scheduler", no_workers, "--no-progress"], 120)
    err = capsys.readouterr().err
    assert rc == 2 and err == f"jetshape: --scheduler: cannot use the dask scheduler {no_workers}: no worker joined within 3 s\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("address, words", [
    ("tcp://127.0.0.1:{free}", "Connection refused"),
    ("tcp://127.0.0.1:99999", "PORT 1 .. 65535"),
    ("tcp://127.0.0.1:0", "PORT 1 .. 65535"),
    ("127.0.0.1:{free}", "Connection refused"),
])
def test_a_refused_or_impossible_port_is_a_fast_clear_error_not_a_spec_error(tmp_path, capsys, address, words):
    address = address.format(free=_free_port())
    rc, seconds = _in_a_thread(["montecarlo", str(EXAMPLES / "paper_case1_robust.toml"), "--samples", "10",
                                "--scheduler", address, "-o", str(tmp_path / "mc.json")], 60)
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith(f"jetshape: --scheduler: cannot use the dask scheduler {address}: ") and words in err, err
    assert "spec error" not in err and err.count("\n") == 1
    assert seconds < 15  # the spec is read and checked, no 20 s wait for a port that refused at once
    assert list(tmp_path.iterdir()) == []


def test_the_local_cluster_leaves_no_hook_on_garbage_collection():
    """The scheduler of a LocalCluster runs in this process and hooks a diagnosis into every garbage
    collection; a SIGINT landing in that hook printed an ignored exception's traceback (seen once, in
    the signalled local-cluster montecarlo of test_interrupts). The engine takes the hook off."""
    import gc

    def hooks():
        return [cb for cb in gc.callbacks if "distributed" in getattr(cb, "__module__", "")]

    with Engine(None, workers=1):
        assert not hooks()
