"""The wheel scripts/python-package builds (target/wheels, or $LEVELSIM_WHEEL) is a manylinux
wheel that works on a machine without this one's libraries:

- `auditwheel show` (pypa's auditwheel, every ELF file in the wheel) finds it consistent with a
  manylinux tag no newer than the one in its file name, and no newer than manylinux_2_36
  (Debian 12's glibc 2.36);
- installed into a fresh virtual environment (pip's `--python`: only the wheel is installed
  there; numpy and pandas are taken from the test's own environment through a .pth file, as
  PyPI would provide them), with the system's libode and libccd hidden in a mount namespace,
  no LEVELSIM_FMU_LIB_DIR and no repository in sight, `levelsim.run` runs a short scenario
  with the plant linked in and with TransportPlant.fmu packed from the wheel's own libraries.
"""

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
STRICT = bool(os.environ.get("CI") or os.environ.get("LEVELSIM_STRICT"))
SYSTEM_LIBS = ("/usr/lib/x86_64-linux-gnu/libode.so.8", "/usr/lib/x86_64-linux-gnu/libccd.so.2")


def need(ok: bool, why: str):
    if not ok:
        if STRICT:
            pytest.fail(why + " (strict mode: tests/run builds the wheel and runs as root)")
        pytest.skip(why)


@pytest.fixture(scope="module")
def wheel() -> Path:
    given = os.environ.get("LEVELSIM_WHEEL")
    found = [Path(given)] if given else sorted((ROOT / "target" / "wheels").glob("levelsim-*.whl"))
    need(bool(found) and found[-1].is_file(), "no wheel: run scripts/python-package")
    return found[-1]


def glibc(tag: str) -> tuple[int, int]:
    m = re.fullmatch(r"manylinux_(\d+)_(\d+)_x86_64", tag)
    assert m, tag
    return int(m.group(1)), int(m.group(2))


def auditwheel_tag(wheel: Path) -> str:
    r = subprocess.run([sys.executable, "-m", "auditwheel", "show", str(wheel)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    text = " ".join(r.stdout.split())
    m = re.search(r'is consistent with the following platform tag: "([^"]+)"', text)
    assert m, text
    return m.group(1)


def test_auditwheel_show_reports_a_manylinux_tag(wheel):
    pytest.importorskip("auditwheel")
    name_tag = wheel.name[:-len(".whl")].split("-")[-1].split(".")[0]
    tag = auditwheel_tag(wheel)
    print(f"{wheel.name}: auditwheel show: consistent with {tag}")
    assert tag.startswith("manylinux_"), tag
    assert glibc(tag) <= glibc(name_tag) <= (2, 36), (tag, name_tag)


RUN = textwrap.dedent("""
    import sys, levelsim
    print("FROM", levelsim.__file__)
    for plant in ("native", "fmu"):
        r = levelsim.run("tilt-5-0", {"duration": 8.0, "plant": plant})
        print("RUN", plant, r.ok, r.metrics["tilt_max_deg"], len(r.columns["time"]))
""")


def test_the_wheel_runs_in_a_fresh_venv_without_the_system_libode(wheel, tmp_path):
    need(bool(shutil.which("unshare")) and os.geteuid() == 0,
         "needs root and unshare (util-linux) to hide the system libraries in a mount namespace")
    real = [os.path.realpath(p) for p in SYSTEM_LIBS if os.path.exists(p)]
    assert real, "the system libode/libccd are installed (libode-dev): there is something to hide"
    venv = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q",
                    "--no-deps", "--no-index", str(wheel)], check=True)
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                               capture_output=True, text=True, check=True).stdout.strip())
    (site / "deps-from-the-test-env.pth").write_text(sysconfig.get_path("purelib") + "\n")
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("LEVELSIM_", "LD_", "PYTHON", "VIRTUAL_ENV", "CARGO"))}
    hide = " && ".join(f"mount --bind /dev/null {p}" for p in real)
    r = subprocess.run(["unshare", "-m", "sh", "-c", f'{hide} && exec "$@"', "sh",
                        str(py), "-c", RUN], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    lines = r.stdout.splitlines()
    assert lines[0] == f"FROM {site / 'levelsim' / '__init__.py'}", lines[0]
    runs = [l.split() for l in lines if l.startswith("RUN")]
    assert [x[1] for x in runs] == ["native", "fmu"], r.stdout
    for _, plant, ok, tilt_max, rows in runs:
        assert ok == "True" and 0.0 < float(tilt_max) < 6.0 and int(rows) > 100, (plant, r.stdout)
