"""The map of where the leveler stops working (issue 38): the paper's law with its shipped gains,
and with gains retuned for an electric drive, over the IMU's latency, the drive's backlash and
time constant, and the attitude filter, on the paper's heightmap run and on the suite's ISO 8608
class D ground (bench/suite.toml, seed 1, 0.08 m/s).

    python bench/device_map.py --out DIR [--jobs N] [--quick]

Each row is one run: the ideal robot with one model or one figure changed, or the realistic
robot (`REALISTIC`: a MEMS IMU with its filter and the DC-screw drive of the preset) with one
figure changed. Writes DIR/map.csv (every run's metrics), DIR/map.md (the table) and DIR/map.png
(tilt p95 and max while driving against each axis); prints the table. A run is *unstable* when
it stopped on a fault or its tilt while driving exceeded `UNSTABLE_DEG` (flagged in the table).

Where the loop goes unstable is found apart from the driving runs, where the ground's own
disturbance hides it: the team stands on flat ground (`tilt-0-0`) for 30 s with the IMU
latency raised in 10 ms steps; a stable loop comes to rest, an unstable one rings in a
self-sustained oscillation (a limit cycle: the pistons' speed limit bounds it) whose
peak-to-peak swing over the last 10 s exceeds `LIMIT_CYCLE_DEG`.
"""
import argparse
import math
import os
import pathlib
import sys

import levelsim

HERE = pathlib.Path(__file__).resolve().parent
UNSTABLE_DEG = 1.0
LIMIT_CYCLE_DEG = 0.02
ROOT = HERE.parent

# the realistic robot: a MEMS IMU at 200 Hz with its complementary filter, the DC-screw drives
REALISTIC = {"imu.model": "mems", "imu.rate": 200.0, "actuator.model": "dc-screw"}
# the shipped PID gains are tuned for the ideal drive, a force source; a DC-screw drive is a
# velocity source (speed ~ duty), whose loop wants more proportional gain and damping
RETUNED = {"controller.kp": 80000.0, "controller.ki": 20000.0, "controller.kd": 500.0}

GROUNDS = {
    "heightmap": ("heightmap", {}),
    "iso-D": (str(HERE / "suite.toml"), {"terrain.class": "D", "terrain.seed": 1}),
}


def cases(quick: bool):
    """(axis, value, overrides) per run, ground aside."""
    lat = [0.0, 0.05, 0.1] if quick else [0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5]
    out = [("robot", "ideal", {}), ("robot", "realistic", dict(REALISTIC)),
           ("robot", "realistic, retuned", {**REALISTIC, **RETUNED})]
    # the IMU-to-force delay on the ideal robot (the shipped gains)
    out += [("imu.latency [ms]", 1e3 * x, {"imu.latency": x}) for x in lat if x > 0]
    # the same on the realistic robot with the retuned gains
    out += [("imu.latency, realistic retuned [ms]", 1e3 * x,
             {**REALISTIC, **RETUNED, "imu.latency": x}) for x in lat]
    if not quick:
        for f in ["complementary", "mahony"]:
            out.append(("imu.filter (MEMS, ideal drive)", f,
                        {"imu.model": "mems", "imu.rate": 200.0, "imu.filter": f}))
        for tau in [0.3, 1.0, 3.0, 10.0]:
            out.append(("imu.filter_time_constant (MEMS, ideal drive) [s]", tau,
                        {"imu.model": "mems", "imu.rate": 200.0, "imu.filter_time_constant": tau}))
        for b in [0.0, 0.0005, 0.001, 0.002]:
            out.append(("actuator.backlash, retuned [mm]", 1e3 * b,
                        {**REALISTIC, **RETUNED, "actuator.backlash": b}))
        for tau in [0.005, 0.02, 0.05, 0.1, 0.2]:
            out.append(("actuator.time_constant, retuned [ms]", 1e3 * tau,
                        {**REALISTIC, **RETUNED, "actuator.time_constant": tau}))
    return out


def unstable(row) -> bool:
    tilt = row.get("tilt_driving_max_deg")
    return row["status"] != "ok" or tilt is None or not (tilt <= UNSTABLE_DEG)


def fmt(x, nd=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{nd}f}" if isinstance(x, float) else str(x)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=pathlib.Path)
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    ap.add_argument("--quick", action="store_true", help="a few rows only (CI-size)")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for gname, (scenario, fixed) in GROUNDS.items():
        cs = cases(a.quick)
        df = levelsim.sweep(scenario, cases=[c for _, _, c in cs], set=fixed, jobs=a.jobs)
        for (axis, value, _), (_, r) in zip(cs, df.iterrows()):
            r = r.to_dict()
            rows.append({"ground": gname, "axis": axis, "value": value, "status": r["status"],
                         "fault": r.get("fault") if isinstance(r.get("fault"), str) else "",
                         "tilt_driving_p95_deg": r.get("tilt_driving_p95_deg"),
                         "tilt_driving_max_deg": r.get("tilt_driving_max_deg"),
                         "completed": r.get("route_completed")})
    import csv
    with open(a.out / "map.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]) + ["unstable"])
        w.writeheader()
        for r in rows:
            w.writerow({**r, "unstable": unstable(r)})
    lines = ["| ground | what | value | tilt p95 driving [deg] | tilt max driving [deg] | |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        flag = f"over {UNSTABLE_DEG} deg" if unstable(r) else ""
        if r["status"] != "ok":
            flag = f"{r['status']}: {r['fault'][:60]}"
        lines.append(f"| {r['ground']} | {r['axis']} | {fmt(r['value'], 1) if isinstance(r['value'], float) else r['value']} "
                     f"| {fmt(r['tilt_driving_p95_deg'])} | {fmt(r['tilt_driving_max_deg'])} | {flag} |")
    table = "\n".join(lines) + "\n"
    (a.out / "map.md").write_text(table)
    print(table)
    onset = stability(a.out, a.jobs, a.quick)
    (a.out / "stability.md").write_text(onset)
    print(onset)
    plot(rows, a.out / "map.png")
    return 0


def ringing(out_dir: pathlib.Path, overrides: dict) -> float:
    """The oscillation over the last 10 s of 30 s standing on flat ground: the larger peak-to-peak
    swing of the payload's roll and pitch [deg] (a constant tilt, such as an accelerometer's
    bias leaves, is not a swing)."""
    import csv
    import subprocess
    cmd = [str(ROOT / "target/release/levelsim"), "run", "tilt-0-0", "--no-plots", "--out", str(out_dir),
           "--set", "duration=30"]
    for k, v in overrides.items():
        cmd += ["--set", f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}"]
    subprocess.run(cmd, check=False, capture_output=True)
    roll, pitch = [], []
    with open(out_dir / "run.csv") as f:
        for r in csv.DictReader(f):
            if float(r["time"]) >= 20.0:
                roll.append(float(r["payload_roll_deg"]))
                pitch.append(float(r["payload_pitch_deg"]))
    if not roll:
        return math.inf
    return max(max(roll) - min(roll), max(pitch) - min(pitch))


def stability(out: pathlib.Path, jobs: int, quick: bool) -> str:
    """The IMU latency at which each robot's loop starts to ring, standing on flat ground."""
    from concurrent.futures import ThreadPoolExecutor
    robots = {"ideal, shipped gains": {}, "realistic, retuned": {**REALISTIC, **RETUNED}}
    lats = [0.0, 0.02, 0.04, 0.05, 0.1] if quick else [0.01 * k for k in range(0, 11)] + [0.15, 0.2, 0.3]
    jobs_list = [(name, lat) for name in robots for lat in lats]

    def one(j):
        name, lat = j
        d = out / "stability" / f"{name.split(',')[0]}-{int(round(lat * 1000))}ms"
        d.mkdir(parents=True, exist_ok=True)
        return ringing(d, {**robots[name], "imu.latency": round(lat, 3)})

    with ThreadPoolExecutor(max_workers=max(jobs or 1, 1)) as ex:
        tilts = list(ex.map(one, jobs_list))
    lines = ["| robot | IMU latency [ms] | swing after 20 s standing, peak to peak [deg] | |",
             "|---|---|---|---|"]
    onset = {}
    for (name, lat), t in zip(jobs_list, tilts):
        rings = t > LIMIT_CYCLE_DEG
        if rings and name not in onset:
            onset[name] = lat
        lines.append(f"| {name} | {lat * 1e3:.0f} | {t:.4f} | {'rings' if rings else ''} |")
    lines.append("")
    for name in robots:
        ok = [lat for (n, lat), t in zip(jobs_list, tilts) if n == name and t <= LIMIT_CYCLE_DEG
              and lat < onset.get(name, 1e9)]
        at_rest = f"at rest up to {max(ok) * 1e3:.0f} ms, " if ok else ""
        rings = f"rings from {onset[name] * 1e3:.0f} ms" if name in onset else "rings at none tried"
        lines.append(f"- {name}: {at_rest}{rings}")
    return "\n".join(lines) + "\n"


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    axes = [ax for ax in dict.fromkeys(r["axis"] for r in rows) if ax not in ("robot", "imu.filter (MEMS, ideal drive)")
            and not ax.startswith("imu.latency, realistic")]
    fig, subs = plt.subplots(1, max(len(axes), 1), figsize=(4.2 * max(len(axes), 1), 3.6), squeeze=False)
    colours = {"heightmap": "#1f77b4", "iso-D": "#ff7f0e"}
    for sub, axis in zip(subs[0], axes):
        for g in GROUNDS:
            pts = [(r["value"], r["tilt_driving_p95_deg"], r["tilt_driving_max_deg"]) for r in rows
                   if r["ground"] == g and r["axis"] == axis and r["tilt_driving_max_deg"] is not None]
            if not pts:
                continue
            xs, p95, mx = zip(*sorted(pts))
            sub.plot(xs, p95, "o-", color=colours[g], label=f"{g} p95")
            sub.plot(xs, mx, "s--", color=colours[g], label=f"{g} max", alpha=0.7)
        sub.axhline(UNSTABLE_DEG, color="#555", lw=1, ls=":")
        sub.set_yscale("log")
        sub.set_xlabel(axis)
        sub.set_ylabel("tilt while driving [deg]")
        sub.grid(alpha=0.3)
    subs[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
