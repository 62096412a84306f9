"""TeamMotion.fmu under fmpy and fmutool, and a driving scenario's SSP (plant, levelers and
TeamMotion) in fmpy's simulate_ssp and libcosim against `levelsim run --exchange jacobi
--plant fmu --motion fmu` (the same exchange: every FMU steps on the outputs of the previous
step, the motion commands reach the plant one step after they were computed)."""
import math
import pathlib
import shutil
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import levelsim_exe
from ssp_util import fmpy_parameter_set, ssp_and_jacobi_run

DURATION, STEP = 12.0, 0.002


@pytest.fixture(scope="module")
def motion_fmu(fmu_dir):
    p = fmu_dir / "TeamMotion.fmu"
    assert p.exists(), p
    return str(p)


def test_fmpy_validate_reports_no_problems(motion_fmu):
    assert validate_fmu(motion_fmu) == []


def test_fmutool_check_passes(motion_fmu):
    exe = shutil.which("fmutool") or str(pathlib.Path(sys.executable).with_name("fmutool"))
    r = subprocess.run([exe, "-input", motion_fmu, "-check"], capture_output=True, text=True)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "compliant with FMI-2.0" in out, out
    assert "ERROR" not in out, out


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    d = tmp_path_factory.mktemp("ssp-drive")
    scen = d / "drive-short.toml"
    # the s-bend's team starts driving at ~6.3 s: 12 s covers start-up and the first metres
    scen.write_text(f'extends = "s-bend"\nname = "drive-short"\nduration = {DURATION}\n')
    r, rows = ssp_and_jacobi_run(str(levelsim_exe()), scen, d, "--motion", "fmu", "--controller", "fmu")
    # 12 s does not finish the route: the run says so with its exit code, and writes its files
    assert r.returncode != 0 and "route_not_completed" in r.stderr, r.stderr
    ref = {
        "roll": np.array([math.radians(float(r["payload_roll_deg"])) for r in rows]),
        "x1": np.array([float(r["r1_x"]) for r in rows]),
        "yaw3": np.array([math.radians(float(r["r3_yaw_deg"])) for r in rows]),
        "v2": np.array([float(r["r2_cmd_v"]) for r in rows]),
    }
    # the comparison is of a moving team, not of constants
    assert ref["x1"][-1] - ref["x1"][0] > 0.2, ref["x1"][-1]
    assert ref["v2"].max() > 0.05
    return d / "drive-short.ssp", ref


def test_fmpy_simulate_ssp_of_a_driving_scenario_matches_levelsim(case):
    from fmpy.ssp.simulation import simulate_ssp
    ssp, ref = case
    res = simulate_ssp(str(ssp), stop_time=DURATION, step_size=STEP, parameter_set=fmpy_parameter_set(ssp))
    n = len(ref["roll"])
    assert len(res) in (n, n + 1), (len(res), n)
    got = {
        "roll": res["plant.payload_true_roll"][:n],
        "x1": res["plant.robot[1].x"][:n],
        "yaw3": res["plant.robot[3].yaw"][:n],
        "v2": res["motion.robot[2].v"][:n],
    }
    for k in ref:
        worst = np.max(np.abs(got[k] - ref[k]))
        assert worst <= 1e-9, (k, worst)


def test_libcosim_runs_the_driving_ssp_like_levelsim(case):
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.WARNING)
    ssp, ref = case
    tmp = pathlib.Path(tempfile.mkdtemp())
    zipfile.ZipFile(ssp).extractall(tmp)
    vr_plant = {v.name: v.valueReference for v in read_model_description(str(tmp / "resources" / "TransportPlant.fmu")).modelVariables}
    vr_motion = {v.name: v.valueReference for v in read_model_description(str(tmp / "resources" / "TeamMotion.fmu")).modelVariables}
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(STEP * 1e9)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    plant = ex.slave_index_from_instance_name("plant")
    motion = ex.slave_index_from_instance_name("motion")
    n = len(ref["roll"])
    got = np.zeros((n, 4))
    for k in range(n):
        assert ex.step()
        p = obs.last_real_values(plant, [vr_plant["payload_true_roll"], vr_plant["robot[1].x"], vr_plant["robot[3].yaw"]])
        m = obs.last_real_values(motion, [vr_motion["robot[2].v"]])
        got[k] = [*p, *m]
    for j, k in enumerate(["roll", "x1", "yaw3", "v2"]):
        worst = np.max(np.abs(got[:, j] - ref[k]))
        assert worst <= 1e-9, (k, worst)


def test_state_round_trip_and_serialisation_repeat_the_steps_exactly(motion_fmu):
    """Robots integrated here as ideal unicycles from the FMU's own commands: save the state
    mid-drive, go on, restore (also from serialised bytes), and the same steps give the same
    commands bit for bit."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(motion_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(motion_fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="motion")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setReal([vr["settle"]], [0.0])
    f.exitInitializationMode()
    slots = [(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)]
    h = 0.01

    def run(poses, t0, steps):
        out = []
        t = t0
        for _ in range(steps):
            for i, (x, y, yaw) in enumerate(poses, 1):
                f.setReal([vr[f"robot[{i}].{k}"] for k in ("x", "y", "yaw", "ball_x", "ball_y")], [x, y, yaw, x, y])
                f.setBoolean([vr[f"robot[{i}].leveling_active"]], [True])
            f.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            cmd = f.getReal([vr[f"robot[{i}].{k}"] for i in (1, 2, 3) for k in ("v", "omega")])
            poses = [(x + v * math.cos(yaw) * h, y + v * math.sin(yaw) * h, yaw + w * h)
                     for (x, y, yaw), v, w in zip(poses, cmd[0::2], cmd[1::2])]
            out.append(cmd + f.getReal([vr["route_progress"], vr["route_reference"]]))
            t += h
        return poses, out

    poses, _ = run([(x, y, 0.0) for x, y in slots], 0.0, 300)
    state = f.getFMUstate()
    blob = f.serializeFMUstate(state)
    after, first = run(poses, 3.0, 300)
    assert first[-1][0] > 0.05 and first[-1][-2] > 0.2, first[-1]  # the team drives
    f.setFMUstate(state)
    _, again = run(poses, 3.0, 300)
    assert again == first
    f.setFMUstate(f.deSerializeFMUstate(blob))
    _, third = run(poses, 3.0, 300)
    assert third == first
    f.freeFMUstate(state)
    f.terminate()
    f.freeInstance()
