"""levelsim's modelDescription reader + writer checked by an outside tool: each fixture (a
Reference-FMU-style and a vendor-style file) read and written back by levelsim must pass fmpy's
schema validation (fmi2ModelDescription.xsd) and say what the source says, attribute for
attribute, as fmpy reads both."""
import pathlib
import subprocess

import pytest

from conftest import ROOT, levelsim_exe

FIXTURES = sorted((ROOT / "modeldescription" / "tests" / "fixtures").glob("*.xml"))


def attrs(o):
    """The attributes of an fmpy description object (a plain or a __slots__ class)."""
    names = getattr(o, "__slots__", None) or attrs(o).keys()
    return {k: getattr(o, k) for k in names}


def num(d):
    """Values as numbers where they are numbers ("1e-2" == "0.01")."""
    def f(x):
        try:
            return float(x)
        except (TypeError, ValueError):
            return x
    return {k: f(x) for k, x in d.items()}


def scalar(v):
    return (v.name, v.valueReference, v.type, v.causality, v.variability, v.initial, v.start,
            v.unit, v.min, v.max, v.nominal, v.description, v.declaredType and v.declaredType.name)


@pytest.mark.parametrize("src", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_rewritten_description_validates_and_matches_the_source(src, tmp_path):
    from fmpy import read_model_description
    out = tmp_path / "modelDescription.xml"
    subprocess.run([str(levelsim_exe()), "info", str(src), "--rewrite-xml", str(out)], check=True,
                   capture_output=True)
    a = read_model_description(str(src), validate=False)  # the vendor file has vendor attributes
    b = read_model_description(str(out), validate=True)  # raises on a schema violation
    assert len(a.modelVariables) == len(b.modelVariables) > 3
    for x, y in zip(a.modelVariables, b.modelVariables):
        assert scalar(x) == scalar(y)
    for attr in ["fmiVersion", "modelName", "guid", "description", "generationTool",
                 "variableNamingConvention", "numberOfEventIndicators"]:
        assert getattr(a, attr) == getattr(b, attr), attr
    for kind in ["coSimulation", "modelExchange"]:
        ia, ib = getattr(a, kind), getattr(b, kind)
        assert (ia is None) == (ib is None), kind
        if ia is not None:
            assert attrs(ia) == attrs(ib), kind
    assert a.defaultExperiment is not None
    assert num(attrs(a.defaultExperiment)) == num(attrs(b.defaultExperiment))
    assert [(u.name, attrs(u.baseUnit) if u.baseUnit else None, [attrs(d) for d in u.displayUnits])
            for u in a.unitDefinitions] == \
        [(u.name, attrs(u.baseUnit) if u.baseUnit else None, [attrs(d) for d in u.displayUnits])
         for u in b.unitDefinitions]
    assert [[attrs(i) for i in t.items] for t in a.typeDefinitions] == \
        [[attrs(i) for i in t.items] for t in b.typeDefinitions]
    assert [(o.variable.name, [d.name for d in (o.dependencies or [])]) for o in a.outputs] == \
        [(o.variable.name, [d.name for d in (o.dependencies or [])]) for o in b.outputs]
