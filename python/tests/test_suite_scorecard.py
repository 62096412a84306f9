"""bench/suite.py, the standard suite: its first runs on local worker processes and on a Dask
cluster started as real processes give the same scorecard, byte for byte; and the scorecard says
what it measured (every run a row with its outcome, the ISO table, the plot)."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from cli_util import ROOT, dask_processes

pytest.importorskip("distributed")

SUITE = ROOT / "bench" / "suite.py"
# iso A for the three teams and iso B for the triangle, at 0.08 m/s: about 10 s on 2 workers
LIMIT = "4"


def suite(out: Path, *extra: str) -> dict:
    p = subprocess.run([sys.executable, str(SUITE), "--quick", "--limit", LIMIT, "--out",
                        str(out), *extra], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_local_and_dask_scorecards_are_identical(tmp_path):
    local = suite(tmp_path / "local", "--jobs", "2")
    with dask_processes(tmp_path) as sched_file:
        address = json.loads(sched_file.read_text())["address"]
        dask = suite(tmp_path / "dask", "--scheduler", address)
    for f in ["runs.csv", "scorecard.md", "summary.json"]:
        assert (tmp_path / "local" / f).read_bytes() == (tmp_path / "dask" / f).read_bytes(), f
    assert local["runs"] == dask["runs"] == 4
    rows = list(csv.DictReader(open(tmp_path / "local" / "runs.csv")))
    assert [(r["ground"], r["team"]) for r in rows] == [
        ("iso A", "triangle"), ("iso A", "square"), ("iso A", "hexagon"), ("iso B", "triangle")]
    # class A at 0.08 m/s is easy ground: every run completes, its tilt in the table
    assert all(r["outcome"] == "completed" for r in rows), rows
    assert all(0.0 < float(r["tilt_driving_p95_deg"]) < 0.05 for r in rows), rows
    md = (tmp_path / "local" / "scorecard.md").read_text()
    assert "4 runs: 4 of 4 passable completed (100.0 %)" in md, md
    assert "| A | " in md
    assert (tmp_path / "local" / "scorecard.png").stat().st_size > 10_000
    assert local["runs_per_core_hour"] > 0
