"""examples/tune_gains.py (CMA-ES over three grounds) runs, and the figures it prints are real
runs': the tuned gains run again through levelsim.run give the same tilt, ground by ground."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

import levelsim

pytest.importorskip("cma")
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "tune_gains.py"


def test_the_tuning_example_reports_what_its_gains_give(tmp_path):
    out = tmp_path / "tuned.json"
    p = subprocess.run([sys.executable, str(EXAMPLE), "--quick", "--jobs", "2", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "tilt p95 while driving [deg]:" in p.stdout and "generation 2:" in p.stdout, p.stdout
    r = json.loads(out.read_text())
    assert r["evaluations"] == 9
    assert r["cost_after"] <= r["cost_before"]
    for ground, tilt in r["after"].items():
        m = levelsim.run(ground, {"duration": 25.0, **r["gains"]}).metrics
        assert m["tilt_driving_p95_deg"] == tilt, (ground, m["tilt_driving_p95_deg"], tilt)
    for ground, tilt in r["before"].items():
        m = levelsim.run(ground, {"duration": 25.0}).metrics
        assert m["tilt_driving_p95_deg"] == tilt, ground
