"""Real topography at default settings (issue 24): a window of the USGS DEM that matplotlib
ships (`bench/real_dem.py`, written as a GeoTIFF), scaled to 0.25 m of relief. On the paper's
rigid rods the team stalls there (robot 1's light plate slides and the formation gate waits);
with the defaults (a compliant stage with its brake, the team law adopting a slid plate's seat)
it completes at speed with the payload level while driving. Each of the defaults' parts is
shown doing its job on a window where it matters: without the seats (`path.seats = false`)
r25-06 crawls out of time; without the brake (`robot.stage_brake = false`) r25-07's light plate
slides off in the first seconds of start-up, where with it the team completes."""
import importlib.util
import json
import subprocess

from conftest import ROOT, levelsim_exe


def real_dem():
    spec = importlib.util.spec_from_file_location("real_dem", ROOT / "bench" / "real_dem.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run(scenario, out, *sets):
    extra = [x for kv in sets for x in ("--set", kv)]
    p = subprocess.run([str(levelsim_exe()), "run", str(scenario), "--no-plots", "--out", str(out)]
                       + extra, capture_output=True, text=True)
    return p.returncode, json.loads((out / "metrics.json").read_text()), p.stdout + p.stderr


def test_a_window_of_real_topography_is_driven_at_default_settings(tmp_path):
    names = real_dem().make(tmp_path, 8)
    assert "r25-06" in names and "r25-07" in names
    scenario = tmp_path / "r25-06.toml"
    rc, m, text = run(scenario, tmp_path / "default")
    assert rc == 0 and m["status"] == "ok", text
    assert m["route_completed"] and m["mean_speed_ratio"] >= 0.6, m
    assert m["tilt_driving_max_deg"] <= 0.5, m
    # the same window on the paper's rigid rods: not completed (what the defaults are for)
    rc, m, text = run(scenario, tmp_path / "rigid", "robot.stage_travel=[0.0, 0.0]")
    assert rc != 0 and not m["route_completed"], m
    assert "formation gate" in (m.get("fault") or ""), m
    # without the seats: the slid plates' offsets keep the formation gate nearly shut
    rc, m, text = run(scenario, tmp_path / "no-seats", "path.seats=false")
    assert rc != 0 and not m["route_completed"], m
    assert m["status"] == "route_not_completed", m


def test_the_brake_holds_the_plates_on_real_topography(tmp_path):
    real_dem().make(tmp_path, 8)
    scenario = tmp_path / "r25-07.toml"
    rc, m, text = run(scenario, tmp_path / "default")
    assert rc == 0 and m["route_completed"], text
    rc, m, text = run(scenario, tmp_path / "unbraked", "robot.stage_brake=false")
    assert rc != 0 and (m.get("fault") or "").startswith("payload_sliding"), m
    assert m["sim_s"] < 3.0, m
