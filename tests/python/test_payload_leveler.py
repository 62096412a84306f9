"""PayloadLeveler.fmu under fmpy, fmutool and libcosimpy."""
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from leveler_util import Leveler, open_fmu

MEAN = 0.125


def test_fmpy_validate_reports_no_problems(leveler_fmu):
    problems = validate_fmu(leveler_fmu)
    assert problems == [], problems


def test_fmutool_check_passes(leveler_fmu):
    exe = shutil.which("fmutool") or str(__import__("pathlib").Path(sys.executable).with_name("fmutool"))
    r = subprocess.run([exe, "-input", leveler_fmu, "-check"], capture_output=True, text=True)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "compliant with FMI-2.0" in out, out
    assert "ERROR" not in out, out


def simulate(leveler_fmu, robot_x, robot_y, roll, pitch, mode=1, stop=1.0):
    """simulate_fmu with constant input signals (piston held at the mean length)."""
    t = np.array([0.0, stop])
    sig = np.array(
        list(zip(t, [roll] * 2, [pitch] * 2, [MEAN] * 2)),
        dtype=[("time", np.float64), ("payload_roll", np.float64),
               ("payload_pitch", np.float64), ("piston_length", np.float64)])
    return simulate_fmu(
        leveler_fmu, start_time=0.0, stop_time=stop, step_size=0.001, output_interval=0.001,
        start_values={"robot_x": robot_x, "robot_y": robot_y, "mode": mode},
        input=sig, output=["piston_target", "piston_force", "saturated", "leveling_active"])


def test_two_instances_give_the_corrections_the_law_predicts(leveler_fmu):
    # REP-103: +pitch lowers the front, so a front robot extends by pitch * x;
    # +roll raises the left, so a left robot retracts by roll * y.
    pitch, roll = 0.02, 0.03
    front = simulate(leveler_fmu, 0.5, 0.0, 0.0, pitch)
    left = simulate(leveler_fmu, 0.0, 1.0, roll, 0.0)
    assert front["leveling_active"][-1] and left["leveling_active"][-1]
    # measured mode: L = L_measured + dL, with L_measured held at the mean
    assert front["piston_target"][-1] == pytest.approx(MEAN + pitch * 0.5, abs=1e-12)
    assert left["piston_target"][-1] == pytest.approx(MEAN - roll * 1.0, abs=1e-12)
    # the PID pushes toward the target: extend the front piston, retract the left one
    assert front["piston_force"][-1] > 0
    assert left["piston_force"][-1] < 0
    # paper mode integrates: after 1 s at 50 Hz the front target hit the stroke
    paper = simulate(leveler_fmu, 0.5, 0.0, 0.0, pitch, mode=0)
    assert paper["piston_target"][-1] == pytest.approx(0.25)
    assert paper["saturated"][-1]


def test_loaded_alone_with_its_defaults_it_answers_a_2_deg_roll(leveler_fmu):
    # nothing set but the inputs: the defaults put the robot at the paper's robot 1
    # (-0.5, 1.0), off the default centroid, so the plane law has a lever arm
    t = np.array([0.0, 1.0])
    roll = math.radians(2.0)
    sig = np.array(
        list(zip(t, [roll] * 2, [0.0] * 2, [MEAN] * 2)),
        dtype=[("time", np.float64), ("payload_roll", np.float64),
               ("payload_pitch", np.float64), ("piston_length", np.float64)])
    r = simulate_fmu(leveler_fmu, stop_time=1.0, step_size=0.001, output_interval=0.001,
                     input=sig, output=["piston_target", "leveling_active"])
    assert r["leveling_active"][-1]
    # +roll raises the left: the left robot (y = 1.0) retracts by the plane law's
    # leveling_gain * roll * y at the first update (the gain's default is 1)...
    target = r["piston_target"]
    k = np.nonzero(target != MEAN)[0][0]
    assert target[k] == pytest.approx(MEAN - 1.0 * roll * 1.0, abs=1e-12), (r["time"][k], target[k])
    # ...and the paper's mode (the default) integrates it every update (50 Hz) until the
    # target is clamped at the bottom of the stroke: 0.125 m / 0.0349 m per update, at the
    # 4th update, 3 update periods (0.02 s) after the first
    assert target[-1] == 0.0
    zero = r["time"][np.nonzero(target == 0.0)[0][0]]
    assert zero - r["time"][k] == pytest.approx(3 * 0.02, abs=1e-9), (r["time"][k], zero)


def run_steps(lev, n, h=0.001):
    out = []
    for k in range(n):
        lev.set(payload_roll=0.01 * math.sin(0.01 * k), payload_pitch=0.02 * math.cos(0.013 * k),
                piston_length=MEAN + 0.001 * math.sin(0.02 * k), piston_velocity=0.0)
        lev.step(h)
        out.append(tuple(lev.get("piston_force", "piston_target")))
    return out


def test_reset_and_fmu_state_round_trip(leveler_fmu):
    unzip, md = open_fmu(leveler_fmu)
    lev = Leveler(unzip, md, "a", {"robot_x": 0.5, "robot_y": -1.0})
    first = run_steps(lev, 300)
    # FMU state: save at t = 0.3, run on, restore, run again: bit-identical
    state = lev.fmu.getFMUstate()
    t_saved = lev.t
    a = run_steps(lev, 200)
    lev.fmu.setFMUstate(state)
    lev.t = t_saved
    b = run_steps(lev, 200)
    assert a == b
    # serialised state through bytes
    blob = lev.fmu.serializeFMUstate(state)
    lev.fmu.freeFMUstate(state)
    st2 = lev.fmu.deSerializeFMUstate(blob)
    lev.fmu.setFMUstate(st2)
    lev.t = t_saved
    c = run_steps(lev, 200)
    assert a == c
    lev.fmu.freeFMUstate(st2)
    # reset: same run from the start values
    lev.fmu.reset()
    lev.fmu.setupExperiment(startTime=0.0)
    lev.fmu.enterInitializationMode()
    lev.fmu.setReal([lev.vr["robot_x"], lev.vr["robot_y"]], [0.5, -1.0])
    lev.fmu.exitInitializationMode()
    lev.t = 0.0
    again = run_steps(lev, 300)
    assert again == first
    lev.free()


def test_libcosim_steps_give_the_same_outputs(leveler_fmu):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    unzip, md = open_fmu(leveler_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n, h = 400, 0.001

    def inputs(k):
        return {"payload_roll": 0.01 * math.sin(0.01 * k), "payload_pitch": 0.02 * math.cos(0.013 * k),
                "piston_length": MEAN + 0.001 * math.sin(0.02 * k), "piston_velocity": 0.0}

    lev = Leveler(unzip, md, "fmpy", {"robot_x": 0.5, "robot_y": 0.5, "mode": 1})
    ref = []
    for k in range(n):
        lev.set(**inputs(k))
        lev.step(h)
        ref.append(lev.get("piston_force", "piston_target"))
    lev.free()

    ex = CosimExecution.from_step_size(step_size=int(h * 1e9))
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=leveler_fmu, instance_name="cosim"))
    ex.real_initial_value(idx, vr["robot_x"], 0.5)
    ex.real_initial_value(idx, vr["robot_y"], 0.5)
    ex.integer_initial_value(idx, vr["mode"], 1)
    for name, value in inputs(0).items():
        ex.real_initial_value(idx, vr[name], value)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    got = []
    for k in range(n):
        i = inputs(k)
        assert man.slave_real_values(idx, [vr[x] for x in i], list(i.values()))
        assert ex.step()
        got.append(obs.last_real_values(idx, [vr["piston_force"], vr["piston_target"]]))
    assert len(got) == n
    for k, (a, b) in enumerate(zip(ref, got)):
        assert a[0] == pytest.approx(b[0], abs=1e-12, rel=0), (k, a, b)
        assert a[1] == pytest.approx(b[1], abs=1e-12, rel=0), (k, a, b)
