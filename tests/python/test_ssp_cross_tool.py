"""The closed loop as SSP: fmpy's simulate_ssp and libcosim (libcosimpy) against `levelsim run`
with the same exchange order (Jacobi: every block steps on the outputs of the previous step)."""
import math
import pathlib

import numpy as np
import pytest

from conftest import ROOT, levelsim_exe
from ssp_util import fmpy_parameter_set, ssp_and_jacobi_run

DURATION, STEP = 10.0, 0.002  # the default preset's step


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    d = tmp_path_factory.mktemp("ssp")
    src = (ROOT / "scenarios" / "tilt-5-0.toml").read_text()
    scen = d / "tilt-short.toml"
    scen.write_text(src.replace('name = "tilt-5-0"', 'name = "tilt-short"').replace("duration = 20.0", f"duration = {DURATION}"))
    r, rows = ssp_and_jacobi_run(str(levelsim_exe()), scen, d)
    assert r.returncode == 0, r.stderr
    ref = {
        "roll": np.array([math.radians(float(r["payload_roll_deg"])) for r in rows]),
        "pitch": np.array([math.radians(float(r["payload_pitch_deg"])) for r in rows]),
        "l1": np.array([float(r["r1_length"]) for r in rows]),
        "f2": np.array([float(r["r2_force"]) for r in rows]),
    }
    return d / "tilt-short.ssp", ref


def test_fmpy_simulate_ssp_matches_levelsim(case):
    from fmpy.ssp.simulation import simulate_ssp
    ssp, ref = case
    res = simulate_ssp(str(ssp), stop_time=DURATION, step_size=STEP, parameter_set=fmpy_parameter_set(ssp))
    n = len(ref["roll"])
    # fmpy builds its grid by repeated addition and may take one step more
    assert len(res) in (n, n + 1), (len(res), n)
    got = {
        "roll": res["plant.payload_true_roll"][:n],
        "pitch": res["plant.payload_true_pitch"][:n],
        "l1": res["plant.robot[1].piston_length"][:n],
        "f2": res["robot2.piston_force"][:n],
    }
    for k in ref:
        worst = np.max(np.abs(got[k] - ref[k]))
        assert worst <= 1e-9, (k, worst)
    # the loop did level the payload (the comparison is not of constants)
    assert abs(ref["roll"][-1]) < abs(ref["roll"][int(6.3 / STEP)]) / 3


def test_libcosim_from_ssp_file_matches_levelsim(case):
    from fmpy import read_model_description
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    import zipfile, tempfile
    log_output_level(CosimLogLevel.WARNING)
    ssp, ref = case
    tmp = pathlib.Path(tempfile.mkdtemp())
    zipfile.ZipFile(ssp).extractall(tmp)
    plant_md = read_model_description(str(tmp / "resources" / "TransportPlant.fmu"))
    vr = {v.name: v.valueReference for v in plant_md.modelVariables}
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(STEP * 1e9))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    plant = ex.slave_index_from_instance_name("plant")
    names = ["payload_true_roll", "payload_true_pitch", "robot[1].piston_length"]
    n = len(ref["roll"])
    got = np.zeros((n, 3))
    for k in range(n):
        assert ex.step()
        got[k] = obs.last_real_values(plant, [vr[x] for x in names])
    diffs = {
        "roll": np.max(np.abs(got[:, 0] - ref["roll"])),
        "pitch": np.max(np.abs(got[:, 1] - ref["pitch"])),
        "l1": np.max(np.abs(got[:, 2] - ref["l1"])),
    }
    assert all(d <= 1e-9 for d in diffs.values()), diffs
