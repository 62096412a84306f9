"""The standard suite (issue 37): ISO 8608 classes A-E, slopes, steps and real DEM windows, at three
speeds and with three teams, fixed seeds; every run's metrics into a scorecard (CSV, a markdown
table, a plot).

    python bench/suite.py --out DIR [--quick] [--jobs N] [--scheduler ADDRESS]
                          [--set KEY=VALUE ...] [--limit N]
    python bench/suite.py --report DIR     (the scorecard again from DIR/runs.csv)

The runs go through `levelsim.sweep` (the Python package): on local worker processes, or with
`--scheduler tcp://HOST:PORT` one task per run on a Dask cluster (`dask scheduler` and `dask
worker` started as processes); either way the same rows, bit for bit (the runs are
deterministic, and the scorecard leaves out wall-clock figures). What each run is:

- `iso`: `kind = "iso8608"`, classes A-E, 12 x 7 m at 0.05 m cells (wavelengths 0.2-12 m),
  seeds 1-4 (full) or 1 (quick);
- `slope`: `kind = "slope"`, 5, 10 and 15 deg, up (toward +x, the route's way), down and across;
  the team starts on it;
- `step`: flat ground with a step of 2, 4 or 6 cm across the route at x = 2.5 m;
- `dem`: the 12 windows of `bench/real_dem.py` (seed 0) at 0.15 and 0.25 m of relief, 7.5 m
  routes, written into DIR/dem;

at route speeds 0.04, 0.08 and 0.16 m/s (slopes and DEM windows at 0.08 only) and for the teams
`triangle` (the paper's three robots), `square` (four, 1 m apart, a 1.4 m payload) and `hexagon`
(six on 0.9 m, a 12 kg 2.2 x 2.0 m payload). Full: 306 runs; `--quick`: 27.

Passable, said before the run from the robots' limits: a step up to `robot.climb_height` (0.7 of
the 5 cm wheel radius: 3.5 cm), a slope under which the centroid law's piston lengths (the mean
at half the stroke) stay within the stroke less 1 cm at either end; ISO ground counts as
passable, and so does a DEM window unless levelsim's pre-run checks refuse its start pose (the
refusal names why: ground under the team no stroke spans, a payload that would rest on the
ground, a chassis tilted off its plate) or its survey of the route finds a rise the wheels
cannot climb (metrics.json `route_max_rise_m` above `robot.climb_height`: any ground, the steps'
verdict too). An impassable run must end stopped with a named reason (`impassable`,
`governor_stopped`, a start-up that would not level, `startup_not_level`) or be refused before
it runs (ground under the team that no stroke spans, a payload that would rest on the ground,
chassis tilted so unequally that a plate would slide off),
never `payload_sliding`, a tipped robot or a blow-up.
"""
import argparse
import csv
import json
import math
import os
import pathlib
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

TEAMS = {
    "triangle": {"robots": [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]},
    "square": {
        "robots": [[0.5, 0.5], [0.5, -0.5], [-0.5, 0.5], [-0.5, -0.5]],
        "payload.size": [1.4, 1.4, 0.02],
    },
    "hexagon": {
        "robots": [[0.9, 0.0], [0.45, 0.7794], [-0.45, 0.7794], [-0.9, 0.0], [-0.45, -0.7794],
                   [0.45, -0.7794]],
        "payload.size": [2.2, 2.0, 0.02],
        "payload.mass": 12.0,
    },
}
SPEEDS = [0.04, 0.08, 0.16]
CLASSES = ["A", "B", "C", "D", "E"]
SLOPES = [5.0, 10.0, 15.0]
DIRECTIONS = {"up": 0.0, "down": 180.0, "across": 90.0}
STEPS = [0.02, 0.04, 0.06]
STEP_AT = 2.5
ROUTE = 5.0
DEM_ROUTE = 7.5
STROKE, STROKE_MARGIN, MEAN_LENGTH = 0.25, 0.01, 0.125
CLIMB = 0.7 * 0.05  # robot.climb_height: 0.7 of the wheel radius
# the scorecard's columns after the case's own (metrics.json keys, no wall-clock figure)
METRICS = ["status", "fault", "route_completed", "mean_speed_ratio", "time_to_goal_s",
           "tilt_driving_p95_deg", "tilt_driving_max_deg", "tilt_max_deg", "piston_energy_j",
           "saturated_s", "slip_angle_p95_deg", "slip_angle_max_deg", "governor_limited_s",
           "route_max_rise_m"]
STOPPED = ("impassable", "governor_stopped", "startup_not_level")
# how the plant's start-pose refusals begin (plant-ode/src/world.rs check_start: no stroke spans
# the ground under the team, the payload would rest on the ground, the chassis tilt unequally)
START_REFUSAL = "plant configuration: start: the ground under"


def duration(route, speed):
    """Start-up and settling (about 10 s), the route at half again its time, 10 s to spare: the
    upper bound (suite.toml's `end_after_goal` ends a run 5 s after its team arrives)."""
    return round(20.0 + 1.5 * route / speed, 1)


def slope_passable(team, grade_deg, direction_deg):
    """Whether the pistons span a plane of this grade under the team: the centroid law keeps
    the mean length at `controller.mean_length` (half the stroke), so robot i needs `L_i =
    mean - (h_i - mean(h))`, which must stay within the stroke less 1 cm at either end (the
    governor's margin)."""
    d = math.radians(direction_deg)
    h = [math.tan(math.radians(grade_deg)) * (x * math.cos(d) + y * math.sin(d))
         for x, y in TEAMS[team]["robots"]]
    mean = sum(h) / len(h)
    lengths = [MEAN_LENGTH - (x - mean) for x in h]
    return all(STROKE_MARGIN <= x <= STROKE - STROKE_MARGIN for x in lengths)


def dem_files(out):
    """The real DEM windows (bench/real_dem.py, seed 0) in out/dem: their names."""
    import real_dem
    d = out / "dem"
    names = sorted(p.stem for p in d.glob("r*.tif")) if d.is_dir() else []
    return names if len(names) == 24 else real_dem.make(d, 12, 0)


def cases(out, quick):
    """Every run: (its description, its overrides)."""
    runs = []

    def add(group, ground, team, speed, terrain, route, passable, extra=()):
        o = {k: v for k, v in TEAMS[team].items()}
        o.update({"terrain": terrain, "path.speed": speed,
                  "duration": duration(route, speed)})
        o.update(extra)
        runs.append(({"group": group, "ground": ground, "team": team, "speed": speed,
                      "passable": passable}, o))

    iso = lambda c, s: {"kind": "iso8608", "size_x": 12.0, "size_y": 7.0, "center_x": 3.5,
                        "cell": 0.05, "class": c, "seed": s, "flat_radius": 1.6,
                        "flat_blend": 0.5}
    flat = lambda h: {"kind": "flat",
                      "features": [{"kind": "step", "at": [STEP_AT, 0.0], "height": h,
                                    "direction_deg": 0.0}],
                      "features_area": {"x": [-2.5, 9.5], "y": [-3.5, 3.5], "cell": 0.02}}
    slope = lambda g, d: {"kind": "slope", "grade_deg": g, "direction_deg": d}
    if quick:
        for c in CLASSES:
            for team in TEAMS:
                add("iso", f"iso {c}", team, 0.08, iso(c, 1), ROUTE, True)
        for c in ["C", "E"]:
            add("iso", f"iso {c}", "triangle", 0.16, iso(c, 1), ROUTE, True)
        for g, d in [(5.0, "up"), (15.0, "up"), (10.0, "across")]:
            ok = slope_passable("triangle", g, DIRECTIONS[d])
            add("slope", f"slope {g:g} deg {d}", "triangle", 0.08, slope(g, DIRECTIONS[d]),
                ROUTE, ok)
        for h in STEPS:
            add("step", f"step {h * 100:g} cm", "triangle", 0.08, flat(h), ROUTE, h <= CLIMB)
        names = dem_files(out)
        for name in ["r15-00", "r15-01", "r25-00", "r25-01"]:
            add("dem", f"dem {name}", "triangle", 0.08, dem_terrain(out, name), DEM_ROUTE, True,
                {"path.waypoints": [[0.0, 0.0], [DEM_ROUTE, 0.0]]})
        assert set(["r15-00", "r25-01"]) <= set(names)
        return runs
    for c in CLASSES:
        for speed in SPEEDS:
            for team in TEAMS:
                for seed in [1, 2, 3, 4]:
                    add("iso", f"iso {c}", team, speed, iso(c, seed), ROUTE, True)
    for g in SLOPES:
        for d, deg in DIRECTIONS.items():
            for team in TEAMS:
                ok = slope_passable(team, g, deg)
                add("slope", f"slope {g:g} deg {d}", team, 0.08, slope(g, deg), ROUTE, ok)
    for h in STEPS:
        for speed in SPEEDS:
            for team in TEAMS:
                add("step", f"step {h * 100:g} cm", team, speed, flat(h), ROUTE, h <= CLIMB)
    for name in dem_files(out):
        for team in TEAMS:
            add("dem", f"dem {name}", team, 0.08, dem_terrain(out, name), DEM_ROUTE, True,
                {"path.waypoints": [[0.0, 0.0], [DEM_ROUTE, 0.0]]})
    return runs


def dem_terrain(out, name):
    return {"kind": "geotiff", "path": str((out / "dem" / (name + ".tif")).resolve()),
            "start": [500003.0, 4100003.0]}


def outcome(row):
    """How a run ended, for the scorecard: completed, stopped or refused (named), or what went
    wrong (`row` has the sweep's `status`: ok, fault or error)."""
    fault = (row.get("fault") or "").split(":")[0]
    if row.get("route_completed") in (True, "true", "True"):
        return "completed"
    if row.get("status") == "error":
        return "refused: " + (row.get("fault") or "")[:120]
    if fault in STOPPED:
        return "stopped: " + fault
    if fault:
        return "failed: " + fault
    return "ran out of time"


def run(out, quick, jobs, scheduler, sets, limit=None):
    import levelsim
    runs = cases(out, quick)[:limit]
    fixed = {"controller_impl": "library"}
    for kv in sets:
        k, v = kv.split("=", 1)
        fixed[k] = levelsim_value(v)
    client = None
    if scheduler:
        from distributed import Client
        client = Client(scheduler)
    t0 = time.monotonic()
    df = levelsim.sweep(str(HERE / "suite.toml"), cases=[o for _, o in runs], set=fixed,
                        client=client, jobs=jobs)
    wall = time.monotonic() - t0
    rows = []
    for (desc, _), (_, r) in zip(runs, df.iterrows()):
        m = {k: r.get(k) for k in METRICS}
        if r["status"] == "error":
            m["status"], m["fault"] = "error", r["error"]
        row = {**desc, **{k: clean(v) for k, v in m.items()}}
        row["outcome"] = outcome(row)
        if (desc["group"] == "dem" and row["status"] == "error"
                and START_REFUSAL in (row["fault"] or "")):
            # a DEM window whose start pose the pre-run checks refuse (no stroke spans the ground
            # under the team, the payload would rest on it, a chassis tilted off its plate):
            # impassable from where it starts, said before the run
            row["passable"] = False
        rise = row.get("route_max_rise_m")
        if rise is not None and rise > fixed.get("robot.climb_height", CLIMB):
            # the route's survey (levelsim, before the run) found a rise the wheels cannot
            # climb on some robot's path: the team must stop in front of it
            row["passable"] = False
        rows.append(row)
    s = write(out, rows)
    cores = jobs or (len(os.sched_getaffinity(0)) if client is None else None)
    timing = {"runs": len(rows), "wall_s": round(wall, 1), "workers": cores,
              "scheduler": scheduler}
    if cores:
        timing["runs_per_core_hour"] = round(len(rows) / (wall * cores / 3600.0))
    (out / "timing.json").write_text(json.dumps(timing, indent=2) + "\n")
    return s, timing


def levelsim_value(text):
    """A --set value as TOML reads it (a bare word is a string)."""
    import tomllib
    try:
        return tomllib.loads("v = " + text)["v"]
    except tomllib.TOMLDecodeError:
        return text


def clean(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return None
    if hasattr(v, "item"):
        v = v.item()
    return v


COLUMNS = ["group", "ground", "team", "speed", "passable", "outcome"] + METRICS


def write(out, rows):
    with open(out / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(r.get(k)) for k in COLUMNS})
    # the scorecard from the file as written (what --report reads)
    return report(out, read(out))


def fmt(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def read(out):
    rows = list(csv.DictReader(open(out / "runs.csv")))
    for r in rows:
        r["speed"] = float(r["speed"])
        r["passable"] = r["passable"] == "true"
        for k in ["mean_speed_ratio", "tilt_driving_p95_deg", "tilt_driving_max_deg",
                  "piston_energy_j", "saturated_s", "slip_angle_p95_deg", "slip_angle_max_deg",
                  "route_max_rise_m"]:
            r[k] = float(r[k]) if r[k] else None
    return rows


def quantile(v, q):
    v = sorted(x for x in v if x is not None)
    if not v:
        return None
    k = (len(v) - 1) * q
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def summary(rows):
    """The scorecard's headline figures."""
    passable = [r for r in rows if r["passable"]]
    impassable = [r for r in rows if not r["passable"]]
    done = [r for r in passable if r["outcome"] == "completed"]
    bad_stops = [r for r in impassable if not r["outcome"].startswith(("stopped", "refused"))]
    return {
        "runs": len(rows),
        "passable": len(passable),
        "completed": len(done),
        "completion_rate": len(done) / len(passable) if passable else None,
        "impassable": len(impassable),
        "impassable_stopped_in_front": len(impassable) - len(bad_stops),
        "impassable_not_stopped": [f"{r['ground']} {r['team']} {r['speed']}: {r['outcome']}"
                                   for r in bad_stops],
        # DEM windows counted impassable because the pre-run checks refused their start pose
        "dem_refused_at_start": [f"{r['ground']} {r['team']} {r['speed']}" for r in impassable
                                 if r["group"] == "dem" and START_REFUSAL in r["outcome"]],
        # DEM windows counted impassable because the route's survey found a rise above the
        # climb height the runs were given (the rest of the DEM's impassable: start refusals)
        "dem_rise_above_climb": [f"{r['ground']} {r['team']} {r['speed']}: {r['route_max_rise_m']:.4f} m"
                                 for r in impassable if r["group"] == "dem"
                                 and START_REFUSAL not in r["outcome"]
                                 and r.get("route_max_rise_m") is not None],
        "not_completed": [f"{r['ground']} {r['team']} {r['speed']}: {r['outcome']}"
                          for r in passable if r["outcome"] != "completed"],
        "tilt_driving_p95_deg_median": quantile([r["tilt_driving_p95_deg"] for r in done], 0.5),
        "tilt_driving_max_deg_max": max((r["tilt_driving_max_deg"] or 0.0 for r in done),
                                        default=None),
    }


def g3(v):
    return "" if v is None else f"{v:.3g}"


def report(out, rows):
    s = summary(rows)
    (out / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
    lines = [
        "# Scorecard",
        "",
        f"{s['runs']} runs: {s['completed']} of {s['passable']} passable completed "
        f"({100 * (s['completion_rate'] or 0):.1f} %); {s['impassable_stopped_in_front']} of "
        f"{s['impassable']} impassable stopped in front with a named reason"
        f" ({len(s['dem_refused_at_start'])} of them DEM windows whose start the pre-run checks"
        f" refuse, {len(s['dem_rise_above_climb'])} whose route's survey finds a rise above the"
        f" climb height).",
        "",
        "## ISO 8608 classes: tilt p95 / max while driving [deg] (median over seeds), completed",
        "",
    ]
    iso = [r for r in rows if r["group"] == "iso"]
    speeds = sorted({r["speed"] for r in iso})
    teams = [t for t in TEAMS if any(r["team"] == t for r in iso)]
    head = "| class | " + " | ".join(f"{t} {v:g} m/s" for t in teams for v in speeds) + " |"
    lines += [head, "|" + "---|" * (1 + len(teams) * len(speeds))]
    for c in CLASSES:
        cells = []
        for t in teams:
            for v in speeds:
                rs = [r for r in iso if r["ground"] == f"iso {c}" and r["team"] == t
                      and r["speed"] == v]
                if not rs:
                    cells.append("")
                    continue
                ok = sum(r["outcome"] == "completed" for r in rs)
                cells.append(f"{g3(quantile([r['tilt_driving_p95_deg'] for r in rs], 0.5))} / "
                             f"{g3(quantile([r['tilt_driving_max_deg'] for r in rs], 0.5))}, "
                             f"{ok}/{len(rs)}")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    lines += ["", "## Every other run", "",
              "| ground | team | speed [m/s] | passable | outcome | tilt p95 / max driving [deg] "
              "| speed ratio | piston energy [J] | saturated [s] |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["group"] == "iso":
            continue
        lines.append(f"| {r['ground']} | {r['team']} | {r['speed']:g} | "
                     f"{'yes' if r['passable'] else 'no'} | {r['outcome']} | "
                     f"{g3(r['tilt_driving_p95_deg'])} / {g3(r['tilt_driving_max_deg'])} | "
                     f"{g3(r['mean_speed_ratio'])} | {g3(r['piston_energy_j'])} | "
                     f"{g3(r['saturated_s'])} |")
    (out / "scorecard.md").write_text("\n".join(lines) + "\n")
    plot(out, rows)
    return s


def plot(out, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    iso = [r for r in rows if r["group"] == "iso"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8), dpi=110,
                                 gridspec_kw={"width_ratios": [3, 2]})
    x = range(len(CLASSES))
    for k, t in enumerate(TEAMS):
        for j, v in enumerate(sorted({r["speed"] for r in iso})):
            ys = [quantile([r["tilt_driving_p95_deg"] for r in iso
                            if r["ground"] == f"iso {c}" and r["team"] == t and r["speed"] == v],
                           0.5) for c in CLASSES]
            if any(y is not None for y in ys):
                ax.plot(x, [y if y is not None else math.nan for y in ys],
                        marker="osv"[k], color=f"C{j}", linestyle=["-", "--", ":"][k],
                        label=f"{t}, {v:g} m/s")
    ax.set_xticks(list(x), CLASSES)
    ax.set_yscale("log")
    ax.set_xlabel("ISO 8608 class")
    ax.set_ylabel("payload tilt p95 while driving [deg]")
    ax.set_title("tilt against class (median over seeds)")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    groups = ["iso " + c for c in CLASSES] + ["slope", "step", "dem"]
    rates = []
    for g in groups:
        rs = [r for r in rows if r["passable"] and (r["ground"] == g or r["group"] == g)]
        rates.append(100 * sum(r["outcome"] == "completed" for r in rs) / len(rs) if rs else 0)
    bx.bar(range(len(groups)), rates, color="C2")
    bx.set_xticks(range(len(groups)), groups, rotation=45, ha="right", fontsize=7)
    bx.set_ylim(0, 105)
    bx.set_ylabel("passable runs completed [%]")
    bx.set_title("completion")
    fig.tight_layout()
    fig.savefig(out / "scorecard.png")
    plt.close(fig)


def iso_figure(path):
    """The ISO 8608 classes A-H as PSD bands (class bounds, geometric mean), the band the
    suite's 12 m ground carries, and the profile RMS each class gives over it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n0 = 0.1
    n = [10 ** (k / 20) for k in range(-40, 21)]
    fig, ax = plt.subplots(figsize=(9, 4), dpi=110)
    band = (1 / 12.0, 1 / 0.2)
    ax.axvspan(*band, color="0.92", label="the suite's band (wavelengths 0.2-12 m)")
    for k, c in enumerate("ABCDEFGH"):
        gd = 16e-6 * 4 ** k
        ax.fill_between(n, [gd / 2 * (x / n0) ** -2 for x in n], [gd * 2 * (x / n0) ** -2 for x in n],
                        color=f"C{k}", alpha=0.18, linewidth=0)
        rms = math.sqrt(gd * n0 ** 2 * (1 / band[0] - 1 / band[1]))
        ax.plot(n, [gd * (x / n0) ** -2 for x in n], color=f"C{k}",
                label=f"{c}: Gd(n0) = {gd * 1e6:g}e-6 m^3, RMS {rms * 1e3:.1f} mm")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(0.01, 10)
    ax.set_ylim(1e-9, 1)
    ax.set_xlabel("spatial frequency n [cycles/m]")
    ax.set_ylabel("displacement PSD Gd(n) [m^3]")
    ax.set_title("ISO 8608 road classes (w = 2): mean and bounds")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=pathlib.Path)
    ap.add_argument("--quick", action="store_true", help="27 runs instead of 306")
    ap.add_argument("--jobs", type=int, help="local worker processes (default: one per core)")
    ap.add_argument("--scheduler", help="a Dask scheduler's address: one task per run there")
    ap.add_argument("--limit", type=int, metavar="N", help="only the first N runs (a smoke test)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="an override for every run (e.g. controller.preview=false)")
    ap.add_argument("--report", type=pathlib.Path, metavar="DIR",
                    help="write the scorecard again from DIR/runs.csv")
    ap.add_argument("--iso-figure", type=pathlib.Path, metavar="PNG",
                    help="draw the ISO 8608 classes (the book's figure) and exit")
    a = ap.parse_args()
    if a.iso_figure:
        iso_figure(a.iso_figure)
        return
    if a.report:
        print(json.dumps(report(a.report, read(a.report)), indent=2))
        return
    if not a.out:
        ap.error("--out DIR is required")
    a.out.mkdir(parents=True, exist_ok=True)
    s, timing = run(a.out, a.quick, a.jobs, a.scheduler, a.set, a.limit)
    print(json.dumps({**s, **timing}, indent=2))


if __name__ == "__main__":
    main()
