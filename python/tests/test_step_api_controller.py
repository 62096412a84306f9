"""A controller written in Python through the step API (``Simulation(..., controller="python")``):
each step it reads every robot's controller inputs and sets their outputs; the plant, the motion
law, the metrics and the run's end are levelsim's. The paper law written in Python
(tests/fmus/python-leveler/paper_law.py) reproduces levelsim's own PayloadLeveler within 1e-9 deg
on the heightmap route (start-up, then driving with the preview)."""
import math
import sys
from pathlib import Path

import pytest

import levelsim

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "fmus" / "python-leveler"))
from paper_law import PaperLaw  # noqa: E402


def drive(sim, laws):
    roll, pitch = [], []
    while not sim.done:
        t, dt = sim.time, sim.step_size
        outs = []
        for law, x in zip(laws, sim.controller_inputs()):
            f, target, sat, active = law.step(
                t, dt, x["payload_roll"], x["payload_pitch"], x["piston_length"],
                x["piston_velocity"], x["preview_roll_rate"], x["preview_pitch_rate"],
                x["target_roll"], x["target_pitch"])
            outs.append({"piston_force": f, "piston_target": target, "saturated": sat,
                         "leveling_active": active})
        sim.set_controller_outputs(outs)
        sim.step()
        row = sim.row()
        roll.append(row["payload_roll_deg"])
        pitch.append(row["payload_pitch_deg"])
    return roll, pitch


def test_the_paper_law_in_python_drives_like_ours():
    over = {"duration": 30.0}
    sim = levelsim.Simulation("heightmap", over, controller="python")
    laws = [PaperLaw(p) for p in sim.controller_parameters()]
    roll, pitch = drive(sim, laws)
    ref = levelsim.run("heightmap", over)
    assert len(roll) == len(ref.columns["time"]) == 15000
    worst = max(max(abs(a - b) for a, b in zip(roll, ref.columns["payload_roll_deg"])),
                max(abs(a - b) for a, b in zip(pitch, ref.columns["payload_pitch_deg"])))
    assert worst < 1e-9, worst
    m = sim.metrics()
    assert m["controller"].startswith("set from Python"), m["controller"]
    assert m["startup_s"] == ref.metrics["startup_s"] == 6.25
    assert m["status"] == ref.metrics["status"] == "route_not_completed"
    for k in ["tilt_max_deg", "tilt_driving_max_deg", "saturated_s", "distance_m"]:
        assert abs(m[k] - ref.metrics[k]) < 1e-9, (k, m[k], ref.metrics[k])
    # the run ends at its duration
    assert sim.done and abs(sim.time - 30.0) < 1e-9
    with pytest.raises(RuntimeError, match="duration"):
        sim.step()


def test_a_python_controller_is_checked():
    sim = levelsim.Simulation("tilt-5-0", {"duration": 1.0}, controller="python")
    with pytest.raises(ValueError, match="3 robots"):
        sim.set_controller_outputs([1.0, 2.0])
    with pytest.raises(ValueError, match="piston_force"):
        sim.set_controller_outputs([math.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="unknown keys"):
        sim.set_controller_outputs([{"piston_force": 1.0, "force": 2.0}, 0.0, 0.0])
    with pytest.raises(ValueError, match="past the scenario's duration"):
        sim.run_until(5.0)
    ours = levelsim.Simulation("tilt-5-0", {"duration": 1.0})
    with pytest.raises(ValueError, match="controller='python'"):
        ours.set_controller_outputs([0.0, 0.0, 0.0])
    # without leveling_active the team never starts: no force, the payload on its stops
    sim.run_until(1.0)
    assert sim.metrics()["status"] == "startup_not_done"
