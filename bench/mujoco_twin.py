"""A MuJoCo twin of the `heightmap` scene's bare plant, to compare simulation speed honestly.

What it builds (MJCF generated here as a string, from plant-ode/src/config.rs defaults,
scenarios/heightmap.toml and plant-ode/src/world.rs):
  * the payload first: a free 5 kg box 1.6 x 2.6 x 0.02 m, 2 mm above the highest plate;
  * three robots at (-0.5, 1), (-0.5, -1), (0.5, 0.5): a free chassis box 0.30 x 0.20 x 0.10 m,
    5 kg, its bottom at the wheel centres, wheels 5 mm above the highest ground under them;
    four wheel bodies (spheres r = 5 cm, 0.2 kg, as ODE's wheel spheres) on hinges about the
    chassis' y at (+-0.10, +-0.13) m, each held at 0 rad/s by a velocity servo capped at 5 N m
    (ODE's hinge motor); a rod body (0.3 kg, 4 x 4 x 5 cm box inertia, no geom as in ODE) on a
    slide joint along the chassis' z, range [0, 0.25] m, driven by a velocity servo toward
    +0.03 m/s capped at 25 N (ODE's slider motor with bench bare's 25 N); a plate (0.16 x 0.16 x
    0.01 m, 0.2 kg) on a ball joint at the rod's top. No compliant stage (stage_travel = [0, 0]).
  * the terrain as an hfield of the same 241 x 101 samples (0.05 m), computed by an exact port
    of the `procedural` generator (SplitMix64, plant-ode/src/rng.rs and terrain.rs); it agrees
    with a heightmap replay.html's resampled "terrain" grid (11,431 points) to that grid's
    5-decimal rounding (max 5.0e-6 m), and MuJoCo's hfield returns it to 1.5e-8 m (float32).
  * collision filters as ODE's category/collide bits (MuJoCo's contype/conaffinity rule is the
    same), so the same pairs can touch: wheel-ground, plate-payload (mu 0.8), and the idle
    chassis-ground, chassis-chassis, chassis-payload, plate-ground, payload-ground.
What is the same: masses, inertias, geometry, joints and their axes and ranges, the start pose,
2 ms step, gravity, the actuation of `levelsim bench bare` (every piston pushed with 25 N at up to
0.03 m/s, robots commanded still: v = 0, yaw rate 0), the duration.
What differs (MuJoCo is not ODE):
  * generalized coordinates: the joints are exact, ODE's are maximal-coordinate constraints
    (ERP 0.2, CFM 1e-7). Motors are implicit velocity servos (implicitfast; kv 1e4 N s/m on the
    pistons, 100 N m s on the wheels, force-capped), not ODE's constraint rows: a piston runs
    load/kv slower than 0.03 m/s (0.029 and 0.028 m/s here). The solver is MuJoCo's (Newton,
    100 iterations, tolerance 1e-8 by default; --solver, --iterations) against QuickStep at
    levelsim's `default` preset (20 iterations, SOR 1.6 -- not PhysicsSpec::default's 50).
  * contacts: MuJoCo's soft contacts at solref 0.01 s, damping ratio 1 (MuJoCo's default is
    0.02; --solref): about 2e4 N/m at a wheel's mass, a fifth of ODE's 1e5 N/m (kp in series),
    a wheel resting 0.05-0.16 mm deep (ODE: about 0.7 mm, 0.5 of it its surface layer); 0.005 is
    about ODE's stiffness but makes robot 2's piston (it lifts 23 N of its 25 N) chatter, and
    costs Newton more iterations. MuJoCo's sphere meets the triangulated hfield (about 1.1
    contacts a wheel), levelsim's one analytic smooth contact a wheel; friction is combined by
    max, not sqrt(mu1 mu2) (the same for the pairs that touch).
  * at the piston's end stop ODE's end switch sets the target speed to 0; here the servo keeps
    pushing into the joint limit (nothing but mj_step in the timed loop).
  * levelsim's default wheels are `ray` (no wheel bodies). --structure closest compares this
    model with that; matched compares it with levelsim at physics.wheel_contact = "smooth"
    (wheel bodies on hinge motors, what this model has); welded (extra) gives MuJoCo ray-like
    wheels: the four spheres fixed to the chassis (5.8 kg with their inertia, as
    world.rs::chassis_with_wheels) against levelsim's ray wheels, exact while the robots stand.
Usage: .venv/bin/python bench/mujoco_twin.py [--structure closest|matched|welded] [--pin]
       [--seconds 20] [--repeat 3] [--check]
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import tempfile
import time

import mujoco
import numpy as np

ROBOTS = [(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)]  # scenarios/heightmap.toml
CHASSIS, MASS = (0.30, 0.20, 0.10), 5.0  # RobotSpec::default()
WHEEL_R, WHEEL_M, WHEELBASE, TRACK, WHEEL_TORQUE, WHEEL_MU = 0.05, 0.2, 0.20, 0.26, 5.0, 1.0
STROKE, ROD_M, ROD, PISTON_SPEED = 0.25, 0.3, (0.04, 0.04, 0.05), 0.03
PLATE, PLATE_M = (0.16, 0.01), 0.2
PAYLOAD_M, PAYLOAD, PAYLOAD_MU = 5.0, (1.6, 2.6, 0.02), 0.8  # PayloadSpec::default()
STEP, GRAVITY, FORCE = 0.002, 9.81, 25.0  # `default` preset step; bench.rs: set_inputs(i, 25, 0, 0)
TERRAIN = dict(size_x=12.0, size_y=5.0, center_x=4.0, center_y=0.0, cell=0.05, amplitude=0.03,
               wavelength=3.0, waves=6, seed=3, flat_radius=1.3, flat_blend=0.5)
# ODE's category bits (world.rs) -> MuJoCo contype; what each collides with -> conaffinity
GROUND, WHEEL, BODY, PLATE_BIT, LOAD = 1, 2, 4, 8, 16
MASK = {GROUND: WHEEL | BODY | LOAD | PLATE_BIT, WHEEL: GROUND, BODY: GROUND | LOAD | BODY,
        PLATE_BIT: LOAD | GROUND, LOAD: PLATE_BIT | GROUND | BODY}
U64 = (1 << 64) - 1
EXE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "target", "release", "levelsim")


class SplitMix64:
    """plant-ode/src/rng.rs."""

    def __init__(self, seed):
        self.s = seed & U64

    def uniform(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & U64
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & U64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & U64
        return ((z ^ (z >> 31)) >> 11) * (1.0 / (1 << 53))


def terrain(t=TERRAIN):
    """The `procedural` ground of terrain.rs: heights h[iy, ix] at x0 + ix dx, y0 + iy dy."""
    rng = SplitMix64(t["seed"] ^ 0x7465_7272_6169_6E00)
    waves = []
    for _ in range(t["waves"]):  # draw order: direction, wavelength, phase, amplitude
        d = rng.uniform() * 2 * math.pi
        lam = t["wavelength"] * (1.0 + rng.uniform())
        p = rng.uniform() * 2 * math.pi
        waves.append((d, lam, p, t["amplitude"] * (0.5 + 0.5 * rng.uniform())))
    nx, ny = round(t["size_x"] / t["cell"]) + 1, round(t["size_y"] / t["cell"]) + 1
    x0, y0 = t["center_x"] - t["size_x"] / 2, t["center_y"] - t["size_y"] / 2
    dx, dy = t["size_x"] / (nx - 1), t["size_y"] / (ny - 1)
    x, y = np.meshgrid(x0 + np.arange(nx) * dx, y0 + np.arange(ny) * dy)
    h = sum(a * np.sin((x * math.cos(d) + y * math.sin(d)) * (2 * math.pi) / lam + p)
            for d, lam, p, a in waves)
    u = np.clip((np.hypot(x, y) - t["flat_radius"]) / max(t["flat_blend"], 1e-9), 0, 1)
    return h * (u * u * (3 - 2 * u)), (x0, y0, dx, dy)


def height(grid, x, y):
    """Grid::height: bilinear, clamped to the grid."""
    h, (x0, y0, dx, dy) = grid
    ny, nx = h.shape
    fx, fy = min(max((x - x0) / dx, 0), nx - 1), min(max((y - y0) / dy, 0), ny - 1)
    ix, iy = min(int(fx), nx - 2), min(int(fy), ny - 2)
    tx, ty = fx - ix, fy - iy
    a = h[iy, ix] * (1 - tx) + h[iy, ix + 1] * tx
    return a * (1 - ty) + (h[iy + 1, ix] * (1 - tx) + h[iy + 1, ix + 1] * tx) * ty


def wheel_offsets():
    a, b, z = WHEELBASE / 2, TRACK / 2, -CHASSIS[2] / 2
    return [(a, b, z), (a, -b, z), (-a, b, z), (-a, -b, z)]  # 0, 2 left; 0, 1 front


def box_inertia(m, s):
    return (m / 12 * (s[1]**2 + s[2]**2), m / 12 * (s[0]**2 + s[2]**2), m / 12 * (s[0]**2 + s[1]**2))


def ray_chassis_inertia():
    """world.rs chassis_with_wheels: chassis box + four wheel spheres about the chassis centre
    (its products of inertia cancel by symmetry)."""
    zc = 4 * WHEEL_M * (-CHASSIS[2] / 2) / (MASS + 4 * WHEEL_M)
    i = [v + MASS * zc * zc * (k < 2) for k, v in enumerate(box_inertia(MASS, CHASSIS))]
    own = 0.4 * WHEEL_M * WHEEL_R**2
    for x, y, z in wheel_offsets():
        z -= zc
        i = [i[0] + own + WHEEL_M * (y * y + z * z), i[1] + own + WHEEL_M * (x * x + z * z),
             i[2] + own + WHEEL_M * (x * x + y * y)]
    return MASS + 4 * WHEEL_M, i


def f(*v):
    return " ".join(f"{x:.9g}" for x in v)


def col(bit):
    return f'contype="{bit}" conaffinity="{MASK[bit]}"'


def mjcf(structure, grid, solver="Newton", iterations=100, solref=0.01):
    h, (x0, y0, dx, dy) = grid
    ny, nx = h.shape
    lo, hi = float(h.min()), float(h.max())
    sx, sy = (nx - 1) * dx, (ny - 1) * dy
    # MuJoCo's elevation: first row at +y; it normalises the data to [0, 1] x size[2]
    elev = " ".join(f"{v:.9g}" for v in h[::-1].ravel())
    welded = structure == "welded"
    robots, acts, tops = [], [], []
    for i, (px, py) in enumerate(ROBOTS):
        g = max(height(grid, px + wx, py + wy) for wx, wy, _ in wheel_offsets())
        cz = g + WHEEL_R + 0.005 + CHASSIS[2] / 2
        rod_z = CHASSIS[2] / 2 + ROD[2] / 2 - 0.02  # rod centre above the chassis centre
        tops.append(cz + rod_z + ROD[2] / 2 + PLATE[1])
        wheels = []
        for k, (wx, wy, wz) in enumerate(wheel_offsets()):
            geom = (f'<geom type="sphere" size="{WHEEL_R}" pos="{f(wx, wy, wz)}" mass="{WHEEL_M}" '
                    f'friction="{WHEEL_MU}" {col(WHEEL)}/>')
            if welded:
                wheels.append(geom.replace(f' mass="{WHEEL_M}"', ""))
            else:
                wheels.append(f'<body name="wheel{i}{k}" pos="{f(wx, wy, wz)}"><joint name="hinge{i}{k}" '
                              f'type="hinge" axis="0 1 0"/>{geom.replace(f(wx, wy, wz), "0 0 0")}</body>')
                acts.append(f'<velocity name="wheel{i}{k}" joint="hinge{i}{k}" kv="100" '
                            f'forcelimited="true" forcerange="{-WHEEL_TORQUE} {WHEEL_TORQUE}"/>')
        inertial = ""
        if welded:
            m, inertia = ray_chassis_inertia()
            inertial = f'<inertial pos="0 0 0" mass="{m}" diaginertia="{f(*inertia)}"/>'
        c = f(*(s / 2 for s in CHASSIS))
        p = f(PLATE[0] / 2, PLATE[0] / 2, PLATE[1] / 2)
        robots.append(f"""
    <body name="chassis{i}" pos="{f(px, py, cz)}"><freejoint/>{inertial}
      <geom type="box" size="{c}" {'' if welded else f'mass="{MASS}"'} friction="0.5" {col(BODY)}/>
      {''.join(wheels)}
      <body name="rod{i}" pos="0 0 {f(rod_z)}">
        <joint name="piston{i}" type="slide" axis="0 0 1" range="0 {STROKE}" solreflimit="0.004 1"/>
        <inertial pos="0 0 0" mass="{ROD_M}" diaginertia="{f(*box_inertia(ROD_M, ROD))}"/>
        <body name="plate{i}" pos="0 0 {f(ROD[2] / 2 + PLATE[1] / 2)}">
          <joint name="ball{i}" type="ball" pos="0 0 {-PLATE[1] / 2}"/>
          <geom name="plate{i}" type="box" size="{p}" mass="{PLATE_M}" friction="{PAYLOAD_MU}" {col(PLATE_BIT)}/>
        </body>
      </body>
    </body>""")
        acts.insert(i, f'<velocity name="piston{i}" joint="piston{i}" kv="1e4" '
                       f'forcelimited="true" forcerange="{-abs(FORCE)} {abs(FORCE)}"/>')
    pz = max(tops) + 0.002 + PAYLOAD[2] / 2
    return f"""<mujoco model="levelsim-heightmap-twin-{structure}">
  <option timestep="{STEP}" gravity="0 0 {-GRAVITY}" integrator="implicitfast" solver="{solver}"
          iterations="{iterations}"/>
  <default><geom solref="{solref} 1" condim="3"/></default>
  <asset><hfield name="ground" nrow="{ny}" ncol="{nx}" size="{f(sx / 2, sy / 2, hi - lo, 0.1)}"
    elevation="{elev}"/></asset>
  <worldbody>
    <geom name="ground" type="hfield" hfield="ground" pos="{f(x0 + sx / 2, y0 + sy / 2, lo)}" friction="1" {col(GROUND)}/>
    <body name="payload" pos="0 0 {pz:.9g}"><freejoint/>
      <geom name="payload" type="box" size="{f(*(s / 2 for s in PAYLOAD))}" mass="{PAYLOAD_M}" friction="{PAYLOAD_MU}" {col(LOAD)}/>
    </body>{''.join(robots)}
  </worldbody>
  <actuator>{''.join(acts)}</actuator>
</mujoco>"""


def build(args, grid):
    m = mujoco.MjModel.from_xml_string(mjcf(args.structure, grid, args.solver, args.iterations, args.solref))
    d = mujoco.MjData(m)
    return m, d


def start(m, d):
    """bench bare's inputs, constant all run: each piston toward +0.03 m/s with 25 N, wheels still."""
    mujoco.mj_resetData(m, d)
    d.ctrl[:] = 0.0
    d.ctrl[:len(ROBOTS)] = PISTON_SPEED * math.copysign(1.0, FORCE)


def time_mujoco(m, d, n):
    start(m, d)
    step = mujoco.mj_step
    t0 = time.perf_counter()
    for _ in range(n):
        step(m, d)
    return n / (time.perf_counter() - t0)


def scenario_file(structure, tmp):
    """levelsim's scenario: heightmap, or heightmap with wheel bodies for `matched`
    (bench bare takes no --set, but its --scenario takes a file, and a file may extend)."""
    if structure != "matched":
        return "heightmap"
    path = os.path.join(tmp, "heightmap-smooth.toml")
    with open(path, "w") as fh:
        fh.write('extends = "heightmap"\n[physics]\nwheel_contact = "smooth"\n')
    return path


def time_levelsim(exe, scen, seconds, cpu):
    cmd = ["taskset", "-c", str(cpu), exe, "bench", "bare", "--scenario", scen, "--seconds", str(seconds)]
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])["steps_per_s"]


def roll_pitch(xmat):
    r = np.asarray(xmat).reshape(3, 3)
    return math.atan2(r[2, 1], r[2, 2]), -math.asin(max(-1.0, min(1.0, r[2, 0])))


def check(args, m, d, grid, scen):
    """Step the twin for the run's duration; say where the payload ends and whether it is sane."""
    start(m, d)
    name = lambda kind, n: mujoco.mj_name2id(m, kind, n)  # noqa: E731
    B, G, J = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_JOINT
    chassis = [name(B, f"chassis{i}") for i in range(len(ROBOTS))]
    plates = {name(G, f"plate{i}"): i for i in range(len(ROBOTS))}
    payload, ground = name(G, "payload"), name(G, "ground")
    wheel_geoms = [g for g in range(m.ngeom) if m.geom_contype[g] == WHEEL]
    tilt_max, gap, ncon, worst = 0.0, [np.inf, -np.inf], [], ""
    n = round(args.seconds / STEP)
    for k in range(n):
        mujoco.mj_step(m, d)
        ncon.append(d.ncon)
        if k % 25 == 0 or k == n - 1:
            for b in chassis:
                tilt_max = max(tilt_max, math.degrees(math.acos(min(1.0, d.xmat[b][8]))))
            for g in wheel_geoms if d.time >= 1.0 else []:  # settled: centre above ground - r
                x, y, z = d.geom_xpos[g]
                e = z - height(grid, x, y) - WHEEL_R
                gap = [min(gap[0], e), max(gap[1], e)]
            if any(payload in (c.geom1, c.geom2) and ground in (c.geom1, c.geom2) for c in d.contact[:d.ncon]):
                worst = worst or f"payload touched the ground at t = {d.time:.3f} s"
    touching = sorted({plates.get(c.geom1, plates.get(c.geom2)) for c in d.contact[:d.ncon]
                       if payload in (c.geom1, c.geom2) and (c.geom1 in plates or c.geom2 in plates)})
    roll, pitch = roll_pitch(d.xmat[name(B, "payload")])
    pistons = [float(d.qpos[m.jnt_qposadr[name(J, f"piston{i}")]]) for i in range(len(ROBOTS))]
    finite = bool(np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)))
    warnings = int(sum(w.number for w in d.warning))
    sane = (finite and warnings == 0 and not worst and tilt_max < 10 and -0.005 < gap[0]
            and gap[1] < 0.005 and touching == list(range(len(ROBOTS))))
    out = {"structure": args.structure, "sim_s": round(d.time, 6), "payload_z": float(d.xpos[name(B, "payload")][2]),
           "payload_roll_deg": math.degrees(roll), "payload_pitch_deg": math.degrees(pitch),
           "payload_xy": [float(v) for v in d.xpos[name(B, "payload")][:2]], "pistons_m": pistons,
           "chassis_tilt_max_deg": tilt_max, "wheel_gap_mm": [1e3 * gap[0], 1e3 * gap[1]],
           "plates_under_payload": [i + 1 for i in touching], "contacts_mean": float(np.mean(ncon)),
           "finite": finite, "mujoco_warnings": warnings, "fault": worst or None, "sane": sane}
    if os.path.exists(args.exe):  # levelsim's own bare plant over the same time, for comparison
        with tempfile.NamedTemporaryFile(suffix=".csv") as csv:
            subprocess.run([args.exe, "plant", scen, "--force", str(FORCE), "--duration", str(args.seconds),
                            "--step", "0.1", "--out", csv.name], check=True, capture_output=True)
            with open(csv.name) as fh:
                rows = fh.read().strip().splitlines()
            last = dict(zip(rows[0].split(","), map(float, rows[-1].split(","))))
        out["levelsim"] = {"payload_z": last["payload_z"],
                           "payload_roll_deg": math.degrees(last["payload_true_roll"]),
                           "payload_pitch_deg": math.degrees(last["payload_true_pitch"]),
                           "payload_xy": [last["payload_x"], last["payload_y"]],
                           "pistons_m": [last[f"robot[{i + 1}].piston_length"] for i in range(len(ROBOTS))]}
    print(json.dumps(out))
    return 0 if sane else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--structure", choices=["closest", "matched", "welded"], default="closest")
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds (bench bare's --seconds)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each, alternating; medians reported")
    ap.add_argument("--pin", action="store_true", help="pin this process to --cpu (levelsim always is)")
    ap.add_argument("--cpu", type=int, default=0)
    ap.add_argument("--exe", default=EXE, help="levelsim (default: target/release/levelsim)")
    ap.add_argument("--solver", choices=["Newton", "CG", "PGS"], default="Newton")
    ap.add_argument("--iterations", type=int, default=100, help="MuJoCo solver iterations (its default 100)")
    ap.add_argument("--solref", type=float, default=0.01,
                    help="contact time constant [s] (damping ratio 1); 0.005 is about ODE's stiffness")
    ap.add_argument("--check", action="store_true", help="step the twin once and report its final state")
    ap.add_argument("--xml", help="also write the MJCF here")
    args = ap.parse_args()
    if args.pin:
        os.sched_setaffinity(0, {args.cpu})
    grid = terrain()
    m, d = build(args, grid)
    if args.xml:
        with open(args.xml, "w") as fh:
            fh.write(mjcf(args.structure, grid, args.solver, args.iterations, args.solref))
    with tempfile.TemporaryDirectory() as tmp:
        scen = scenario_file(args.structure, tmp)
        if args.check:
            return check(args, m, d, grid, scen)
        n = round(args.seconds / STEP)
        mj, ls = [], []
        for _ in range(args.repeat):
            mj.append(time_mujoco(m, d, n))
            ls.append(time_levelsim(args.exe, scen, args.seconds, args.cpu))
    mjs, lss = statistics.median(mj), statistics.median(ls)
    print(json.dumps({
        "mujoco_steps_per_s": round(mjs, 1), "levelsim_steps_per_s": round(lss, 1),
        "plant_vs_mujoco": round(lss / mjs, 3), "structure": args.structure,
        "mujoco_version": mujoco.__version__, "bodies": m.nbody - 1,
        "levelsim_bodies": len(ROBOTS) * (3 if args.structure != "matched" else 7) + 1,
        "sim_s": args.seconds, "steps": n, "mujoco_solver": f"{args.solver}/{args.iterations}",
        "runs": args.repeat, "pinned": args.pin,
        "mujoco_runs": [round(x) for x in mj], "levelsim_runs": [round(x) for x in ls]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
