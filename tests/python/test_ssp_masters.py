"""60 s driving SSPs written by `levelsim ssp`, of a 3-robot (s-bend) and a 4-robot (square)
team, run by two masters that take values across the connections in Initialization Mode:
`levelsim simulate` (in the order of the FMUs' declared initial dependencies) and libcosim. The
two agree within 1e-9 over the whole run, and the t = 0 row of `levelsim simulate` is the
initial state (the team where it stands, the payload on it), not zeros (issue 35)."""
import csv
import math
import pathlib
import subprocess
import tempfile
import zipfile

import numpy as np
import pytest

from conftest import levelsim_exe

DURATION, STEP = 60.0, 0.002


@pytest.fixture(scope="module", params=[("s-bend", 3), ("square", 4)], ids=["3-robots", "4-robots"])
def case(request, tmp_path_factory):
    name, n = request.param
    d = tmp_path_factory.mktemp(f"ssp-{name}")
    scen = d / f"{name}-60.toml"
    scen.write_text(f'extends = "{name}"\nname = "{name}-60"\nduration = {DURATION}\n')
    exe = str(levelsim_exe())
    subprocess.run([exe, "ssp", str(scen), "--out", str(d)], check=True, capture_output=True)
    ssp = d / f"{name}-60.ssp"
    out = d / "simulate.csv"
    r = subprocess.run([exe, "simulate", str(ssp), "--step", str(STEP), "--stop-time", str(DURATION),
                        "--output", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        rows = list(csv.DictReader(f))
    return name, n, ssp, rows


def signals(n):
    return [("plant", "payload_true_roll"), ("plant", "payload_true_pitch"), ("plant", "robot[1].x"),
            ("plant", f"robot[{n}].yaw"), ("plant", f"robot[{n}].piston_length"),
            ("motion", "robot[2].v"), ("robot1", "piston_force")]


def test_simulate_starts_at_the_initial_state(case):
    name, n, ssp, rows = case
    first = rows[0]
    assert float(first["time"]) == 0.0
    # the initial state: every robot at its place, its look-ahead sampled (all were 0 in
    # Initialization Mode before issue 35)
    xs = [float(first[f"plant.robot[{i}].x"]) for i in range(1, n + 1)]
    ys = [float(first[f"plant.robot[{i}].y"]) for i in range(1, n + 1)]
    assert len(set(zip(xs, ys))) == n and all(x != 0.0 for x in xs), (xs, ys)
    assert all(float(first[f"plant.robot[{i}].lookahead_ok"]) == 1.0 for i in range(1, n + 1))
    assert all(float(first[f"plant.robot[{i}].ball_x"]) == x for i, x in enumerate(xs, 1))


def test_libcosim_runs_the_60_s_ssp_as_levelsim_simulate(case):
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.WARNING)
    name, n, ssp, rows = case
    tmp = pathlib.Path(tempfile.mkdtemp())
    zipfile.ZipFile(ssp).extractall(tmp)
    fmu_of = {"plant": "TransportPlant", "motion": "TeamMotion", "robot1": "PayloadLeveler"}
    vr = {c: {v.name: v.valueReference for v in read_model_description(str(tmp / "resources" / f"{f}.fmu")).modelVariables}
          for c, f in fmu_of.items()}
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(STEP * 1e9)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    sig = signals(n)
    index = {c: ex.slave_index_from_instance_name(c) for c in fmu_of}
    steps = len(rows) - 1
    assert steps == round(DURATION / STEP), steps
    got = np.zeros((steps, len(sig)))
    for k in range(steps):
        assert ex.step(), f"libcosim stopped at step {k}"
        got[k] = [obs.last_real_values(index[c], [vr[c][v]])[0] for c, v in sig]
    ref = np.array([[float(r[f"{c}.{v}"]) for c, v in sig] for r in rows[1:]])
    worst = np.max(np.abs(got - ref), axis=0)
    assert np.all(worst <= 1e-9), dict(zip([f"{c}.{v}" for c, v in sig], worst))
    # a driving team, not constants: it went somewhere and levelled while it did
    x = ref[:, 2]
    assert np.ptp(x) > 1.0, np.ptp(x)
    assert np.max(np.abs(ref[int(20 / STEP):, 0])) < math.radians(2.0)
