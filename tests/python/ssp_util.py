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
