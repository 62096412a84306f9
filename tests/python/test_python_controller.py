"""A controller written in Python with pythonfmu (PyPI), its own names and degree/millimetre
units, as a researcher's controller enters a run (docs/controller.md): `tests/fmus/python-leveler`
is levelsim's paper law and PID line for line, built into an FMU here; through `[controller]`
(`fmu`, `map` with units) it drives the heightmap route equal to our PayloadLeveler within
1e-9 deg, isolated in a host process that loads the Python runtime pythonfmu's binary expects
from its host (no LD_PRELOAD)."""
import csv
import json
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import ROOT, levelsim_exe

MAP = """
[controller.map]
payload_roll = { name = "roll_deg", unit = "deg" }
payload_pitch = { name = "pitch_deg", unit = "deg" }
piston_length = { name = "length_mm", unit = "mm" }
piston_velocity = { name = "velocity_mm_s", unit = "mm" }
preview_roll_rate = { name = "preview_roll_deg_s", unit = "deg" }
preview_pitch_rate = { name = "preview_pitch_deg_s", unit = "deg" }
piston_force = "F"
piston_target = { name = "target_mm", unit = "mm" }
saturated = "clamped"
leveling_active = "ready"
robot_x = "rx"
robot_y = "ry"
centroid_x = "cx"
centroid_y = "cy"
stroke = "stroke"
mean_length = "mean"
kp = "Kp"
ki = "Ki"
kd = "Kd"
force_max = "Fmax"
force_bias = "Fbias"
leveling_gain = "gain"
update_period = "period"
startup_rate = "ramp"
max_tilt_error = "max_err"
preview_gain = "preview_gain"
mode = "law"
"""


@pytest.fixture(scope="module")
def py_leveler(tmp_path_factory):
    d = tmp_path_factory.mktemp("pyleveler")
    exe = pathlib.Path(sys.executable).with_name("pythonfmu")
    src = ROOT / "tests" / "fmus" / "python-leveler"
    subprocess.run([str(exe), "build", "-f", str(src / "leveler.py"), str(src / "paper_law.py"),
                    "-d", str(d)], check=True, capture_output=True)
    return d / "PyLeveler.fmu"


def run(args, out, env=None):
    p = subprocess.run([str(levelsim_exe()), "run", *args, "--no-plots", "--out", str(out)],
                       capture_output=True, text=True, env=env)
    return p, json.loads((out / "metrics.json").read_text())


def column(out, name):
    with open(out / "run.csv") as f:
        return [float(r[name]) for r in csv.DictReader(f)]


def test_a_pythonfmu_leveler_with_its_own_names_and_units_equals_ours(tmp_path, py_leveler):
    scenario = tmp_path / "py.toml"
    scenario.write_text(f'extends = "heightmap"\nname = "heightmap-py"\n\n[controller]\n'
                        f'fmu = "{py_leveler}"\n{MAP}')
    env = dict(os.environ)
    env.pop("LD_PRELOAD", None)
    # 30 s: start-up (6.25 s), then the team drives 1.8 m of the rolling route
    p, m = run([str(scenario), "--set", "duration=30"], tmp_path / "py", env)
    assert m["status"] == "route_not_completed" and m["fault"] is None, p.stderr
    assert m["controller"] == f"PyLeveler from {py_leveler}, FMI 2.0, per robot, isolated", m
    assert m["startup_s"] == 6.25 and m["distance_m"] > 1.0, m
    _, ours = run(["heightmap", "--set", "duration=30", "--controller", "fmu", "--isolate"],
                  tmp_path / "ours")
    for c in ["payload_roll_deg", "payload_pitch_deg"]:
        a, b = column(tmp_path / "py", c), column(tmp_path / "ours", c)
        assert len(a) == len(b) == 15000
        worst = max(abs(x - y) for x, y in zip(a, b))
        assert worst < 1e-9, (c, worst)
    for k in ["tilt_driving_max_deg", "tilt_max_deg", "saturated_s"]:
        assert abs(m[k] - ours[k]) < 1e-9, (k, m[k], ours[k])


def test_a_pythonfmu_leveler_without_the_map_is_refused_naming_its_variables(tmp_path,
                                                                             py_leveler):
    scenario = tmp_path / "bare.toml"
    scenario.write_text(f'extends = "tilt-5-0"\n[controller]\nfmu = "{py_leveler}"\n')
    p = subprocess.run([str(levelsim_exe()), "run", str(scenario), "--no-plots", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert p.returncode != 0
    for needle in ["PyLeveler.fmu (FMI 2.0): PyLeveler does not meet levelsim's controller contract",
                   "required input `payload_roll`", "required output `piston_force`",
                   "its inputs: roll_deg (Real), pitch_deg (Real), length_mm (Real)",
                   "its outputs: F (Real), target_mm (Real), clamped (Boolean), ready (Boolean)"]:
        assert needle in p.stderr, (needle, p.stderr)
