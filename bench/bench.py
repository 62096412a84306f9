"""Driver of bench/run: repeats each case, takes medians, compares levelsim with fmpy and
libcosim on the same FMUs, fits the scaling exponent. One core: every case runs alone."""
import argparse
import json
import math
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))  # ssp_util
EXE = str(ROOT / "target" / "release" / "levelsim")


def levelsim(*args):
    r = subprocess.run(["taskset", "-c", "0", EXE, "bench", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def stats(xs):
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "runs": len(xs)}


def repeat(n, f):
    return [f() for _ in range(n)]


def trace(k):
    t = k * 0.001
    return [0.01 * math.sin(0.3 * t) + 0.0005 * math.sin(13.0 * t),
            0.008 * math.cos(0.21 * t + 1.0) + 0.0004 * math.cos(11.0 * t),
            0.125 + 0.02 * math.sin(0.25 * t),
            0.005 * math.cos(0.25 * t)]


def fmpy_controllers(fmu, n, steps):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(fmu)
    unzip = extract(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    vin = [vr[k] for k in ("payload_roll", "payload_pitch", "piston_length", "piston_velocity")]
    vout = [vr["piston_force"]]
    slaves = []
    for i in range(n):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="PayloadLeveler", instanceName=f"c{i}")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr["robot_x"], vr["robot_y"]], [0.1 * i, -0.1 * i])
        s.exitInitializationMode()
        slaves.append(s)
    total = 0.0
    t0 = time.perf_counter()
    for k in range(steps):
        x = trace(k)
        t = k * 0.001
        for s in slaves:
            s.setReal(vin, x)
            s.doStep(currentCommunicationPoint=t, communicationStepSize=0.001)
            total += s.getReal(vout)[0]
    wall = time.perf_counter() - t0
    for s in slaves:
        s.terminate()
        s.freeInstance()
    return wall, total


def libcosim_controllers(fmu, n, steps):
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    log_output_level(CosimLogLevel.ERROR)
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    vin = [vr[k] for k in ("payload_roll", "payload_pitch", "piston_length", "piston_velocity")]
    ex = CosimExecution.from_step_size(step_size=1_000_000)
    idx = [ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name=f"c{i}")) for i in range(n)]
    for i, s in enumerate(idx):
        ex.real_initial_value(s, vr["robot_x"], 0.1 * i)
        ex.real_initial_value(s, vr["robot_y"], -0.1 * i)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    total = 0.0
    t0 = time.perf_counter()
    for k in range(steps):
        x = trace(k)
        for s in idx:
            man.slave_real_values(s, vin, x)
        ex.step()
        for s in idx:
            total += obs.last_real_values(s, [vr["piston_force"]])[0]
    wall = time.perf_counter() - t0
    return wall, total


def ssp_cases(out, seconds):
    d = pathlib.Path(tempfile.mkdtemp())
    src = (ROOT / "scenarios" / "tilt-5-0.toml").read_text()
    scen = d / "bench-ssp.toml"
    scen.write_text(src.replace('name = "tilt-5-0"', 'name = "bench-ssp"').replace("duration = 20.0", f"duration = {seconds}"))
    subprocess.run([EXE, "ssp", str(scen), "--out", str(d)], check=True, capture_output=True)
    ssp = d / "bench-ssp.ssp"
    t0 = time.perf_counter()
    subprocess.run(["taskset", "-c", "0", EXE, "run", str(scen), "--out", str(d / "run"), "--exchange", "jacobi",
                    "--plant", "fmu", "--no-plots"], check=True, capture_output=True)
    ours = time.perf_counter() - t0
    from fmpy.ssp.simulation import simulate_ssp
    from ssp_util import fmpy_parameter_set
    pset = fmpy_parameter_set(ssp)
    t0 = time.perf_counter()
    # the SSP's communication step is the plant's physics step at the `default` preset (2 ms)
    simulate_ssp(str(ssp), stop_time=seconds, step_size=0.002, parameter_set=pset)
    fmpy_wall = time.perf_counter() - t0
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    t0 = time.perf_counter()
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=2_000_000)
    ex.simulate_until(int(seconds * 1e9))
    cosim_wall = time.perf_counter() - t0
    return {"sim_s": seconds, "levelsim_wall_s": ours, "fmpy_wall_s": fmpy_wall, "libcosim_wall_s": cosim_wall,
            "fmpy_vs_levelsim": fmpy_wall / ours, "libcosim_vs_levelsim": cosim_wall / ours}


def sweep_wall(out, jobs, runs, secs):
    """Wall time [s] of a sweep of `runs` tilt-5-0 runs of `secs` on `jobs` workers (not pinned:
    the point is to use the cores), and the sweep.csv bytes."""
    d = pathlib.Path(tempfile.mkdtemp(dir=out))
    seeds = ", ".join(str(k) for k in range(1, runs + 1))
    (d / "s.toml").write_text(f'scenario = "tilt-5-0"\n[set]\nduration = {secs}\ncontroller_impl = "library"\n'
                              f"[axes]\nseed = [{seeds}]\n")
    t0 = time.perf_counter()
    subprocess.run([EXE, "sweep", str(d / "s.toml"), "--jobs", str(jobs), "--out", str(d / "o")],
                   check=True, capture_output=True)
    return time.perf_counter() - t0, (d / "o" / "sweep.csv").read_bytes()


def output_wall(out, interval, secs):
    """Wall time [s] of a tilt-5-0 run writing every row, or one row every `interval` s."""
    d = pathlib.Path(tempfile.mkdtemp(dir=out))
    args = ["taskset", "-c", "0", EXE, "run", "tilt-5-0", "--controller", "library", "--no-plots",
            "--set", f"duration={secs}", "--out", str(d)]
    if interval:
        args += ["--output-interval", str(interval)]
    t0 = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    return time.perf_counter() - t0, (d / "run.csv").stat().st_size


PY_CALL = """
import json, sys, time
t0 = time.perf_counter()
import levelsim
t1 = time.perf_counter()
r = levelsim.run("tilt-5-0")
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "call_s": t2 - t1, "rows": len(r), "ok": r.ok}))
"""


def python_vs_cli(out):
    """One `tilt-5-0` run (20 s simulated, every row kept), pinned to core 0: the CLI's wall
    (process start to exit, writing run.csv and metrics.json, no plots) and, in a fresh
    interpreter, the wall of the `levelsim.run(...)` call (returning the columns as numpy
    arrays) and of the whole Python process."""
    d = pathlib.Path(tempfile.mkdtemp(dir=out))
    t0 = time.perf_counter()
    subprocess.run(["taskset", "-c", "0", EXE, "run", "tilt-5-0", "--no-plots", "--out", str(d)],
                   check=True, capture_output=True)
    cli = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = subprocess.run(["taskset", "-c", "0", sys.executable, "-c", PY_CALL], check=True,
                       capture_output=True, text=True)
    proc = time.perf_counter() - t0
    py = json.loads(r.stdout.strip().splitlines()[-1])
    with open(d / "run.csv") as f:
        cli_rows = sum(1 for _ in f) - 1  # the CLI's rows (10,000 at the default 2 ms step)
    assert py["ok"] and py["rows"] == cli_rows, (py, cli_rows)
    return cli, py["call_s"], proc, py["import_s"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="target/bench")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    q = a.quick
    reps = 3 if q else 5
    secs = 5.0 if q else 20.0
    fmu = str(out / "fmu" / "PayloadLeveler.fmu")
    res = {"quick": q, "machine": os.uname().nodename, "cpu_count": os.cpu_count(), "pinned_core": 0}

    bare = repeat(reps, lambda: levelsim("bare", "--seconds", str(secs)))
    closed = repeat(reps, lambda: levelsim("closed", "--seconds", str(secs)))
    lib = repeat(reps, lambda: levelsim("closed", "--seconds", str(secs), "--controller", "library"))
    pfmu = repeat(reps, lambda: levelsim("closed", "--seconds", str(secs), "--plant", "fmu"))
    wall = lambda rs: [r["wall_s"] for r in rs]
    res["bare_plant"] = {"sim_s": secs, "wall_s": stats(wall(bare)),
                         "steps_per_s": stats([r["steps_per_s"] for r in bare])}
    res["closed_loop_fmu"] = {"sim_s": secs, "wall_s": stats(wall(closed)), "rtf": stats([r["rtf"] for r in closed])}
    res["closed_loop_library"] = {"sim_s": secs, "wall_s": stats(wall(lib)), "rtf": stats([r["rtf"] for r in lib])}
    res["closed_loop_plant_fmu"] = {"sim_s": secs, "wall_s": stats(wall(pfmu)), "rtf": stats([r["rtf"] for r in pfmu])}
    res["rtf_closed_loop"] = res["closed_loop_fmu"]["rtf"]["median"]
    res["closed_loop_vs_bare_plant"] = statistics.median(wall(closed)) / statistics.median(wall(bare))
    res["library_vs_bare_plant"] = statistics.median(wall(lib)) / statistics.median(wall(bare))
    res["plant_fmu_vs_bare_plant"] = statistics.median(wall(pfmu)) / statistics.median(wall(bare))
    res["max_rss_mb"] = max(r["max_rss_mb"] for r in closed)

    n, steps = 3, (5000 if q else 20000)
    ours = repeat(reps, lambda: levelsim("controllers", "--fmu", fmu, "--n", str(n), "--steps", str(steps)))
    fm = repeat(reps, lambda: fmpy_controllers(fmu, n, steps))
    lc = repeat(reps, lambda: libcosim_controllers(fmu, n, steps))
    checks = {round(r["checksum"], 6) for r in ours} | {round(x[1], 6) for x in fm} | {round(x[1], 6) for x in lc}
    res["controllers_only"] = {"instances": n, "steps": steps,
                               "levelsim_wall_s": stats(wall(ours)),
                               "fmpy_wall_s": stats([x[0] for x in fm]),
                               "libcosim_wall_s": stats([x[0] for x in lc]),
                               "same_outputs": len(checks) == 1}
    res["fmpy_vs_levelsim"] = statistics.median([x[0] for x in fm]) / statistics.median(wall(ours))
    res["libcosim_vs_levelsim"] = statistics.median([x[0] for x in lc]) / statistics.median(wall(ours))

    # isolation (--isolate): heightmap's closed loop with our PayloadLeveler.fmu called directly,
    # taken from a --fmu-dir in process (--no-isolate: watched threads) and in host processes
    # (pinned to one core with the master); isolate_overhead = the isolated run's extra wall
    # time per communication step (3 robots) against the direct call [us]
    iso = levelsim("isolate", "--fmu", fmu, "--seconds", str(5.0 if q else 20.0))
    if not iso["same_outputs"]:
        raise RuntimeError(f"isolated and in-process runs differ: {iso}")
    res["isolate"] = iso
    res["isolate_overhead"] = (iso["isolate_wall_s"] - iso["direct_wall_s"]) / iso["steps"] * 1e6
    # the same for TransportPlant.fmu and TeamMotion.fmu (one host each; a TransportPlant.fmu or
    # TeamMotion.fmu from --fmu-dir runs so): the isolated run's extra wall time per step [us]
    for model in ["plant", "motion"]:
        r = levelsim(f"isolate-{model}", "--seconds", str(5.0 if q else 20.0))
        if not r["same_outputs"]:
            raise RuntimeError(f"isolated and in-process {model} runs differ: {r}")
        res[f"isolate_{model}"] = r
        res[f"isolate_overhead_{model}"] = r["isolate_overhead_us_per_step"]

    # TeamLeveler's QP per update (OSQP's own solve time), in the closed loop over the 4 cm
    # campaign ground (bench/fractal.toml, seed 1)
    tl = levelsim("team-leveler", "--scenario", str(ROOT / "bench" / "fractal.toml"),
                  "--set", "terrain.rms=0.04", "--set", "terrain.seed=1",
                  "--seconds", str(20.0 if q else 60.0))
    res["team_leveler_solve"] = tl
    res["team_leveler_solve_p99_us"] = tl["solve_p99_us"]

    res["ssp_closed_loop"] = ssp_cases(out, 8.0 if q else 10.0)  # past the 6.25 s start-up: a shorter run exits 1

    counts = [3, 6, 12, 24, 48]
    ssec = 1.0 if q else 3.0
    scal = {}
    for c in counts:
        rs = repeat(1 if q else 3, lambda: levelsim("scaling", "--n", str(c), "--seconds", str(ssec)))
        scal[c] = statistics.median([r["wall_s"] / r["sim_s"] for r in rs])
    xs = [math.log(c) for c in counts]
    ys = [math.log(scal[c]) for c in counts]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    res["scaling"] = {"sim_s": ssec, "wall_per_sim_s": {str(c): scal[c] for c in counts}}
    res["scaling_exponent"] = slope

    runs, ssecs = (4, 2.0) if q else (8, 10.0)
    one = repeat(reps, lambda: sweep_wall(out, 1, runs, ssecs))
    two = repeat(reps, lambda: sweep_wall(out, 2, runs, ssecs))
    res["sweep"] = {"runs": runs, "sim_s_each": ssecs, "jobs_1_wall_s": stats([x[0] for x in one]),
                    "jobs_2_wall_s": stats([x[0] for x in two]),
                    "identical_sweep_csv": len({x[1] for x in one + two}) == 1}
    res["sweep_speedup_2_jobs"] = statistics.median([x[0] for x in one]) / statistics.median([x[0] for x in two])

    osecs = 8.0 if q else 20.0  # past the 6.25 s start-up: a shorter run exits 1
    every = repeat(reps, lambda: output_wall(out, None, osecs))
    thin = repeat(reps, lambda: output_wall(out, 0.1, osecs))
    res["output"] = {"sim_s": osecs, "every_step_wall_s": stats([x[0] for x in every]),
                     "every_step_bytes": every[0][1], "interval_0.1_wall_s": stats([x[0] for x in thin]),
                     "interval_0.1_bytes": thin[0][1]}
    res["output_cost"] = statistics.median([x[0] for x in every]) / statistics.median([x[0] for x in thin])

    # the Python package's call against the CLI (alternating, so drift hits both alike)
    pv = repeat(reps, lambda: python_vs_cli(out))
    res["python"] = {"scenario": "tilt-5-0", "sim_s": 20.0,
                     "cli_wall_s": stats([x[0] for x in pv]),
                     "python_call_wall_s": stats([x[1] for x in pv]),
                     "python_process_wall_s": stats([x[2] for x in pv]),
                     "import_s": stats([x[3] for x in pv])}
    res["python_overhead"] = statistics.median([x[1] for x in pv]) / statistics.median([x[0] for x in pv]) - 1.0
    res["python_process_overhead"] = (statistics.median([x[2] for x in pv])
                                      / statistics.median([x[0] for x in pv]) - 1.0)

    # accuracy against speed: `levelsim frontier` on heightmap (pinned to one core); the presets'
    # rows of its grid against its converged reference
    fsecs = 15.0 if q else 40.0
    fdir = out / "frontier"
    r = subprocess.run(["taskset", "-c", "0", EXE, "frontier", "heightmap", "--duration", str(fsecs),
                        "--out", str(fdir)], capture_output=True, text=True)
    # a ladder that did not converge exits 1 and still writes frontier.csv: recorded, not fatal
    if not (fdir / "frontier.csv").exists():
        raise RuntimeError(r.stderr)
    res["frontier_converged"] = r.returncode == 0
    import csv as _csv
    rows = list(_csv.DictReader(open(fdir / "frontier.csv")))
    # the presets of src/scenario/file.rs FIDELITY (heightmap's 2 ms communication step raised to
    # a multiple of the physics step)
    presets = {"default": (0.002, 20, 1.6, 0.002), "fast": (0.005, 20, 1.6, 0.005)}
    for name, (ps, it, sor, comm) in presets.items():
        hit = [x for x in rows if x["kind"] == "grid" and float(x["physics_step"]) == ps
               and int(x["iterations"]) == it and float(x["sor"]) == sor and abs(float(x["step"]) - comm) < 1e-12]
        res[f"rtf_{name}"] = float(hit[0]["real_time_factor"])
        res[f"{name}_max_tilt_dev_deg"] = float(hit[0]["max_tilt_dev_deg"])
        res[f"{name}_max_length_dev_mm"] = float(hit[0]["max_length_dev_mm"])
    res["frontier"] = {"sim_s": fsecs, "rows": rows}

    # the main job as shipped (scripts/main: heightmap at the default preset, run.csv and plots)
    # (the whole process: simulation, run.csv, metrics.json and the plots), each run paired with
    # a bare-plant run just before it: this VM's speed drifts by up to a third over minutes, so
    # the ratio is taken per pair (its steps per second over the bare plant's, issue 37's goal:
    # >= 0.8) and the median of the pairs reported (three pairs in --quick too: one pair swung
    # from 0.74 to 1.0 between two quick runs the same hour)
    mains, pairs = [], []
    for _ in range(3):
        bare_sps = levelsim("bare", "--seconds", str(secs))["steps_per_s"]
        t0 = time.perf_counter()
        r = subprocess.run(["taskset", "-c", "0", EXE, "run", "heightmap", "--out", str(out / "main")],
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise RuntimeError(r.stderr)
        m = json.loads((out / "main" / "metrics.json").read_text())
        mains.append(m["sim_s"] / wall)
        pairs.append(m["steps"] / wall / bare_sps)
    res["rtf_main"] = statistics.median(mains)
    res["main_vs_bare_plant"] = statistics.median(pairs)
    res["main_vs_bare_plant_pairs"] = pairs

    # the s-bend reference ladder (2 -> 0.25 ms), its last pair's tilt difference after start-up
    lsecs = 20.0 if q else 60.0
    r = subprocess.run(["taskset", "-c", "0", EXE, "frontier", "s-bend", "--duration", str(lsecs),
                        "--ladder-only", "--out", str(out / "ladder-s-bend")], capture_output=True, text=True)
    lrows = [x for x in _csv.DictReader(open(out / "ladder-s-bend" / "frontier.csv"))
             if x["kind"].startswith("reference-")]
    res["ladder_s_bend"] = {"sim_s": lsecs, "converged": r.returncode == 0, "rows": lrows}
    res["ladder_last_change_deg"] = float(lrows[-1]["max_tilt_dev_deg"])

    # the rough-ground campaign (bench/campaign.toml: 30 seeds x 2 roughness classes), full
    # runs only (about 7 minutes on 2 cores)
    if not q:
        cdir = out / "campaign"
        r = subprocess.run([EXE, "sweep", "bench/campaign.toml", "--jobs", "2", "--out", str(cdir)],
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(r.stderr)
        sys.path.insert(0, str(pathlib.Path(__file__).parent))
        import campaign
        res["campaign"] = campaign.summary(list(_csv.DictReader(open(cdir / "sweep.csv"))))

    # the standard suite (bench/suite.py): its quick subset (27 runs) always, the whole of it
    # (306 runs) on full runs; runs per core-hour from its wall time on 2 local workers
    sdir = out / "suite"
    r = subprocess.run([sys.executable, "bench/suite.py", "--out", str(sdir), "--jobs", "2"]
                       + (["--quick"] if q else []), capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr)
    suite = json.loads(r.stdout)
    res["suite"] = suite
    res["suite_runs_per_core_hour"] = suite["runs_per_core_hour"]

    # the MuJoCo twin of the bare plant (bench/mujoco_twin.py): levelsim's bare plant steps/s
    # over MuJoCo's, pinned, with the closest structure (ray wheels against wheel bodies) and
    # the matched one (wheel bodies in both)
    for structure, key in [("closest", "plant_vs_mujoco"), ("matched", "plant_vs_mujoco_matched")]:
        r = subprocess.run([sys.executable, "bench/mujoco_twin.py", "--pin", "--structure", structure,
                            "--repeat", "3" if q else "5", "--seconds", "5" if q else "20", "--exe", EXE],
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(r.stderr)
        res[f"mujoco_twin_{structure}"] = json.loads(r.stdout.strip().splitlines()[-1])
        res[key] = res[f"mujoco_twin_{structure}"]["plant_vs_mujoco"]

    # the vectorised Gymnasium environment (bench/gym_vector.py): N worlds on N cores against one
    r = subprocess.run([sys.executable, "bench/gym_vector.py", "--steps", "500" if q else "2000"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr)
    res["gym_vector"] = json.loads(r.stdout)
    res["gym_vector_worlds_per_core"] = res["gym_vector"]["worlds_per_core"]

    (out / "bench.json").write_text(json.dumps(res, indent=2) + "\n")
    md = ["| case | median | spread (min-max) |", "|---|---|---|"]
    def row(name, s, unit):
        md.append(f"| {name} | {s['median']:.4g} {unit} | {s['min']:.4g}-{s['max']:.4g} |")
    row(f"bare plant, heightmap, {secs:g} s: steps/s", res["bare_plant"]["steps_per_s"], "")
    row("closed loop, PayloadLeveler.fmu x3 + native plant: real-time factor", res["closed_loop_fmu"]["rtf"], "x")
    row("closed loop, controller as Rust library: real-time factor", res["closed_loop_library"]["rtf"], "x")
    row("closed loop, TransportPlant.fmu: real-time factor", res["closed_loop_plant_fmu"]["rtf"], "x")
    row(f"controllers only ({n} FMUs, {steps} steps), levelsim", res["controllers_only"]["levelsim_wall_s"], "s")
    row("controllers only, fmpy FMU2Slave loop", res["controllers_only"]["fmpy_wall_s"], "s")
    row("controllers only, libcosimpy", res["controllers_only"]["libcosim_wall_s"], "s")
    md.append("")
    md.append("| key | value |")
    md.append("|---|---|")
    for k in ["rtf_closed_loop", "closed_loop_vs_bare_plant", "library_vs_bare_plant", "plant_fmu_vs_bare_plant",
              "fmpy_vs_levelsim", "libcosim_vs_levelsim", "scaling_exponent", "max_rss_mb",
              "sweep_speedup_2_jobs", "output_cost", "rtf_default", "default_max_tilt_dev_deg",
              "rtf_fast", "fast_max_tilt_dev_deg", "python_overhead", "python_process_overhead",
              "rtf_main", "ladder_last_change_deg", "isolate_overhead", "isolate_overhead_plant",
              "isolate_overhead_motion", "suite_runs_per_core_hour", "team_leveler_solve_p99_us",
              "main_vs_bare_plant", "plant_vs_mujoco", "plant_vs_mujoco_matched"]:
        md.append(f"| `{k}` | {res[k]:.3f} |")
    i = res["isolate"]
    md.append(f"| `isolate_overhead`: us per communication step, {i['robots']} host processes against direct calls "
              f"| {res['isolate_overhead']:.1f} us; wall isolated / direct / --no-isolate "
              f"{i['isolate_wall_s']:.2f} / {i['direct_wall_s']:.2f} / {i['no_isolate_wall_s']:.2f} s |")
    s = res["ssp_closed_loop"]
    md.append(f"| SSP closed loop ({s['sim_s']:g} s): levelsim / fmpy / libcosim wall | {s['levelsim_wall_s']:.2f} / {s['fmpy_wall_s']:.2f} / {s['libcosim_wall_s']:.2f} s |")
    md.append("| scaling: wall s per simulated s | " + ", ".join(f"{c}: {scal[c]:.3f}" for c in counts) + " |")
    (out / "bench.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
