"""examples/levelsim.ipynb runs as a reader would run it: executed cell by cell in a fresh
kernel (nbclient, ipykernel), it makes a run, two figures, a sweep on a Dask LocalCluster and
the comparison of two gains, with no error."""

import os
import time
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")
pytest.importorskip("distributed")

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "levelsim.ipynb"


def execute(nb, cwd):
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # the notebook's own inline backend
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(cwd)}})
    old = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)
    try:
        return client.execute()
    finally:
        os.environ.clear()
        os.environ.update(old)


def outputs(cell, kind):
    return [o for o in cell.get("outputs", []) if kind in o.get("data", {}) or o.get("name") == kind]


def test_the_notebook_runs(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    start = time.monotonic()
    done = execute(nb, tmp_path)
    print(f"notebook executed in {time.monotonic() - start:.1f} s")
    code = [c for c in done.cells if c.cell_type == "code"]
    assert code and all(c.get("execution_count") for c in code)
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors
    # the run: ok, no fault
    first = "".join(o["text"] for o in outputs(code[0], "stdout"))
    assert first.strip() == "True None", first
    metrics = code[0].outputs[-1]["data"]["text/plain"]
    assert "tilt_rms_deg" in metrics and "settling_s" in metrics
    # two figures were drawn (the run, the two gains)
    assert sum(len(outputs(c, "image/png")) for c in code) == 2
    # the sweep: four rows, every one ok
    table = code[2].outputs[-1]["data"]["text/plain"]
    assert table.count(" ok ") == 4, table
    # the comparison: one row per gain
    summary = "".join(o["text"] for o in outputs(code[3], "stdout"))
    rows = summary.strip().splitlines()
    assert rows[0].split() == ["tilt_rms_deg", "tilt_max_deg", "tilt_driving_p95_deg"], summary
    gains = {float(r.split()[0]): float(r.split()[1]) for r in rows[-2:]}
    assert sorted(gains) == [0.1, 0.3], summary
    # what the notebook says: the higher gain holds the payload closer to level
    assert 0.0 < gains[0.3] < 0.5 * gains[0.1], summary
