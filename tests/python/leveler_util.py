"""Helpers to step PayloadLeveler with fmpy's low-level FMU2Slave API."""
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave


class Leveler:
    """One PayloadLeveler instance, stepped by hand."""

    def __init__(self, unzipdir, md, name, params=None, start=0.0):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        for k, v in (params or {}).items():
            if k == "mode":
                self.fmu.setInteger([self.vr[k]], [int(v)])
            else:
                self.fmu.setReal([self.vr[k]], [float(v)])
        self.fmu.exitInitializationMode()
        self.t = start

    def set(self, **inputs):
        self.fmu.setReal([self.vr[k] for k in inputs], [float(v) for v in inputs.values()])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def saturated(self):
        return self.fmu.getBoolean([self.vr["saturated"]])[0]

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def open_fmu(path):
    md = read_model_description(path)
    return extract(path), md
