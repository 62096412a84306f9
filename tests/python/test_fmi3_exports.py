"""The FMI 3.0 exports (`levelsim export --fmi-version 3`) under fmpy: valid, read by fmpy as
FMI 3.0 with the same variables as the FMI 2.0 exports, simulated by fmpy's `simulate_fmu` to
the same numbers, bit for bit, for the same inputs and start values, and FMU states through
fmpy's FMU3Slave; fmutool 2.0 (fmu-manipulation-toolbox, its own venv) finds them compliant
(fmutool 1.7.4.1 reads FMI 2.0 only)."""
import math
import os
import pathlib
import shutil
import struct
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import ROOT

MODELS = ["PayloadLeveler", "TransportPlant", "TeamMotion", "TeamLeveler"]


def pair(fmu_dir, fmu3_dir, model):
    p2, p3 = fmu_dir / f"{model}.fmu", fmu3_dir / f"{model}.fmu"
    assert p2.exists() and p3.exists(), (p2, p3)
    return str(p2), str(p3)


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validate_reports_no_problems(fmu3_dir, model):
    problems = validate_fmu(str(fmu3_dir / f"{model}.fmu"))
    assert problems == [], problems


@pytest.mark.parametrize("model", MODELS)
def test_the_archive_is_fmi3_shaped(fmu3_dir, model):
    with zipfile.ZipFile(fmu3_dir / f"{model}.fmu") as z:
        names = z.namelist()
        xml = z.read("modelDescription.xml").decode()
    assert f"binaries/x86_64-linux/{model}.so" in names, names
    assert not any(n.startswith("binaries/linux64/") for n in names), names
    assert 'fmiVersion="3.0"' in xml
    assert 'generationDateAndTime="' in xml
    mode = (fmu3_dir / f"{model}.fmu").stat().st_mode & 0o777
    assert mode == 0o644, oct(mode)


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_reads_the_same_variables_as_in_the_fmi2_export(fmu_dir, fmu3_dir, model):
    p2, p3 = pair(fmu_dir, fmu3_dir, model)
    md2, md3 = read_model_description(p2), read_model_description(p3)
    assert (md2.fmiVersion, md3.fmiVersion) == ("2.0", "3.0")
    assert md3.instantiationToken == md2.guid
    assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate
    v3 = {v.name: v for v in md3.modelVariables}
    t = v3.pop("time")
    assert (t.valueReference, t.causality, t.type) == (0, "independent", "Float64")
    fmi3_type = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
    assert [v.name for v in md2.modelVariables] == list(v3)
    for k, a in enumerate(md2.modelVariables):
        b = v3[a.name]
        assert b.valueReference == k + 1, (a.name, b.valueReference)
        assert fmi3_type[a.type] == b.type, a.name
        assert (a.causality, a.variability, a.initial) == (b.causality, b.variability, b.initial), a.name
        assert a.unit == b.unit, a.name
        for attr in ("start", "min", "max"):
            x, y = getattr(a, attr), getattr(b, attr)
            assert same_value(a.type, x, y), (a.name, attr, x, y)
    outs2 = [u.variable.name for u in md2.outputs]
    outs3 = [u.variable.name for u in md3.outputs]
    assert outs2 == outs3 and outs3
    for a, b in zip(md2.outputs, md3.outputs):
        assert [d.name for d in a.dependencies] == [d.name for d in b.dependencies]


def same_value(fmi2_type, x, y):
    """Attribute texts of the two writers (`0` and `0.0`) as the values they stand for; floats to
    the bit."""
    if x is None or y is None:
        return x is None and y is None
    if fmi2_type == "Real":
        return struct.pack("<d", float(x)) == struct.pack("<d", float(y))
    if fmi2_type == "Integer":
        return int(x) == int(y)
    if fmi2_type == "Boolean":
        return (x in ("true", "1")) == (y in ("true", "1"))
    return x == y


def fmutool3():
    """fmu-manipulation-toolbox 2.0's fmutool (`.venv-fmutool3`, made by scripts/setup from
    tests/python/requirements-fmutool3.txt), or $LEVELSIM_FMUTOOL3."""
    exe = os.environ.get("LEVELSIM_FMUTOOL3") or str(ROOT / ".venv-fmutool3" / "bin" / "fmutool")
    assert pathlib.Path(exe).exists(), f"{exe} is missing: run scripts/setup"
    return exe


@pytest.mark.parametrize("model", MODELS)
def test_fmutool_2_finds_the_fmi3_exports_compliant(fmu3_dir, model):
    r = subprocess.run([fmutool3(), "-input", str(fmu3_dir / f"{model}.fmu"), "-check"],
                       capture_output=True, text=True)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "FMU Manipulation Toolbox version 2.0" in out, out
    assert "This FMU seems to be compliant with FMI-3.0." in out, out
    assert "No semantic error against the FMI-3 standard." in out, out
    assert "ERROR" not in out and "WARNING" not in out, out


def test_fmutool_reads_only_fmi2_and_says_so_for_the_fmi3_exports(fmu3_dir):
    """fmutool 1.7.4.1 (the pinned version, which checks the FMI 2.0 exports) refuses every FMI
    3.0 FMU by its version before any check; this pins that the refusal is about the version and
    nothing else. When a newer fmutool checks FMI 3.0, this fails: then require "compliant"."""
    exe = shutil.which("fmutool") or str(pathlib.Path(sys.executable).with_name("fmutool"))
    for model in MODELS:
        r = subprocess.run([exe, "-input", str(fmu3_dir / f"{model}.fmu"), "-check"],
                           capture_output=True, text=True)
        out = r.stdout + r.stderr
        errors = [line for line in out.splitlines() if line.startswith("ERROR")]
        assert errors == ["ERROR: fmutool only support FMI 2.0 versions.",
                          "ERROR: This FMU does not validate with FMI standard."], out


def outputs(path):
    md = read_model_description(path)
    return [v.name for v in md.modelVariables if v.causality == "output"]


def assert_bit_identical(r2, r3, names):
    """Every column, compared as bytes (so -0.0 against 0.0 or two NaNs would be told apart)."""
    assert len(r2) == len(r3), (len(r2), len(r3))
    assert np.ascontiguousarray(r2["time"]).tobytes() == np.ascontiguousarray(r3["time"]).tobytes()
    for n in names:
        a, b = np.ascontiguousarray(r2[n]), np.ascontiguousarray(r3[n])
        if a.tobytes() != b.tobytes():
            k = int(np.argmax(a != b))
            raise AssertionError(f"`{n}` differs first at row {k}: {a[k]!r} (FMI 2) vs {b[k]!r} (FMI 3)")


def varying(names, rows):
    """The outputs that change over the run (so the comparison is not of constants)."""
    return [n for n in names if np.ptp(rows[n].astype(float)) > 0]


def leveler_inputs(stop):
    t = np.linspace(0.0, stop, 401)
    return np.array(
        list(zip(t, 0.02 * np.sin(3 * t), 0.03 * np.cos(2 * t), 0.125 + 0.01 * np.sin(5 * t),
                 0.05 * np.cos(5 * t))),
        dtype=[("time", np.float64), ("payload_roll", np.float64), ("payload_pitch", np.float64),
               ("piston_length", np.float64), ("piston_velocity", np.float64)])


def test_payload_leveler_simulates_to_the_fmi2_numbers(fmu_dir, fmu3_dir):
    p2, p3 = pair(fmu_dir, fmu3_dir, "PayloadLeveler")
    names = outputs(p2)
    stop = 2.0
    kw = dict(start_time=0.0, stop_time=stop, step_size=0.001, output_interval=0.001,
              start_values={"robot_x": 0.5, "robot_y": -0.4, "mode": 1},
              input=leveler_inputs(stop), output=names)
    r2, r3 = simulate_fmu(p2, **kw), simulate_fmu(p3, **kw)
    assert_bit_identical(r2, r3, names)
    assert {"piston_force", "piston_target"} <= set(varying(names, r3)), varying(names, r3)


def test_transport_plant_simulates_to_the_fmi2_numbers(fmu_dir, fmu3_dir):
    p2, p3 = pair(fmu_dir, fmu3_dir, "TransportPlant")
    names = outputs(p2)
    kw = dict(start_time=0.0, stop_time=1.0, step_size=0.002, output_interval=0.002,
              start_values={f"robot[{i}].piston_force": 20.0 + 5 * i for i in (1, 2, 3)},
              output=names)
    r2, r3 = simulate_fmu(p2, **kw), simulate_fmu(p3, **kw)
    assert_bit_identical(r2, r3, names)
    assert "robot[1].piston_length" in varying(names, r3)


def test_team_motion_simulates_to_the_fmi2_numbers(fmu_dir, fmu3_dir):
    p2, p3 = pair(fmu_dir, fmu3_dir, "TeamMotion")
    names = outputs(p2)
    kw = dict(start_time=0.0, stop_time=6.0, step_size=0.002, output_interval=0.002, output=names)
    r2, r3 = simulate_fmu(p2, **kw), simulate_fmu(p3, **kw)
    assert_bit_identical(r2, r3, names)
    assert varying(names, r3), "every TeamMotion output is constant: the comparison shows nothing"


def test_fmu_state_round_trip_and_serialisation_through_fmpy(fmu3_dir):
    path = str(fmu3_dir / "PayloadLeveler.fmu")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(path)
    fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="s")
    fmu.instantiate()
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setFloat64([vr["robot_x"], vr["robot_y"]], [0.5, -1.0])
    fmu.exitInitializationMode()
    t = [0.0]

    def run(n, h=0.001):
        out = []
        for k in range(n):
            fmu.setFloat64([vr["payload_roll"], vr["payload_pitch"], vr["piston_length"]],
                           [0.01 * math.sin(0.01 * k), 0.02 * math.cos(0.013 * k), 0.125])
            event, terminate, early, last = fmu.doStep(t[0], h)
            assert (event, terminate, early) == (False, False, False)
            t[0] += h
            assert last == t[0]
            out.append(tuple(fmu.getFloat64([vr["piston_force"], vr["piston_target"], 0])))
        return out

    run(300)
    saved_t = t[0]
    state = fmu.getFMUState()
    a = run(200)
    fmu.setFMUState(state)
    t[0] = saved_t
    assert run(200) == a
    blob = fmu.serializeFMUState(state)
    fmu.freeFMUState(state)
    state2 = fmu.deserializeFMUState(blob)
    fmu.setFMUState(state2)
    t[0] = saved_t
    assert run(200) == a
    fmu.freeFMUState(state2)
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)


@pytest.mark.parametrize("model", ["TransportPlant", "TeamMotion"])
def test_fmi3_state_moves_into_a_new_instance_through_fmpy(fmu3_dir, model):
    """A serialised FMI 3 state of TransportPlant (its ODE world) and of TeamMotion (the route
    and the team law) restored into another instance: both then take the same steps to the
    same bits. The team is commanded to drive (TransportPlant) or drives off by itself from
    its operating point (TeamMotion), so the outputs move."""
    path = str(fmu3_dir / f"{model}.fmu")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Float64"]
    unzip = extract(path)

    def instance(name):
        f = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzip,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        f.instantiate()
        f.enterInitializationMode(startTime=0.0)
        if model == "TeamMotion":
            f.setFloat64([vr["settle"]], [0.0])
        f.exitInitializationMode()
        return f

    h = 0.002

    def run(f, t0, n):
        rows, t = [], t0
        for _ in range(n):
            if model == "TransportPlant":
                f.setFloat64([vr[f"robot[{i}].v"] for i in (1, 2, 3)], [0.1] * 3)
            f.doStep(t, h)
            t += h
            rows.append(tuple(f.getFloat64(outs)))
        return rows

    a = instance("a")
    run(a, 0.0, 250)
    blob = a.serializeFMUState(a.getFMUState())
    b = instance("b")
    b.setFMUState(b.deserializeFMUState(blob))
    ra, rb = run(a, 0.5, 250), run(b, 0.5, 250)
    assert ra == rb
    assert ra[0] != ra[-1], "the outputs did not move: the comparison shows nothing"
    for f in (a, b):
        f.terminate()
        f.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
