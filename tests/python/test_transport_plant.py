"""TransportPlant.fmu (the ODE world) under fmpy: valid, equal to the native plant, and
self-contained (it loads without the system's libode)."""
import csv
import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import levelsim_exe

FORCE, DURATION, STEP = 25.0, 1.5, 0.002  # the default preset's physics step


def test_fmpy_validate(plant_fmu):
    assert validate_fmu(plant_fmu) == []


def test_simulate_fmu_standalone_equals_the_native_plant(plant_fmu, tmp_path):
    native = tmp_path / "native.csv"
    subprocess.run([str(levelsim_exe()), "plant", "heightmap", "--force", str(FORCE),
                    "--duration", str(DURATION), "--step", str(STEP), "--out", str(native)], check=True)
    with open(native) as f:
        rows = list(csv.DictReader(f))
    names = [k for k in rows[0] if k != "time"]
    start = {f"robot[{i}].piston_force": FORCE for i in (1, 2, 3)}
    res = simulate_fmu(plant_fmu, start_time=0.0, stop_time=DURATION, step_size=STEP,
                       output_interval=STEP, start_values=start, output=names)
    assert len(res) == len(rows), (len(res), len(rows))
    worst = 0.0
    for k, row in enumerate(rows):
        for n in names:
            worst = max(worst, abs(float(row[n]) - float(res[n][k])))
    assert worst <= 1e-9, worst
    # the pistons did move (the comparison is not of constants)
    assert float(rows[-1]["robot[1].piston_length"]) > 0.02


LOADER = textwrap.dedent('''
    import sys
    from fmpy import simulate_fmu
    r = simulate_fmu(sys.argv[1], stop_time=0.05, step_size=0.002,
                     start_values={"robot[1].piston_force": 25.0}, output=["robot[1].piston_length"])
    print("LOADED", r["robot[1].piston_length"][-1])
''')


def run_loader(plant_fmu, wrap=None, env_extra=None):
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    env["LD_LIBRARY_PATH"] = ""
    env.update(env_extra or {})
    cmd = [sys.executable, "-c", LOADER, plant_fmu]
    return subprocess.run((wrap or []) + cmd, capture_output=True, text=True, env=env)


def test_the_fmu_ships_its_own_ode(plant_fmu):
    r = run_loader(plant_fmu, env_extra={"LD_DEBUG": "libs"})
    assert r.returncode == 0, r.stderr[-2000:]
    assert "LOADED" in r.stdout
    # libode and libccd come from the FMU's own binaries/linux64 folder, not from /usr/lib
    opened = [l for l in r.stderr.splitlines() if "calling init:" in l and ("libode" in l or "libccd" in l)]
    assert opened, r.stderr[-3000:]
    assert all("binaries/linux64" in l for l in opened), opened


def test_the_fmu_loads_with_the_system_libode_hidden(plant_fmu):
    libs = [p for p in ("/usr/lib/x86_64-linux-gnu/libode.so.8", "/usr/lib/x86_64-linux-gnu/libccd.so.2")
            if os.path.exists(p)]
    real = [os.path.realpath(p) for p in libs]
    if not shutil.which("unshare") or os.geteuid() != 0:
        why = "needs root and unshare (util-linux) to hide the system libraries in a mount namespace"
        if os.environ.get("CI") or os.environ.get("LEVELSIM_STRICT"):
            pytest.fail(why + "; strict mode (CI, tests/run) runs as root with util-linux from scripts/setup")
        pytest.skip(why)
    assert real, "the system libode/libccd are installed (libode-dev): there is something to hide"
    hide = " && ".join(f"mount --bind /dev/null {p}" for p in real)
    script = f"{hide} && exec \"$@\""
    r = run_loader(plant_fmu, wrap=["unshare", "-m", "sh", "-c", script, "sh"])
    assert r.returncode == 0, r.stderr[-2000:]
    assert "LOADED" in r.stdout, r.stdout


def test_levelsim_plant_as_documented_takes_the_scenario_step(tmp_path):
    """`levelsim plant heightmap --out F.csv`, exactly as docs/cli.md gives it: the scenario's
    own step by default (it failed with a step from before the `default` preset); a step that
    is no multiple of the physics step is refused as that, not as a blow-up."""
    out = tmp_path / "p.csv"
    r = subprocess.run([str(levelsim_exe()), "plant", "heightmap", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert float(rows[1]["time"]) == 0.002 and len(rows) == 1001, (rows[1]["time"], len(rows))
    r = subprocess.run([str(levelsim_exe()), "plant", "heightmap", "--step", "0.003", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode != 0
    assert "not a multiple of the physics step 0.002 s" in r.stderr and "blew up" not in r.stderr, r.stderr
