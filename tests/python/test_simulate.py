"""`levelsim simulate` against fmpy's simulate_fmu: the same FMU, the same inputs, the same
communication points, row by row. The FMUs: the test FMUs (tests/fmus/simple: Lag, Counter,
Feedthrough, FMI 2; tests/fmus/lag3-c: Lag3, FMI 3 in C), which `cargo test --test simulate`
packages into target/tmp/test-fmus, and the three exports (PayloadLeveler, TransportPlant,
TeamMotion)."""
import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import ROOT, levelsim_exe

TEST_FMUS = pathlib.Path(os.environ.get("LEVELSIM_TEST_FMU_DIR", ROOT / "target" / "tmp" / "test-fmus"))

NUMPY = {"Real": np.float64, "Float64": np.float64, "Float32": np.float32, "Integer": np.int32,
         "Int32": np.int32, "Int64": np.int64, "UInt32": np.uint32, "Boolean": np.bool_,
         "Enumeration": np.int32}


def signals(md, stop, shape):
    """Inputs for every non-String input of `md`: continuous Reals a ramp with a kink
    (interpolated), the others stepping (held); `shape(var, t)` gives the value at the rows."""
    t = np.array([0.0, 0.3 * stop, 0.3 * stop, 0.7 * stop, stop])
    cols = [("time", np.float64, t)]
    for v in md.modelVariables:
        if v.causality != "input" or v.type not in NUMPY:
            continue
        cols.append((v.name, NUMPY[v.type], np.array([shape(v, x, k) for k, x in enumerate(t)])))
    if len(cols) == 1:
        return None
    arr = np.zeros(len(t), dtype=[(n, d) for n, d, _ in cols])
    for n, _, vals in cols:
        arr[n] = vals
    return arr


def gentle(v, t, k):
    """A small excursion around the start value (the exports' plant must not fall over)."""
    start = float(v.start) if v.start not in (None, "") and v.type != "Boolean" else 0.0
    if v.type == "Boolean":
        return k in (2, 3)
    if v.type in ("Real", "Float64", "Float32") and v.variability == "continuous":
        return start + 0.01 * t * (1 if k < 3 else -1)
    return start + (1 if k >= 2 else 0)


def write_csv(path, sig):
    names = sig.dtype.names
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in sig:
            w.writerow([int(x) if isinstance(x, (bool, np.bool_)) else repr(x.item()) for x in row])


def levelsim_simulate(fmu, tmp, sig, stop, step, start_values):
    out = tmp / "levelsim.csv"
    cmd = [str(levelsim_exe()), "simulate", str(fmu), "--stop-time", repr(stop), "--step", repr(step),
           "--output", str(out)]
    if sig is not None:
        write_csv(tmp / "in.csv", sig)
        cmd += ["--input", str(tmp / "in.csv")]
    for k, v in start_values.items():
        cmd += ["--start-value", f"{k}={v}"]
    env = dict(os.environ, LEVELSIM_FMU_LIB_DIR=str(ROOT / "target" / "release"))
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def compare(fmu, tmp, stop, step=None, start_values=None, shape=gentle):
    """fmpy and levelsim on `fmu` (step: default the DefaultExperiment's); the largest
    difference per output column."""
    start_values = start_values or {}
    md = read_model_description(str(fmu))
    step = step or float(md.defaultExperiment.stepSize)
    sig = signals(md, stop, shape)
    ref = simulate_fmu(str(fmu), stop_time=stop, output_interval=step, input=sig,
                       start_values=start_values)
    header, rows = levelsim_simulate(fmu, tmp, sig, stop, step, start_values)
    assert len(rows) == len(ref), (len(rows), len(ref))
    worst = {}
    for name in ref.dtype.names:
        k = header.index(name)
        ours = np.array([float(r[k]) for r in rows])
        theirs = ref[name].astype(np.float64)
        same_nan = np.isnan(ours) & np.isnan(theirs)
        d = np.where(same_nan, 0.0, np.abs(ours - theirs))
        worst[name] = float(np.max(d))
    print(f"{fmu.name}: {len(rows)} rows, {len(ref.dtype.names) - 1} outputs; largest difference "
          f"{max(worst.values()):.3g} ({max(worst, key=worst.get)})")
    return worst


def fmu_path(name):
    p = TEST_FMUS / name
    assert p.exists(), f"{p}: run `cargo test --release --test simulate` first (it packages the test FMUs)"
    return p


@pytest.mark.parametrize("name,start_values", [
    ("Lag.fmu", {"tau": 0.2}),
    ("Counter.fmu", {"increment": 3, "start": -4}),
    ("Feedthrough.fmu", {}),
    ("Lag3.fmu", {"tau": 0.2, "x0": 1.0}),
])
def test_simulate_equals_fmpy_on_the_test_fmus(name, start_values, tmp_path):
    worst = compare(fmu_path(name), tmp_path, stop=1.0, step=0.01, start_values=start_values)
    assert all(d == 0.0 for d in worst.values()), worst


@pytest.mark.parametrize("name,stop", [
    ("PayloadLeveler.fmu", 1.0),
    ("TransportPlant.fmu", 0.2),
    ("TeamMotion.fmu", 1.0),
])
def test_simulate_equals_fmpy_on_the_exports(name, stop, fmu_dir, tmp_path):
    worst = compare(fmu_dir / name, tmp_path, stop=stop)
    assert all(d == 0.0 for d in worst.values()), worst
