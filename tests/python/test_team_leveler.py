"""TeamLeveler.fmu (one model-predictive leveler for the team) under fmpy and fmutool, both
standards: the checkers find it valid, alone in fmpy it answers a roll as the plane's geometry
says (the left robot retracts, the right extends, the team's mean stays), and its state moves
into another instance with the same steps to the bit (the QP's plan and multipliers are in it).
The FMI 3.0 export's validity and variables are also in test_fmi3_exports.py."""
import math
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

ROLL = math.radians(1.0)


@pytest.fixture(params=["fmi2", "fmi3"])
def fmu(request, fmu_dir, fmu3_dir):
    d = fmu_dir if request.param == "fmi2" else fmu3_dir
    p = d / "TeamLeveler.fmu"
    assert p.exists(), p
    return str(p)


def test_fmpy_validate_and_fmutool_find_the_fmi2_export_valid(fmu_dir):
    path = str(fmu_dir / "TeamLeveler.fmu")
    assert validate_fmu(path) == []
    exe = shutil.which("fmutool") or str(pathlib.Path(sys.executable).with_name("fmutool"))
    r = subprocess.run([exe, "-input", path, "-check"], capture_output=True, text=True)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "compliant with FMI-2.0" in out, out
    assert "ERROR" not in out, out


def test_alone_it_answers_a_roll_with_the_team(fmu):
    md = read_model_description(fmu)
    sig = np.array([(0.0, ROLL), (2.0, ROLL)], dtype=[("time", np.float64), ("payload_roll", np.float64)])
    outs = [f"robot[{i}].piston_target" for i in (1, 2, 3)] + ["robot[1].leveling_active", "qp_iterations"]
    r = simulate_fmu(fmu, stop_time=1.0, step_size=0.002, output_interval=0.002, input=sig, output=outs)
    assert r["robot[1].leveling_active"][-1], "start-up did not end at the operating point"
    assert max(r["qp_iterations"]) > 0, "no QP was solved"
    mean = next(float(v.start) for v in md.modelVariables if v.name == "mean_length")
    t1, t2, t3 = (r[f"robot[{i}].piston_target"][-1] for i in (1, 2, 3))
    # +roll raises the left (robot 1, y = 1 m): it retracts, robot 2 (y = -1 m) extends; robot 3
    # on the axis stays; the mean is kept (the plant does not follow here: targets only)
    assert t1 < mean - 1e-3 and t2 > mean + 1e-3, (t1, t2)
    assert abs(t3 - mean) < 0.2 * abs(t1 - mean), t3
    assert (t1 + t2 + t3) / 3 == pytest.approx(mean, abs=2e-3)


def test_its_state_moves_into_another_instance_with_the_same_steps(fmu):
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmi3 = md.fmiVersion.startswith("3")
    # every output but the solve time (a wall-clock measurement)
    outs = [v.valueReference for v in md.modelVariables
            if v.causality == "output" and v.type in ("Real", "Float64") and v.name != "qp_solve_time"]
    unzip = extract(fmu)

    def instance(name):
        if fmi3:
            f = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzip,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            f.instantiate()
            f.enterInitializationMode(startTime=0.0)
        else:
            f = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            f.instantiate()
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
        f.exitInitializationMode()
        return f

    def setter(f):
        return f.setFloat64 if fmi3 else f.setReal

    def getter(f):
        return f.getFloat64 if fmi3 else f.getReal

    h = 0.002

    def run(f, t0, n):
        rows, t = [], t0
        for k in range(n):
            setter(f)([vr["payload_roll"], vr["payload_pitch"]],
                      [0.01 * math.sin(3.0 * t), 0.02 * math.cos(2.0 * t)])
            f.doStep(t, h)
            t += h
            rows.append(tuple(getter(f)(outs)))
        return rows

    a = instance("a")
    run(a, 0.0, 250)
    blob = a.serializeFMUState(a.getFMUState())
    b = instance("b")
    b.setFMUState(b.deserializeFMUState(blob))
    ra, rb = run(a, 0.5, 250), run(b, 0.5, 250)
    assert ra == rb
    assert ra[0] != ra[-1], "the outputs did not move: the comparison shows nothing"
    for f in (a, b):
        f.terminate()
        f.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
