"""The type stubs match the extension (mypy's stubtest), and the package type-checks against
them (mypy), so an editor's completions and a user's mypy see the real API."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mypy")


def mypy(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, cwd=cwd)


def test_stubs_match_the_extension(tmp_path):
    r = mypy("mypy.stubtest", "levelsim._levelsim", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_package_and_a_user_type_check(tmp_path):
    user = tmp_path / "user.py"
    user.write_text(
        "import levelsim\n"
        "r: levelsim.Run = levelsim.run('tilt-5-0', {'duration': 1.0})\n"
        "x: float = float(r.columns['time'][-1])\n"
        "s = levelsim.Simulation('tilt-5-0')\n"
        "s.set_target(0.0, 0.01)\n"
        "p: dict[str, float] = s.plant_outputs()\n"
        "bad: int = s.time\n"  # a float: mypy must say so
    )
    flags = ("mypy", "--ignore-missing-imports", "--no-incremental")
    r = mypy(*flags, "-p", "levelsim", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    r = mypy(*flags, str(user), cwd=tmp_path)
    out = r.stdout + r.stderr
    errors = [l for l in out.splitlines() if ": error:" in l]
    assert len(errors) == 1 and "user.py:7" in errors[0] and "float" in errors[0], out
