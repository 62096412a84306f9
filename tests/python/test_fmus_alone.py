"""Each FMU alone in fmpy, nothing set but (for PayloadLeveler) one input: its input start values
are its operating point (issue 35), so that a user who loads it in a tool sees it work.

- PayloadLeveler: `piston_length` starts at `mean_length`, so start-up ends at once and a 2 deg
  roll moves the target by the plane law's value within 1 s;
- TeamMotion: its inputs start as a team standing level at the route's start, every leveler
  done: it drives off once `settle` has passed;
- TransportPlant: `robot[i].piston_force` starts at each robot's standing force, so the team
  stands on its ground (the payload neither sinks nor moves).
Both standards (FMI 2.0 and 3.0 exports)."""
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

ROLL = math.radians(2.0)


@pytest.fixture(params=["fmi2", "fmi3"])
def fmus(request, fmu_dir, fmu3_dir):
    return fmu_dir if request.param == "fmi2" else fmu3_dir


def start(md, name):
    v = next(v for v in md.modelVariables if v.name == name)
    return float(v.start)


def test_payload_leveler_alone_answers_a_roll_by_the_plane_law(fmus):
    fmu = str(fmus / "PayloadLeveler.fmu")
    md = read_model_description(fmu)
    mean, y, gain = start(md, "mean_length"), start(md, "robot_y"), start(md, "leveling_gain")
    assert start(md, "piston_length") == mean  # the operating point
    sig = np.array([(0.0, ROLL), (1.0, ROLL)], dtype=[("time", np.float64), ("payload_roll", np.float64)])
    r = simulate_fmu(fmu, stop_time=1.0, step_size=0.001, output_interval=0.001, input=sig,
                     output=["piston_target", "leveling_active"])
    assert r["leveling_active"][-1], "start-up did not end at the operating point"
    target = r["piston_target"]
    moved = np.nonzero(np.abs(target - mean) > 1e-12)[0]
    assert len(moved) > 0, "the target never moved"
    # REP-103: +roll raises the left side, so a left robot (y > 0) retracts by gain * roll * y
    # at the first update (paper mode: L = L_prev + dL)
    first = target[moved[0]]
    assert first == pytest.approx(mean - gain * ROLL * y, abs=1e-12), (first, r["time"][moved[0]])
    assert r["time"][moved[0]] < 0.05


def test_team_motion_alone_drives_off_after_settle(fmus):
    fmu = str(fmus / "TeamMotion.fmu")
    md = read_model_description(fmu)
    settle = start(md, "settle")
    n = sum(1 for v in md.modelVariables if v.name.endswith("].v"))
    stop = settle + 1.5
    r = simulate_fmu(fmu, stop_time=stop, step_size=0.002, output_interval=0.002,
                     output=[f"robot[{i}].v" for i in range(1, n + 1)] + ["route_driving"])
    drive = r["time"][np.nonzero(r["route_driving"])[0]]
    assert len(drive) > 0, "the team never drove off"
    assert drive[0] >= settle - 1e-9, drive[0]
    assert max(np.max(r[f"robot[{i}].v"]) for i in range(1, n + 1)) > 0.0
    # before settle nobody moves
    early = r["time"] < settle - 0.01
    assert all(np.all(r[f"robot[{i}].v"][early] == 0.0) for i in range(1, n + 1))


def test_transport_plant_alone_stands_on_its_ground(fmus):
    fmu = str(fmus / "TransportPlant.fmu")
    md = read_model_description(fmu)
    n = sum(1 for v in md.modelVariables if v.name.endswith("].piston_force"))
    # the exported heightmap plant starts with its pistons on their bottom stops: they carry
    # the payload, so the standing force is 0 (a push would lift it)
    forces = [start(md, f"robot[{i}].piston_force") for i in range(1, n + 1)]
    assert forces == [0.0] * n, forces
    outs = ["payload_z", "payload_x", "payload_y"] + [f"robot[{i}].{k}" for i in range(1, n + 1) for k in ("piston_length", "x", "y")]
    r = simulate_fmu(fmu, stop_time=2.0, step_size=0.002, output_interval=0.002, output=outs)
    assert len(r) == 1001, len(r)  # the run was not cut short
    # the t = 0 row is the initial state, not zeros (outputs valid in Initialization Mode)
    assert r["payload_z"][0] > 0.1
    assert r["robot[1].x"][0] != 0.0
    # it settles on its contacts within 0.5 s, then stands still
    late = r["time"] >= 0.5
    for k in outs:
        span = np.ptp(r[k][late])
        assert span < 5e-4, (k, span)
    for i in range(1, n + 1):
        assert abs(r[f"robot[{i}].piston_length"][-1]) < 1e-3
