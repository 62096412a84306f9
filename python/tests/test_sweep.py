"""levelsim.sweep: local worker processes, `levelsim sweep` (CLI), and real Dask clusters
(LocalCluster: 2 worker processes on loopback, no dashboard, a worker killed mid-sweep; and
`dask scheduler` + `dask worker` processes, as the README tells a cluster to be started)."""

import csv
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import levelsim
from cli_util import cli, dask_processes  # noqa: F401 (a fixture)

distributed = pytest.importorskip("distributed")

# 8 runs of about a second each
BASE = "tilt-5-0"
AXES = {"terrain.roll_deg": [2.0, 3.0, 4.0, 5.0], "controller.kp": [1500.0, 2500.0]}
# 20 s of tilt-5-0 a run: long enough that the killer below finds a worker 0.2 s of CPU into a
# run (8 s runs took about 0.2 s each on ray wheels, and the sweep ended before one was killed)
SET = {"duration": 20.0}


def same(a: pd.DataFrame, b: pd.DataFrame, columns) -> None:
    """Equal cells, bit for bit (NaN and None count as equal to themselves)."""
    assert len(a) == len(b)
    for c in columns:
        for x, y in zip(a[c], b[c]):
            if isinstance(x, float) and isinstance(y, float) and np.isnan(x) and np.isnan(y):
                continue
            if x is None and y is None:
                continue
            assert x == y, (c, x, y)


@pytest.fixture(scope="module")
def local() -> pd.DataFrame:
    return levelsim.sweep(BASE, AXES, set=SET, jobs=2)


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        protocol="tcp",
    ) as c, Client(c) as client:
        yield c, client


def test_local_sweep_rows(local):
    assert len(local) == 8
    assert list(local.columns[:5]) == ["run", "controller.kp", "terrain.roll_deg", "status", "error"]
    assert list(local.columns[5 : 5 + len(levelsim.METRIC_COLUMNS)]) == levelsim.METRIC_COLUMNS
    assert (local["status"] == "ok").all(), local[["status", "error"]]
    # keys sorted, the last varies fastest
    assert list(local["terrain.roll_deg"][:4]) == [2.0, 3.0, 4.0, 5.0]
    assert list(local["controller.kp"][::4]) == [1500.0, 2500.0]
    assert local["tilt_rms_deg"].nunique() == 8  # every run is its own


def test_local_sweep_equals_levelsim_sweep(cli, tmp_path, local):
    f = tmp_path / "sweep.toml"
    f.write_text(
        'scenario = "tilt-5-0"\n[set]\nduration = 20.0\n[axes]\n'
        '"terrain.roll_deg" = [2.0, 3.0, 4.0, 5.0]\n"controller.kp" = [1500.0, 2500.0]\n'
    )
    subprocess.run([str(cli), "sweep", str(f), "--out", str(tmp_path / "o"), "--jobs", "2"],
                   check=True, capture_output=True)
    with open(tmp_path / "o" / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(local)
    for row, (_, mine) in zip(rows, local.iterrows()):
        assert row["status"] == mine["status"]
        assert float(row["terrain.roll_deg"]) == mine["terrain.roll_deg"]
        assert float(row["controller.kp"]) == mine["controller.kp"]
        for c in levelsim.METRIC_COLUMNS:
            cell, v = row[c], mine[c]
            if cell == "":
                assert v is None or (isinstance(v, float) and np.isnan(v)), (c, v)
            elif c in ("scenario", "fault"):
                assert cell == v, (c, cell, v)
            elif c == "route_completed":
                assert cell == str(v).lower(), (c, cell, v)
            else:
                assert float(cell) == v, (c, cell, v)


def start_killer(client, pids, killed, ready=lambda: True) -> threading.Thread:
    """A thread that, once `ready()`, SIGKILLs the process of a worker in the middle of a task
    (once the worker has spent 0.2 s of CPU time in it, however busy the machine) and records
    it in `killed` (address -> pid); gives up after 120 s."""
    import psutil

    def cpu(pid) -> float:
        t = psutil.Process(pid).cpu_times()
        return t.user + t.system

    def kill():
        deadline = time.time() + 120
        start = {}  # worker -> (its task, its CPU time when the task was first seen)
        while time.time() < deadline and not killed:
            busy = {w: tuple(tasks) for w, tasks in client.processing().items() if tasks}
            for w in list(start):
                if busy.get(w) != start[w][0]:
                    del start[w]  # that task ended: wait for the next one
            if busy and ready():
                for w, tasks in sorted(busy.items()):
                    if w not in start:
                        start[w] = (tasks, cpu(pids[w]))
                    elif cpu(pids[w]) - start[w][1] > 0.2:  # into its run
                        os.kill(pids[w], signal.SIGKILL)
                        killed[w] = pids[w]
                        break
            time.sleep(0.01)

    t = threading.Thread(target=kill)
    t.start()
    return t


def listening(client) -> list:
    """The listening sockets of this process (the scheduler), the workers and their nannies."""
    import psutil

    pids = {os.getpid(), *client.run(os.getpid).values()}
    for p in list(pids):
        pids |= {q.pid for q in psutil.Process(p).parents()[:1]}  # the nannies
    return [
        s.laddr
        for p in pids
        for s in psutil.Process(p).net_connections(kind="inet")
        if s.status == psutil.CONN_LISTEN
    ]


def test_dask_sweep_equals_the_local_sweep_bit_for_bit(cluster, local):
    c, client = cluster
    assert all(a.startswith("tcp://127.0.0.1:") for a in client.scheduler_info()["workers"])
    assert len(client.scheduler_info()["workers"]) == 2
    # loopback only; no dashboard (bokeh) connected to the scheduler's HTTP server
    socks = listening(client)
    assert len(socks) >= 5 and all(a.ip == "127.0.0.1" for a in socks), socks
    import urllib.error
    import urllib.request

    host, port = next(iter(c.scheduler.http_server._sockets.values())).getsockname()[:2]
    assert host == "127.0.0.1"
    assert urllib.request.urlopen(f"http://127.0.0.1:{port}/health").status == 200
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(f"http://127.0.0.1:{port}/status")  # the dashboard's page
    assert e.value.code == 404
    d = levelsim.sweep(BASE, AXES, client=client, set=SET)
    assert list(d.columns) == list(local.columns)
    same(d, local, ["run", "controller.kp", "terrain.roll_deg", "status", "error",
                    *levelsim.METRIC_COLUMNS])
    # every run reports its wall time (the wall-clock columns follow the metrics)
    assert d["wall_s"].notna().all()


def test_a_worker_killed_mid_sweep_is_retried_and_nothing_is_missing(cluster, local):
    c, client = cluster
    pids = client.run(os.getpid)  # worker address -> pid
    killed = {}

    # watch the futures the sweep submits (the scheduler's view: tasks per worker)
    futures_seen = []
    real_map = client.map

    def map_and_watch(*a, **k):
        fs = real_map(*a, **k)
        futures_seen.extend(fs)
        return fs

    client.map = map_and_watch
    # once a run has finished, kill a worker in the middle of its run
    t = start_killer(client, pids, killed,
                     ready=lambda: any(f.status == "finished" for f in futures_seen))
    try:
        d = levelsim.sweep(BASE, AXES, client=client, set=SET)
    finally:
        t.join()
        client.map = real_map
    assert killed, "no worker was killed: the sweep finished before one was busy"
    (addr, pid), = killed.items()
    # the nanny restarted it: a new process
    client.wait_for_workers(2, timeout=60)
    assert pid not in client.run(os.getpid).values()
    # every run is there, with the numbers of the local sweep
    assert (d["status"] == "ok").all(), d[["status", "error"]]
    same(d, local, ["run", "controller.kp", "terrain.roll_deg", *levelsim.METRIC_COLUMNS])


def test_a_run_that_cannot_start_is_a_row_with_its_error(cluster):
    c, client = cluster
    axes = {"controller.gain": [0.3, "abc"]}
    for cl in (None, client):
        d = levelsim.sweep(BASE, axes, client=cl, set={"duration": 1.0})
        assert list(d["status"]) == ["ok", "error"]
        assert "controller.gain" in d["error"][1] and "invalid type" in d["error"][1]
        assert np.isnan(d["tilt_rms_deg"][1]) or d["tilt_rms_deg"][1] is None


def test_a_task_dask_gives_up_on_is_named_in_the_frame():
    """allowed-failures = 0: the first worker death fails its task (KilledWorker): the frame
    says which runs failed and why, the rest ran."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as c, Client(c) as client:
            pids = client.run(os.getpid)
            victim = {}

            t = start_killer(client, pids, victim)
            # (runs long enough to be caught in the middle: 4 s of tilt-5-0 take less CPU
            # than the killer's 0.2 s threshold on a quiet machine, and the test then saw no kill)
            d = levelsim.sweep(BASE, {"controller.gain": [0.2, 0.3, 0.4, 0.5]}, client=client,
                               set={"duration": 30.0}, retries=0)
            t.join()
    assert victim
    failed = d[d["status"] == "error"]
    assert len(d) == 4 and 1 <= len(failed) <= 2, d[["status", "error"]]
    assert all("KilledWorker" in e for e in failed["error"]), list(failed["error"])
    assert (d[d["status"] != "error"]["status"] == "ok").all()


def test_ctrl_c_stops_a_local_sweep_and_its_workers():
    """SIGINT to the Python process alone (what a notebook's interrupt sends): the sweep raises
    KeyboardInterrupt at once and its worker processes are gone, though each run has a minute
    to go."""
    import psutil
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent(
        """
        import levelsim
        print("start", flush=True)
        try:
            levelsim.sweep("heightmap", {"seed": [1, 2, 3, 4]}, jobs=2)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            raise SystemExit(3)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                         start_new_session=True)  # no terminal's SIGINT to the group
    assert p.stdout.readline().strip() == "start"
    deadline = time.time() + 30
    workers = []
    while time.time() < deadline and len(workers) < 2:
        workers = psutil.Process(p.pid).children()
        time.sleep(0.1)
    assert len(workers) == 2, workers
    # the workers are into their first runs: each has spent a second of CPU (importing the
    # package takes about 0.25 s; a heightmap run is about 4 s of physics)
    def busy(w):
        t = w.cpu_times()
        return t.user + t.system

    while time.time() < deadline and min(busy(w) for w in workers) < 1.0:
        time.sleep(0.05)
    assert min(busy(w) for w in workers) >= 1.0, [busy(w) for w in workers]
    assert p.poll() is None, "the sweep ended before the interrupt"
    t0 = time.perf_counter()
    os.kill(p.pid, signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    assert p.returncode == 3 and "interrupted" in out, out
    assert time.perf_counter() - t0 < 5.0
    gone, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive, alive


def test_a_cluster_started_the_way_the_readme_says(tmp_path, local):
    """`dask scheduler` and `dask worker` as separate processes (what a real cluster runs), a
    Client by scheduler file, and a scenario file sent by its absolute path."""
    from distributed import Client

    scenario = tmp_path / "tilted.toml"
    scenario.write_text('extends = "tilt-5-0"\n')
    with dask_processes(tmp_path) as sched_file, Client(scheduler_file=str(sched_file)) as client:
        client.wait_for_workers(2, timeout=60)
        d = levelsim.sweep(scenario, AXES, client=client, set=SET)
    assert (d["status"] == "ok").all(), d[["status", "error"]]
    # the same runs (the file extends tilt-5-0), every metric but the scenario's name
    metrics = [c for c in levelsim.METRIC_COLUMNS if c != "scenario"]
    same(d, local, ["run", "controller.kp", "terrain.roll_deg", *metrics])


def test_explicit_cases_with_whole_tables():
    """`cases=`: explicit runs after the product (a sweep file's [[cases]]), whose keys become
    columns (empty where a run does not set them); a dict replaces a whole table: a slope of 5
    deg rising toward +y is tilt-5-0's plane (roll 5 deg), to rounding."""
    slope = {"kind": "slope", "grade_deg": 5.0, "direction_deg": 90.0}
    d = levelsim.sweep(BASE, cases=[{"terrain": slope}, {"controller.kp": 2500.0}],
                       set={"duration": 8.0}, jobs=2)
    assert list(d.columns[:5]) == ["run", "terrain", "controller.kp", "status", "error"]
    assert (d["status"] == "ok").all(), d[["status", "error"]]
    assert d["terrain"][0] == slope and d["terrain"][1] is None
    assert np.isnan(d["controller.kp"][0]) and d["controller.kp"][1] == 2500.0
    plane = levelsim.run(BASE, {"duration": 8.0}).metrics
    assert abs(d["tilt_max_deg"][0] - plane["tilt_max_deg"]) < 1e-6, (d["tilt_max_deg"][0], plane)
    with pytest.raises(ValueError, match="nothing to run"):
        levelsim.sweep(BASE)
