"""The controllers ranked on the same ground: uncontrolled, the paper's plane law (feedback alone),
the paper law with the look-ahead's preview (the shipped default) and TeamLeveler (one
model-predictive leveler for the team), on the rough-ground campaign's 4 cm class (bench/fractal.toml,
30 seeds, its route speed) and the standard suite's ISO 8608 classes C-E (bench/suite.toml, 0.08
m/s, triangle, square and hexagon, seeds 1-2). One `levelsim sweep` of every run; writes
DIR/ranking.csv (a row per run), DIR/ranking.md (tilt p95 and max while driving per ground and
controller, saturated time, piston energy, completion), DIR/ranking.json and DIR/ranking.png.

    python bench/ranking.py --out DIR [--jobs N] [--quick]   (about 8 min on 2 cores; --quick: 5 seeds, one ISO seed)
"""
import argparse
import csv
import json
import math
import pathlib
import statistics
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
EXE = str(ROOT / "target" / "release" / "levelsim")
sys.path.insert(0, str(HERE))
import suite  # noqa: E402  (the suite's teams and ground)

CONTROLLERS = {
    "uncontrolled": {"controller.leveling": False},
    "paper": {"controller.preview": False},
    "paper + preview": {},
    "TeamLeveler": {"controller.leveler": "team"},
}
METRICS = ["status", "fault", "route_completed", "tilt_driving_p95_deg", "tilt_driving_max_deg",
           "saturated_s", "piston_energy_j", "mean_speed_ratio"]


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def grounds(quick):
    """(ground label, team, base scenario, its overrides) for every ground of the ranking."""
    out = []
    for seed in range(1, (5 if quick else 30) + 1):
        out.append(("campaign 4 cm", "triangle", "fractal.toml",
                    {"terrain.rms": 0.04, "terrain.seed": seed}))
    for c in ["C", "D", "E"]:
        for team in suite.TEAMS:
            for seed in ([1] if quick else [1, 2]):
                o = dict(suite.TEAMS[team])
                o.update({"terrain": {"kind": "iso8608", "size_x": 12.0, "size_y": 7.0,
                                      "center_x": 3.5, "cell": 0.05, "class": c, "seed": seed,
                                      "flat_radius": 1.6, "flat_blend": 0.5},
                          "path.speed": 0.08, "duration": suite.duration(suite.ROUTE, 0.08)})
                out.append((f"iso {c}", team, "suite.toml", o))
    return out


def flatten(prefix, v, out):
    if isinstance(v, dict) and prefix in ("", "payload", "robot"):
        for k, x in v.items():
            flatten(f"{prefix}.{k}" if prefix else k, x, out)
    elif isinstance(v, dict):
        for k, x in v.items():
            flatten(f"{prefix}.{k}", x, out)
    else:
        out[prefix] = v


def sweep(out, quick, jobs):
    """One sweep file per base scenario (the campaign's and the suite's), every controller on
    every ground; returns the rows with their ground, team and controller."""
    rows = []
    for base in ["fractal.toml", "suite.toml"]:
        cases = []
        for ground, team, b, o in grounds(quick):
            if b != base:
                continue
            for name, c in CONTROLLERS.items():
                flat = {}
                flatten("", {**o, **c}, flat)
                cases.append(((ground, team, name, o.get("terrain.seed") or o["terrain"]["seed"]), flat))
        text = [f"scenario = {json.dumps(str(HERE / base))}", "", "[set]",
                'controller_impl = "fmu"', ""]
        for _, flat in cases:
            text.append("[[cases]]")
            text += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in flat.items()]
            text.append("")
        f = out / f"ranking-{base}"
        f.write_text("\n".join(text))
        d = out / f"sweep-{base.removesuffix('.toml')}"
        cmd = [EXE, "sweep", str(f), "--out", str(d)] + (["--jobs", str(jobs)] if jobs else [])
        r = subprocess.run(cmd, capture_output=True, text=True)
        if not (d / "sweep.csv").is_file():
            raise RuntimeError(r.stderr)
        got = list(csv.DictReader(open(d / "sweep.csv")))
        assert len(got) == len(cases), (len(got), len(cases))
        for (desc, _), g in zip(cases, got):
            rows.append({"ground": desc[0], "team": desc[1], "controller": desc[2], "seed": desc[3],
                         **{k: g.get(k, "") for k in METRICS}})
    return rows


def num(x):
    try:
        v = float(x)
        return v if math.isfinite(v) else None
    except (TypeError, ValueError):
        return None


def summary(rows):
    out = {}
    for ground in dict.fromkeys(r["ground"] for r in rows):
        out[ground] = {}
        for c in CONTROLLERS:
            rs = [r for r in rows if r["ground"] == ground and r["controller"] == c]
            p95 = [v for v in (num(r["tilt_driving_p95_deg"]) for r in rs) if v is not None]
            mx = [v for v in (num(r["tilt_driving_max_deg"]) for r in rs) if v is not None]
            e = [v for v in (num(r["piston_energy_j"]) for r in rs) if v is not None]
            sat = [v for v in (num(r["saturated_s"]) for r in rs) if v is not None]
            out[ground][c] = {
                "runs": len(rs),
                "completed": sum(r["route_completed"] == "true" for r in rs),
                "tilt_p95_median_deg": statistics.median(p95) if p95 else None,
                "tilt_p95_worst_deg": max(p95) if p95 else None,
                "tilt_max_median_deg": statistics.median(mx) if mx else None,
                "tilt_max_worst_deg": max(mx) if mx else None,
                "saturated_s_mean": statistics.mean(sat) if sat else None,
                "piston_energy_j_median": statistics.median(e) if e else None,
            }
        # TeamLeveler against the paper law with preview, run by run (same ground, team, seed)
        key = lambda r: (r["team"], r["seed"])
        a = {key(r): num(r["tilt_driving_p95_deg"]) for r in rows
             if r["ground"] == ground and r["controller"] == "paper + preview"}
        b = {key(r): num(r["tilt_driving_p95_deg"]) for r in rows
             if r["ground"] == ground and r["controller"] == "TeamLeveler"}
        ratios = [b[k] / a[k] for k in a if k in b and a[k] and b[k] is not None]
        out[ground]["team_vs_preview_p95_ratio_median"] = statistics.median(ratios) if ratios else None
        out[ground]["team_vs_preview_p95_ratio_worst"] = max(ratios) if ratios else None
    return out


def g(v, f=".4f"):
    return "-" if v is None else format(v, f)


def report(out, rows, wall):
    s = summary(rows)
    md = ["| ground | controller | completed | tilt p95 median / worst [deg] | tilt max median / worst [deg] | saturated [s] | piston energy [J] |",
          "|---|---|---|---|---|---|---|"]
    for ground, by in s.items():
        for c in CONTROLLERS:
            x = by[c]
            md.append(f"| {ground} | {c} | {x['completed']} of {x['runs']} | {g(x['tilt_p95_median_deg'])} / "
                      f"{g(x['tilt_p95_worst_deg'])} | {g(x['tilt_max_median_deg'])} / {g(x['tilt_max_worst_deg'])} | "
                      f"{g(x['saturated_s_mean'], '.2f')} | {g(x['piston_energy_j_median'], '.1f')} |")
    md.append("")
    md.append("| ground | TeamLeveler / paper + preview, tilt p95 run by run: median, worst |")
    md.append("|---|---|")
    for ground, by in s.items():
        md.append(f"| {ground} | {g(by['team_vs_preview_p95_ratio_median'], '.3f')}, "
                  f"{g(by['team_vs_preview_p95_ratio_worst'], '.3f')} |")
    (out / "ranking.md").write_text("\n".join(md) + "\n")
    (out / "ranking.json").write_text(json.dumps({"summary": s, "runs": len(rows), "wall_s": round(wall, 1)},
                                                 indent=2) + "\n")
    with open(out / "ranking.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(out, s)
    print("\n".join(md))


def plot(out, s):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    grounds = list(s)
    width = 0.2
    colours = ["#999999", "#e69f00", "#56b4e9", "#009e73"]
    for k, (c, col) in enumerate(zip(CONTROLLERS, colours)):
        for ax, key in zip(axes, ["tilt_p95_median_deg", "tilt_max_worst_deg"]):
            ys = [s[gr][c][key] or 0.0 for gr in grounds]
            ax.bar([i + (k - 1.5) * width for i in range(len(grounds))], ys, width, label=c, color=col)
    for ax, title in zip(axes, ["tilt p95 while driving (median of runs)", "tilt max while driving (worst run)"]):
        ax.set_xticks(range(len(grounds)))
        ax.set_xticklabels(grounds)
        ax.set_yscale("log")
        ax.set_ylabel("deg")
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(out / "ranking.png", dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--jobs", type=int)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--report", action="store_true", help="write the tables again from DIR/ranking.csv")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    if a.report:
        rows = list(csv.DictReader(open(a.out / "ranking.csv")))
        report(a.out, rows, json.loads((a.out / "ranking.json").read_text())["wall_s"])
        return
    t0 = time.monotonic()
    rows = sweep(a.out, a.quick, a.jobs)
    report(a.out, rows, time.monotonic() - t0)


if __name__ == "__main__":
    main()
