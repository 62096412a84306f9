"""Tune the paper law's gains with CMA-ES over three terrains, and print the tilt before and after.

The gains are the scenario's own parameters (``controller.gain``, the plane law's ``B``;
``controller.kp`` and ``controller.kd``, the piston PID's), searched as log2 factors of the
shipped values by CMA-ES (the ``cma`` package from PyPI), each candidate run on three built-in
grounds (heightmap, s-bend, rugged) through ``levelsim.sweep`` on local worker processes. The
cost of a candidate is the mean over the grounds of ``tilt_driving_p95_deg`` (the payload's
tilt while the team drives, 95th percentile), plus 10 deg for a run that did not end ``ok``.
Everything is seeded: the same command prints the same numbers.

    .venv/bin/python examples/tune_gains.py            # 6 generations of 6
    .venv/bin/python examples/tune_gains.py --quick    # 2 generations of 4 (a check)
"""

from __future__ import annotations

import argparse
import json
import math

import cma

import levelsim

#: the grounds, each shortened to 25 s (start-up, then about 19 s of driving)
GROUNDS = ["heightmap", "s-bend", "rugged"]
BASE = {"duration": 25.0}
#: the gains searched, with the shipped values (levelsim's defaults)
GAINS = {"controller.gain": 0.3, "controller.kp": 4000.0, "controller.kd": 200.0}
#: the cost of a run that did not end ok [deg]
PENALTY_DEG = 10.0


def gains_of(x) -> dict[str, float]:
    """Candidate ``x`` (log2 factors, one per gain, each within [-3, 3]) as overrides."""
    return {k: v * 2.0 ** max(-3.0, min(3.0, float(f))) for (k, v), f in zip(GAINS.items(), x)}


def costs(population, jobs) -> list[tuple[float, dict[str, float]]]:
    """Each candidate's cost and its per-ground tilt p95 while driving [deg]."""
    cases = [gains_of(x) for x in population]
    per = [dict() for _ in cases]
    for ground in GROUNDS:
        df = levelsim.sweep(ground, set=BASE, cases=cases, jobs=jobs)
        for k, row in enumerate(df.itertuples()):
            ok = row.status == "ok" and isinstance(row.tilt_driving_p95_deg, float) \
                and math.isfinite(row.tilt_driving_p95_deg)
            per[k][ground] = row.tilt_driving_p95_deg if ok else math.inf
    out = []
    for p in per:
        c = sum(PENALTY_DEG if math.isinf(v) else v for v in p.values()) / len(p)
        out.append((c, p))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 generations of 4 candidates")
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    ap.add_argument("--out", help="write the result as JSON to this file")
    a = ap.parse_args()
    generations, popsize = (2, 4) if a.quick else (6, 6)
    x0 = [0.0] * len(GAINS)
    (before, before_per), = costs([x0], a.jobs)
    es = cma.CMAEvolutionStrategy(x0, 0.7, {"popsize": popsize, "seed": 1, "bounds": [-3, 3],
                                            "verbose": -9})
    best = (before, x0, before_per)
    for g in range(generations):
        xs = es.ask()
        got = costs(xs, a.jobs)
        es.tell(xs, [c for c, _ in got])
        for x, (c, per) in zip(xs, got):
            if c < best[0]:
                best = (c, list(map(float, x)), per)
        print(f"generation {g + 1}: best cost so far {best[0]:.4f} deg")
    after, x, after_per = best
    tuned = gains_of(x)
    print("gains: " + ", ".join(f"{k} {GAINS[k]:g} -> {tuned[k]:.4g}" for k in GAINS))
    print("tilt p95 while driving [deg]:")
    for gr in GROUNDS:
        print(f"  {gr:10s} before {before_per[gr]:.4f}  after {after_per[gr]:.4f}")
    print(f"  mean       before {before:.4f}  after {after:.4f}")
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"gains": tuned, "before": before_per, "after": after_per,
                       "cost_before": before, "cost_after": after,
                       "evaluations": 1 + generations * popsize}, f, indent=1)


if __name__ == "__main__":
    main()
