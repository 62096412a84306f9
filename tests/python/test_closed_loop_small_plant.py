"""Three PayloadLeveler FMUs (fmpy) closing the loop around a small plant written here: three
pistons (mass, viscous friction, load) on ground tilted in roll and pitch, under a rigid plate
through the three piston tops. The controller must drive the plate's tilt to zero."""
import math

import pytest

from leveler_util import Leveler, open_fmu

ROBOTS = [(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)]  # the paper's heightmap layout [m]
GROUND_ROLL, GROUND_PITCH = math.radians(4.0), math.radians(-3.0)
# Paper mode integrates the correction every IMU sample; with full gain a lagging piston piles
# up corrections (the paper is loose on this). A lower gain keeps it from overshooting.
GAIN = {0: 0.3, 1: 1.0}


def height(x, y, roll, pitch):
    """REP-103: height of (x, y) on a plane tilted by roll, pitch."""
    return -math.sin(pitch) * x + math.cos(pitch) * math.sin(roll) * y


def plate_tilt(tops):
    """Roll and pitch of the plane through three points (x, y, z)."""
    (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = tops
    # normal = (p2 - p1) x (p3 - p1)
    ux, uy, uz = x2 - x1, y2 - y1, z2 - z1
    vx, vy, vz = x3 - x1, y3 - y1, z3 - z1
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    if nz < 0:
        nx, ny, nz = -nx, -ny, -nz
    n = math.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx / n, ny / n, nz / n
    # body z axis in world = R[:,2] = (cy sp cr + sy sr, sy sp cr - cy sr, cp cr); yaw = 0
    pitch = math.asin(max(-1.0, min(1.0, nx)))
    roll = math.atan2(-ny, nz)
    return roll, pitch


@pytest.mark.parametrize("mode", [0, 1])
def test_closed_loop_drives_tilt_to_zero(leveler_fmu, mode):
    unzip, md = open_fmu(leveler_fmu)
    cx = sum(p[0] for p in ROBOTS) / 3
    cy = sum(p[1] for p in ROBOTS) / 3
    levs = [Leveler(unzip, md, f"robot{i + 1}",
                    {"robot_x": x, "robot_y": y, "centroid_x": cx, "centroid_y": cy, "mode": mode,
                     "force_bias": 5.0 * 9.81 / 3, "leveling_gain": GAIN[mode]})
            for i, (x, y) in enumerate(ROBOTS)]
    m, c, load, stroke, h = 1.0, 30.0, 5.0 * 9.81 / 3, 0.25, 0.001
    L = [0.0, 0.0, 0.0]
    V = [0.0, 0.0, 0.0]
    imu = (0.0, 0.0)
    tilt_at_start = None
    for k in range(int(20.0 / h)):
        tops = [(x, y, height(x, y, GROUND_ROLL, GROUND_PITCH) + L[i]) for i, (x, y) in enumerate(ROBOTS)]
        if k % 20 == 0:  # IMU at 50 Hz, held between samples
            imu = plate_tilt(tops)
        forces = []
        for i, lev in enumerate(levs):
            lev.set(payload_roll=imu[0], payload_pitch=imu[1], piston_length=L[i], piston_velocity=V[i])
            lev.step(h)
            forces.append(lev.get("piston_force")[0])
        active = all(lev.fmu.getBoolean([lev.vr["leveling_active"]])[0] for lev in levs)
        if active and tilt_at_start is None:
            tilt_at_start = plate_tilt(tops)
        for i in range(3):  # semi-implicit Euler, hard stroke limits
            V[i] += (forces[i] - load - c * V[i]) / m * h
            L[i] += V[i] * h
            if L[i] < 0 or L[i] > stroke:
                L[i] = min(max(L[i], 0.0), stroke)
                V[i] = 0.0
    assert tilt_at_start is not None, "start-up never finished"
    # before leveling the plate follows the ground (about 4 and -3 degrees)
    assert abs(math.degrees(tilt_at_start[0]) - 4.0) < 0.5
    assert abs(math.degrees(tilt_at_start[1]) + 3.0) < 0.5
    roll, pitch = plate_tilt([(x, y, height(x, y, GROUND_ROLL, GROUND_PITCH) + L[i])
                              for i, (x, y) in enumerate(ROBOTS)])
    assert abs(math.degrees(roll)) < 0.01, math.degrees(roll)
    assert abs(math.degrees(pitch)) < 0.01, math.degrees(pitch)
    if mode == 0:
        # paper mode with the centroid form: the targets' corrections sum to zero, so the mean
        # length stays at the mean (measured mode has no such anchor: it may wander)
        assert sum(L) / 3 == pytest.approx(0.125, abs=1e-3)
    for lev in levs:
        lev.free()
