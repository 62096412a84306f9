"""levelsim.run and levelsim.Simulation against the CLI, errors, faults, GIL and Ctrl-C."""

import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pandas as pd
import pytest

import levelsim
from cli_util import cli, cli_run, same_metrics  # noqa: F401 (cli: a fixture)


def test_scenarios_are_the_clis(cli):
    out = subprocess.run([str(cli), "scenarios"], capture_output=True, text=True, check=True)
    names = [line.split()[0] for line in out.stdout.splitlines() if line.strip()]
    assert levelsim.scenarios() == names
    assert {"tilt-5-0", "heightmap", "s-bend", "rugged"} <= set(names)


@pytest.mark.parametrize(
    "scenario, overrides, fidelity, flags",
    [
        ("tilt-5-0", {"duration": 8.0, "controller.gain": 0.4}, None,
         ["--set", "duration=8.0", "--set", "controller.gain=0.4"]),
        # a route, the look-ahead and the governor; the fast physics preset
        ("s-bend", {"duration": 12.0}, "fast", ["--set", "duration=12.0", "--fidelity", "fast"]),
    ],
)
def test_run_equals_the_cli(cli, tmp_path, scenario, overrides, fidelity, flags):
    r = levelsim.run(scenario, overrides, fidelity)
    metrics, cols = cli_run(cli, tmp_path, scenario, *flags)
    same_metrics(r.metrics, metrics)
    assert list(r.columns) == list(cols)
    for name, want in cols.items():
        got = r.columns[name]
        assert got.dtype == np.float64 and got.shape == want.shape, name
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=name)
    # run.csv holds shortest round-trip numbers: the columns are in fact the same doubles
    assert all(np.array_equal(r.columns[n], cols[n], equal_nan=True) for n in cols)
    # `ok` as the CLI's exit code: s-bend's 12 s end before its route does
    assert r.ok == (metrics["status"] == "ok") and r.fault is None and len(r) == metrics["steps"]


def test_output_interval_and_pandas(cli, tmp_path):
    r = levelsim.run("tilt-5-0", {"duration": 3.0}, output_interval=0.1)
    metrics, cols = cli_run(cli, tmp_path, "tilt-5-0", "--set", "duration=3.0",
                            "--output-interval", "0.1")
    same_metrics(r.metrics, metrics)
    assert len(r) == len(cols["time"]) == 30
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == list(cols)
    assert np.array_equal(df["time"].to_numpy(), cols["time"])
    # columns are contiguous, writable arrays of their own
    c = r.columns["payload_roll_deg"]
    assert c.flags["C_CONTIGUOUS"] and c.flags["WRITEABLE"]


def test_a_bad_scenario_file_raises_value_error_with_line_and_column(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\nduration = "abc"\n')
    with pytest.raises(ValueError, match=r"line 2, column 12") as e:
        levelsim.run(bad)
    assert "bad.toml" in str(e.value) and 'invalid type: string "abc"' in str(e.value)


def test_bad_overrides_and_names_raise_value_error():
    with pytest.raises(ValueError, match=r"controller\.gain"):
        levelsim.run("tilt-5-0", {"controller.gain": "abc"})
    with pytest.raises(ValueError, match=r"neither a built-in scenario"):
        levelsim.run("no-such-scenario")
    with pytest.raises(ValueError, match=r"controller\.kp"):
        levelsim.run("tilt-5-0", {"controller.kp": float("nan")})
    with pytest.raises(TypeError):
        levelsim.run("tilt-5-0", {"controller.gain": object()})
    with pytest.raises(ValueError, match="fidelity"):
        levelsim.run("tilt-5-0", fidelity="ultra")


def test_a_fault_is_reported_and_raised_on_request(cli, tmp_path):
    heavy = {"payload.mass": 500.0, "duration": 30.0}
    r = levelsim.run("tilt-5-0", heavy)
    assert not r.ok and r.fault.startswith("startup_failed"), r.fault
    assert r.metrics["fault"] == r.fault
    metrics, _ = cli_run(cli, tmp_path, "tilt-5-0", "--set", "payload.mass=500.0",
                         "--set", "duration=30.0")
    assert metrics["fault"] == r.fault
    with pytest.raises(levelsim.FaultError) as e:
        levelsim.run("tilt-5-0", heavy, check=True)
    assert str(e.value) == r.fault


def test_simulation_steps_like_run():
    r = levelsim.run("tilt-5-0", {"duration": 2.0})
    sim = levelsim.Simulation("tilt-5-0", {"duration": 2.0})
    # the default preset's 2 ms (tilt-5-0 asks for 1 ms, raised to the physics step)
    assert sim.time == 0.0 and sim.step_size == 0.002
    for _ in range(10):
        sim.step()
    row = sim.row()
    assert sim.steps == 10 and row["time"] == r.columns["time"][9]
    assert all(row[c] == r.columns[c][9] for c in r.columns)
    sim.run_until(1.5)
    row = sim.row()
    k = sim.steps - 1
    assert abs(sim.time - 1.5) < 1e-9
    assert all(row[c] == r.columns[c][k] for c in r.columns)
    plant = sim.plant_outputs()
    assert {"payload_roll", "payload_pitch", "robot[1].piston_length"} <= set(plant)
    assert plant["payload_roll"] == pytest.approx(np.radians(row["payload_roll_deg"]), abs=1e-12)
    ctrl = sim.controller_outputs()
    assert len(ctrl) == 3 and "piston_force" in ctrl[0]
    assert ctrl[1]["piston_force"] == row["r2_force"]


def test_set_target_tilts_the_payload_where_it_is_asked():
    sim = levelsim.Simulation("tilt-5-0", {"duration": 40.0})
    sim.run_until(12.0)
    level = sim.plant_outputs()
    assert abs(level["payload_roll"]) < np.radians(0.3)
    sim.set_target(np.radians(2.0), np.radians(-1.0))
    sim.run_until(24.0)
    p = sim.plant_outputs()
    assert p["payload_roll"] == pytest.approx(np.radians(2.0), abs=np.radians(0.25))
    assert p["payload_pitch"] == pytest.approx(np.radians(-1.0), abs=np.radians(0.25))
    with pytest.raises(ValueError, match="set_target"):
        sim.set_target(float("nan"), 0.0)


def test_simulation_raises_the_fault_from_the_step_that_hit_it():
    # plates too slippery for the 5 deg tilt: the plant itself reports the payload sliding
    # (a load the pistons cannot lift is a check of `run`, startup_failed, not a plant fault)
    sim = levelsim.Simulation("tilt-5-0", {"payload.mu": 0.05, "duration": 30.0})
    with pytest.raises(levelsim.FaultError, match="payload_sliding") as e:
        sim.run_until(30.0)
    t = sim.time
    assert sim.fault == str(e.value) and t < 30.0
    with pytest.raises(levelsim.FaultError):
        sim.step()
    assert sim.time == t


def test_the_gil_is_released_while_stepping():
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    t0 = time.perf_counter()
    levelsim.run("tilt-5-0", {"duration": 3.0})
    t1 = time.perf_counter()
    done.set()
    t.join()
    # a thread that needs the GIL ran while the run was inside the extension: it ticked in
    # each quarter of the run (with the GIL held through the run it could tick in none; no
    # rate is asked of it, so a busy machine does not fail this)
    quarters = {int(4 * (x - t0) / (t1 - t0)) for x in ticks if t0 < x < t1}
    assert quarters >= {0, 1, 2, 3}, (sorted(quarters), len(ticks), t1 - t0)


def test_ctrl_c_stops_a_run(tmp_path):
    script = textwrap.dedent(
        """
        import sys, threading, time, levelsim
        print("start", flush=True)
        main = threading.main_thread().ident

        def stepping():
            # the main thread is in levelsim.run and has released the GIL (this thread runs)
            while sys._current_frames()[main].f_code.co_name != "run":
                time.sleep(0.001)
            time.sleep(0.1)  # well into the run; the condition above is what is waited for
            print("stepping", flush=True)

        threading.Thread(target=stepping, daemon=True).start()
        t0 = time.perf_counter()
        try:
            levelsim.run("heightmap")
        except KeyboardInterrupt:
            print(f"interrupted {time.perf_counter() - t0:.2f}", flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    assert p.stdout.readline().strip() == "stepping"
    t_sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    stopped_after = time.perf_counter() - t_sent
    assert p.returncode == 3, out
    assert out.startswith("interrupted"), out
    assert stopped_after < 5.0, stopped_after  # heightmap takes a minute to finish


def test_the_wheel_carries_its_libraries():
    import pathlib

    pkg = pathlib.Path(levelsim.__file__).parent
    ext = next(pkg.glob("_levelsim*.so"))
    ldd = subprocess.run(["ldd", str(ext)], capture_output=True, text=True, check=True).stdout
    for lib in ("libode.so.8", "libccd.so.2"):
        line = next(l for l in ldd.splitlines() if l.strip().startswith(lib))
        assert str(pkg) in line, line  # the copy in the package, not the system's
    for lib in ("libPayloadLeveler.so", "libTeamLeveler.so", "libTransportPlant.so", "libTeamMotion.so"):
        assert (pkg / lib).is_file(), lib
    # the plant from the package too, as TransportPlant.fmu (it ships libode itself)
    r = levelsim.run("s-bend", {"duration": 2.0, "plant": "fmu"})
    assert r.fault is None and r.metrics["sim_s"] == pytest.approx(2.0)
