"""Summarise a campaign's sweep.csv (bench/campaign.toml): per roughness class the completion
rate, mean speed ratio of the completed runs, payload tilt while driving, slip, time to goal and
how the other runs ended; writes DIR/campaign.json and DIR/campaign.png.

    python bench/campaign.py DIR   (DIR holds sweep.csv from `levelsim sweep bench/campaign.toml`)
"""
import collections
import csv
import json
import math
import pathlib
import statistics
import sys


def summary(rows):
    out = {}
    for rms in sorted({r["terrain.rms"] for r in rows}, key=float):
        rs = [r for r in rows if r["terrain.rms"] == rms]
        f = lambda r, k: float(r[k]) if r[k] not in ("", "null") else math.nan
        done = [r for r in rs if r["route_completed"] == "true"]
        tilt = [f(r, "tilt_max_deg") for r in rs]
        ends = collections.Counter((r["fault"] or ("completed" if r in done else "ran out of time")).split(":")[0]
                                   for r in rs)
        out[rms] = {
            "runs": len(rs),
            "completion_rate": len(done) / len(rs),
            "mean_speed_ratio_completed": statistics.mean(f(r, "mean_speed_ratio") for r in done) if done else None,
            "tilt_max_deg_median": statistics.median(tilt),
            "tilt_max_deg_max": max(tilt),
            "runs_tilt_max_within_0_5_deg": sum(t <= 0.5 for t in tilt) / len(rs),
            "slip_max_deg_median": statistics.median(f(r, "slip_angle_max_deg") for r in rs),
            "time_to_goal_s_median": statistics.median(f(r, "time_to_goal_s") for r in done) if done else None,
            "payload_sliding": ends.get("payload_sliding", 0),
            "ends": dict(ends),
        }
    return out


def main():
    d = pathlib.Path(sys.argv[1])
    rows = list(csv.DictReader(open(d / "sweep.csv")))
    s = summary(rows)
    (d / "campaign.json").write_text(json.dumps(s, indent=2) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.5), dpi=110)
    for rms, mark in zip(sorted(s, key=float), ["o", "s", "^", "v"]):
        rs = [r for r in rows if r["terrain.rms"] == rms]
        for ok, fill in [(True, None), (False, "none")]:
            pts = [(int(r["terrain.seed"]), float(r["tilt_max_deg"])) for r in rs
                   if (r["route_completed"] == "true") == ok]
            if pts:
                ax.scatter(*zip(*pts), marker=mark, facecolors=fill, edgecolors="C0" if rms == "0.02" else "C3",
                           label=f"rms {float(rms) * 100:g} cm, {'completed' if ok else 'not completed'}")
    ax.set_xlabel("terrain seed")
    ax.set_ylabel("payload tilt max after start-up [deg]")
    ax.set_title("campaign: fractal ground, correlation length 1 m, Hurst 0.8")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(d / "campaign.png")
    print(json.dumps(s, indent=2))


if __name__ == "__main__":
    main()
