"""`levelsim simulate X.ssp` on the SSPs `levelsim ssp` writes for a standing scenario (tilt-5-0,
shortened) and a driving one (the s-bend's first 12 s): against `levelsim run` with the same
exchange (golden columns: the payload's roll and pitch, piston lengths and forces, a chassis's
position and yaw, a speed command) and against fmpy's `simulate_ssp` (every column, by name).

Rows: `levelsim simulate` writes a row at t = 0 (after initialisation) and then one after each
step, labelled with the time reached; fmpy's `simulate_ssp` writes one after each step labelled
with the time the step started, and `levelsim run`'s run.csv one after each step labelled with
the time reached: simulate's row k + 1 is fmpy's row k and run.csv's row k."""
import csv
import io
import math
import subprocess
import zipfile

import numpy as np
import pytest

from conftest import ROOT, levelsim_exe
from ssp_util import fmpy_parameter_set, ssp_and_jacobi_run

STEP = 0.002


def simulate(ssp, out, *flags):
    r = subprocess.run([str(levelsim_exe()), "simulate", str(ssp), "--step", repr(STEP), "--output", str(out), *flags],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        return list(csv.DictReader(f))


def col(rows, name, deg=False):
    x = np.array([float(r[name]) for r in rows])
    return np.radians(x) if deg else x


STANDING = {  # simulate's column: (run.csv's column, in degrees)
    "plant.payload_true_roll": ("payload_roll_deg", True),
    "plant.payload_true_pitch": ("payload_pitch_deg", True),
    "plant.robot[1].piston_length": ("r1_length", False),
    "plant.robot[3].piston_length": ("r3_length", False),
    "robot2.piston_force": ("r2_force", False),
    "plant.robot[1].piston_force": ("r1_force", False),
}
DRIVING = {
    **STANDING,
    "plant.robot[1].x": ("r1_x", False),
    "plant.robot[3].yaw": ("r3_yaw_deg", True),
    "motion.robot[2].v": ("r2_cmd_v", False),
}


@pytest.fixture(scope="module", params=["standing", "driving"])
def case(request, tmp_path_factory):
    d = tmp_path_factory.mktemp("simulate-ssp-" + request.param)
    if request.param == "standing":
        duration = 10.0
        src = (ROOT / "scenarios" / "tilt-5-0.toml").read_text()
        scen = d / "tilt-short.toml"
        scen.write_text(src.replace('name = "tilt-5-0"', 'name = "tilt-short"').replace("duration = 20.0", f"duration = {duration}"))
        r, run = ssp_and_jacobi_run(str(levelsim_exe()), scen, d, "--controller", "fmu")
        assert r.returncode == 0, r.stderr
        golden, ssp = STANDING, d / "tilt-short.ssp"
    else:
        duration = 12.0
        scen = d / "drive-short.toml"
        scen.write_text(f'extends = "s-bend"\nname = "drive-short"\nduration = {duration}\n')
        r, run = ssp_and_jacobi_run(str(levelsim_exe()), scen, d, "--motion", "fmu", "--controller", "fmu")
        assert "route_not_completed" in r.stderr, r.stderr
        golden, ssp = DRIVING, d / "drive-short.ssp"
    return request.param, ssp, duration, run, golden, d


def test_simulate_ssp_equals_levelsim_run(case):
    kind, ssp, duration, run, golden, d = case
    rows = simulate(ssp, d / "sim.csv")  # Jacobi, the default
    assert float(rows[0]["time"]) == 0.0
    assert len(rows) == len(run) + 1 == round(duration / STEP) + 1
    assert float(rows[-1]["time"]) == pytest.approx(duration)
    worst = {}
    for name, (ref, deg) in golden.items():
        got, want = col(rows[1:], name), col(run, ref, deg)
        worst[name] = np.max(np.abs(got - want))
    print(kind, "simulate vs run:", worst)
    # run.csv prints degrees with the shortest round-trip text: its radians are within a few ulps
    assert all(w <= 1e-15 for w in worst.values()), worst
    # the comparison is of a moving loop, not of constants
    roll = col(rows, "plant.payload_true_roll")
    assert np.ptp(roll) > 1e-3, np.ptp(roll)
    if kind == "driving":
        x = col(rows, "plant.robot[1].x")
        assert x[-1] - x[0] > 0.2, x[-1] - x[0]


def test_simulate_ssp_equals_fmpy_simulate_ssp(case):
    from fmpy.ssp.simulation import simulate_ssp
    kind, ssp, duration, _, _, d = case
    rows = simulate(ssp, d / "sim.csv")
    res = simulate_ssp(str(ssp), stop_time=duration, step_size=STEP, parameter_set=fmpy_parameter_set(ssp))
    # the same columns, by name and in order
    assert list(rows[0].keys()) == list(res.dtype.names)
    n = len(rows) - 1
    assert len(res) in (n, n + 1), (len(res), n)  # fmpy's grid by repeated addition may step once more
    worst, where = 0.0, None
    for name in res.dtype.names[1:]:
        diff = np.max(np.abs(col(rows[1:], name) - res[name][:n].astype(float)))
        if diff > worst:
            worst, where = diff, name
    print(kind, "simulate vs fmpy: largest difference", worst, "in", where, "over", len(res.dtype.names) - 1, "columns")
    assert worst <= 1e-9, (where, worst)


def reordered(ssp, out, first):
    """A copy of `ssp` whose SSD lists the components `first` before the rest (the levelers
    before the plant, as `levelsim run` steps them)."""
    with zipfile.ZipFile(ssp) as z:
        entries = {i.filename: z.read(i.filename) for i in z.infolist()}
    ssd = entries["SystemStructure.ssd"].decode()
    head, rest = ssd.split("<ssd:Elements>\n", 1)
    body, tail = rest.split("    </ssd:Elements>", 1)
    comps = ["      <ssd:Component" + c for c in body.split("      <ssd:Component")[1:]]
    named = lambda c, n: f'name="{n}"' in c.split(">", 1)[0]
    order = [c for n in first for c in comps if named(c, n)] + [c for c in comps if not any(named(c, n) for n in first)]
    assert sorted(order) == sorted(comps)
    entries["SystemStructure.ssd"] = (head + "<ssd:Elements>\n" + "".join(order) + "    </ssd:Elements>" + tail).encode()
    with zipfile.ZipFile(out, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return out


def test_gauss_seidel_steps_the_components_in_the_ssd_order(tmp_path):
    """`--exchange gauss-seidel` on an SSD listing the levelers before the plant equals `levelsim
    run --exchange gauss-seidel` (levelers, then the plant, each on the newest outputs), and
    differs from the same SSD with the plant first."""
    src = (ROOT / "scenarios" / "tilt-5-0.toml").read_text()
    scen = tmp_path / "tilt-gs.toml"
    scen.write_text(src.replace('name = "tilt-5-0"', 'name = "tilt-gs"').replace("duration = 20.0", "duration = 10.0"))
    exe = str(levelsim_exe())
    subprocess.run([exe, "ssp", str(scen), "--out", str(tmp_path)], check=True, capture_output=True)
    r = subprocess.run([exe, "run", str(scen), "--out", str(tmp_path / "run"), "--exchange", "gauss-seidel", "--plant", "fmu",
                        "--controller", "fmu", "--no-plots"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "run" / "run.csv") as f:
        run = list(csv.DictReader(f))
    ssp = tmp_path / "tilt-gs.ssp"
    lev_first = reordered(ssp, tmp_path / "lev-first.ssp", ["robot1", "robot2", "robot3"])
    gs = simulate(lev_first, tmp_path / "gs.csv", "--exchange", "gauss-seidel")
    worst = {n: np.max(np.abs(col(gs[1:], n) - col(run, ref, deg))) for n, (ref, deg) in STANDING.items()}
    print("gauss-seidel simulate vs run:", worst)
    assert all(w <= 1e-15 for w in worst.values()), worst
    plant_first = simulate(ssp, tmp_path / "gs-plant-first.csv", "--exchange", "gauss-seidel")
    jacobi = simulate(lev_first, tmp_path / "jacobi.csv")
    f = "robot2.piston_force"
    assert np.max(np.abs(col(plant_first, f) - col(gs, f))) > 1e-6
    assert np.max(np.abs(col(jacobi, f) - col(gs, f))) > 1e-6


def test_the_ssp_with_fmi3_components_gives_the_same_csv(case):
    """The same SSP with its FMUs swapped for the FMI 3.0 exports (`levelsim export --fmi-version
    3 --scenario ...`): the closed loop through FMI 3 components writes the same CSV, byte for
    byte."""
    kind, ssp, duration, _, _, d = case
    scen = next(d.glob("*.toml"))
    f3 = d / "fmi3"
    subprocess.run([str(levelsim_exe()), "export", "--scenario", str(scen), "--fmi-version", "3", "--out", str(f3)],
                   check=True, capture_output=True)
    ssp3 = d / "fmi3.ssp"
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(ssp3, "w") as z:
        swapped = 0
        for name in src.namelist():
            data = src.read(name)
            if name.startswith("resources/") and name.endswith(".fmu"):
                data = (f3 / name.split("/")[1]).read_bytes()
                assert b'fmiVersion="3.0"' in zipfile.ZipFile(io.BytesIO(data)).read("modelDescription.xml")
                swapped += 1
            z.writestr(name, data)
    assert swapped == (3 if kind == "driving" else 2)
    simulate(ssp, d / "sim2.csv")
    simulate(ssp3, d / "sim3.csv")
    a, b = (d / "sim2.csv").read_text(), (d / "sim3.csv").read_text()
    assert a.count("\n") == round(duration / STEP) + 2
    assert a == b, next(i for i, (x, y) in enumerate(zip(a.splitlines(), b.splitlines())) if x != y)
