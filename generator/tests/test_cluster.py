"""Campaigns on a real dask LocalCluster (scheduler and worker processes) equal the in-process run bit for bit."""
import json
import logging
import os
import signal

import numpy as np
import pytest

from conftest import EXAMPLES
from jetshape import cli, montecarlo
from jetshape.cluster import IN_PROCESS, Engine
from jetshape.dispersion import BLOCK
from test_montecarlo import WIDE, _campaign, _doc

FIELDS = ("vibration", "position_error", "velocity_error", "shortest_on", "shortest_off", "sums")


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


def _assert_identical(a, b, spec, schedule):
    for field in FIELDS:
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert a.as_dict(spec, schedule) == b.as_dict(spec, schedule)


def test_the_cluster_result_equals_the_in_process_one_bit_for_bit(local_cluster, case1):
    spec, schedule, c = case1
    samples = 5 * BLOCK + 17
    most_futures = []
    with Engine(local_cluster.scheduler_address) as engine:
        def progress(_):
            most_futures.append(len(engine.client.futures))

        on_cluster = montecarlo.run(c, samples, engine, blocks_per_chunk=1, progress=progress)
        window = 2 * sum(w["nthreads"] for w in engine.client.scheduler_info()["workers"].values())
    _assert_identical(on_cluster, _in_process(c, samples), spec, schedule)
    assert len(most_futures) == 6  # one task per block
    assert max(most_futures) <= window  # never a future per task, let alone per sample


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
    _assert_identical(on_cluster, _in_process(c, samples), spec, schedule)


def test_montecarlo_command_on_a_cluster_equals_in_process(tmp_path, local_cluster):
    spec = EXAMPLES / "paper_case1_robust.toml"
    out = {}
    for where in (local_cluster.scheduler_address, IN_PROCESS):
        out[where] = tmp_path / f"{len(out)}.json"
        assert cli.main(["montecarlo", str(spec), "--samples", "20000", "--json", "--no-progress",
                         "--scheduler", where, "-o", str(out[where])]) == 0
    a, b = (json.loads(p.read_text()) for p in out.values())
    assert a == b and a["samples"] == 20000


def test_montecarlo_command_starts_its_own_local_cluster(tmp_path, capsys):
    out = tmp_path / "mc.txt"
    assert cli.main(["montecarlo", str(EXAMPLES / "paper_case1_robust.toml"), "--samples", "3000", "--workers", "1",
                     "-o", str(out)]) == 0
    assert "a local cluster (1 workers)" in capsys.readouterr().err  # the progress bar's label
    assert "99.73 %" in out.read_text()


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
    from jetshape import solve

    monkeypatch.setattr(solve, "solve", lambda *a, **k: pytest.fail("solved before the scheduler was checked"))
    out = tmp_path / "mc.json"
    assert cli.main(["montecarlo", str(EXAMPLES / "paper_case1_robust.toml"), "--samples", "10",
                     "--scheduler", "nonsense://x", "-o", str(out)]) == 2
    assert "spec error: --scheduler: cannot use the dask scheduler 'nonsense://x'" in capsys.readouterr().err
    assert not out.exists()
