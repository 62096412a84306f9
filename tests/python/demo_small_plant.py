"""Interim main job (until the ODE plant lands): three PayloadLeveler FMUs, stepped by fmpy,
level a rigid plate on three pistons standing on ground tilted 4 deg roll, -3 deg pitch.
Writes OUT/run.csv and prints one metrics line."""
import csv
import math
import pathlib
import sys

from leveler_util import Leveler, open_fmu
from test_closed_loop_small_plant import GROUND_PITCH, GROUND_ROLL, ROBOTS, height, plate_tilt


def main(fmu_path, out_dir):
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    unzip, md = open_fmu(fmu_path)
    cx = sum(p[0] for p in ROBOTS) / 3
    cy = sum(p[1] for p in ROBOTS) / 3
    levs = [Leveler(unzip, md, f"robot{i + 1}", {"robot_x": x, "robot_y": y, "centroid_x": cx,
                                                 "centroid_y": cy, "mode": 1, "force_bias": 5 * 9.81 / 3})
            for i, (x, y) in enumerate(ROBOTS)]
    m, c, load, stroke, h = 1.0, 30.0, 5 * 9.81 / 3, 0.25, 0.001
    L, V = [0.0] * 3, [0.0] * 3
    imu = (0.0, 0.0)
    tilts = []
    with open(out / "run.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "payload_roll_deg", "payload_pitch_deg"]
                   + [f"r{i + 1}_{k}" for i in range(3) for k in ("length", "target", "force")])
        for k in range(int(20 / h)):
            tops = [(x, y, height(x, y, GROUND_ROLL, GROUND_PITCH) + L[i]) for i, (x, y) in enumerate(ROBOTS)]
            if k % 20 == 0:
                imu = plate_tilt(tops)
            row = []
            for i, lev in enumerate(levs):
                lev.set(payload_roll=imu[0], payload_pitch=imu[1], piston_length=L[i], piston_velocity=V[i])
                lev.step(h)
                force, target = lev.get("piston_force", "piston_target")
                row += [L[i], target, force]
                V[i] += (force - load - c * V[i]) / m * h
                L[i] = min(max(L[i] + V[i] * h, 0.0), stroke)
            r, p = plate_tilt(tops)
            w.writerow([f"{(k + 1) * h:.3f}", math.degrees(r), math.degrees(p)] + row)
            if k * h > 10:
                tilts.append(math.hypot(math.degrees(r), math.degrees(p)))
    rms = math.sqrt(sum(t * t for t in tilts) / len(tilts))
    print(f"small-plant demo: tilt after 10 s: rms {rms:.4f} deg, max {max(tilts):.4f} deg; wrote {out / 'run.csv'}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
