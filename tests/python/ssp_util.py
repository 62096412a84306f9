"""fmpy's SSP runner ignores the SSD's ParameterBindings: build the parameter set it accepts
(names `<component>.<variable>`) from the bindings of the SSD itself."""
from fmpy.ssp.ssd import read_ssd


def fmpy_parameter_set(ssp):
    params = []
    for comp in read_ssd(str(ssp)).system.elements:
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    p.name = f"{comp.name}.{p.name}"
                    params.append(p)

    class ParameterSet:
        parameters = params

    return ParameterSet()


def ssp_and_jacobi_run(exe, scenario, d, *flags):
    """`levelsim ssp SCENARIO` into `d`, and `levelsim run SCENARIO --exchange jacobi --plant fmu
    FLAGS --no-plots` into `d/run`: (the run's CompletedProcess, its run.csv rows as dicts)."""
    import csv
    import subprocess
    subprocess.run([exe, "ssp", str(scenario), "--out", str(d)], check=True, capture_output=True)
    out = d / "run"
    r = subprocess.run([exe, "run", str(scenario), "--out", str(out), "--exchange", "jacobi", "--plant", "fmu",
                        *flags, "--no-plots"], capture_output=True, text=True)
    with open(out / "run.csv") as f:
        return r, list(csv.DictReader(f))
