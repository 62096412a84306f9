"""Helpers shared by the package's tests: the levelsim CLI the package is compared with (the
workspace's release build, or $LEVELSIM_CLI) and a CLI run's run.csv and metrics.json. (Not a
conftest.py: tests/python has one, and both folders run in one pytest session.)"""

import contextlib
import csv
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("LEVELSIM_CLI", ROOT / "target" / "release" / "levelsim"))

# metrics.json keys that are wall-clock readings (they differ between any two runs)
WALL = ("wall_s", "real_time_factor")


@pytest.fixture(scope="session")
def cli() -> Path:
    if not CLI.is_file():
        pytest.fail(f"{CLI} missing: build it with `cargo build --release` (tests/run does)")
    return CLI


def cli_run(cli: Path, out: Path, scenario: str, *args: str) -> tuple[dict, dict[str, np.ndarray]]:
    """`levelsim run` into `out`: (metrics.json, run.csv columns parsed exactly)."""
    p = subprocess.run(
        [str(cli), "run", scenario, "--no-plots", "--out", str(out), *args],
        capture_output=True,
        text=True,
    )
    assert p.returncode in (0, 1), p.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    with open(out / "run.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = np.array(body, dtype=np.float64).T
    return metrics, {h: cols[k] for k, h in enumerate(header)}


def same_metrics(a: dict, b: dict) -> None:
    """Equal metrics, bit for bit, except the wall clock."""
    assert set(a) == set(b)
    for k in a:
        if k not in WALL:
            assert a[k] == b[k], (k, a[k], b[k])


@contextlib.contextmanager
def dask_processes(tmp_path: Path, workers: int = 2):
    """A Dask cluster as a real one runs: `dask scheduler` and `dask worker` processes on the
    loopback address (no dashboards); yields the scheduler file's path, ends both after."""
    dask_cli = shutil.which("dask", path=str(Path(sys.executable).parent))
    assert dask_cli, "the dask command (distributed) is not in the venv"
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([dask_cli, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 60
        while not sched_file.exists() and time.time() < deadline:
            time.sleep(0.1)
        procs.append(subprocess.Popen(
            [dask_cli, "worker", "--scheduler-file", str(sched_file), "--nworkers", str(workers),
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd="/"))
        yield sched_file
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
