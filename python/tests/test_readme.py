"""The book's Python example (docs/python.md, "An example"; it was the README's) runs as
written: a run, a matplotlib plot, a sweep on a LocalCluster."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("distributed")
BOOK_PAGE = Path(__file__).resolve().parents[2] / "docs" / "python.md"


def example() -> str:
    text = BOOK_PAGE.read_text()
    section = text[text.index("## An example"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_example_runs(tmp_path):
    code = example()
    assert len(code.strip().splitlines()) == 10
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                       env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    png = tmp_path / "tilt.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    lines = r.stdout.strip().splitlines()
    rms, fault = lines[0].split()
    assert 0.0 < float(rms) < 0.05 and fault == "None", lines[0]
    table = lines[1:]
    assert "controller.kp" in table[0] and "tilt_rms_deg" in table[0]
    assert len(table) == 5 and sum("ok" in row for row in table[1:]) == 4, r.stdout
