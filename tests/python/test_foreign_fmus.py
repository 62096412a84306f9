"""FMUs we did not write: built with pythonfmu (PyPI), read by levelsim's modelDescription parser
(`levelsim info`), and compared with what fmpy reads from the same file."""
import pathlib
import subprocess
import sys
import textwrap

import pytest
from fmpy import read_model_description

from conftest import levelsim_exe

SLAVE = textwrap.dedent('''
    from pythonfmu import Fmi2Causality, Fmi2Variability, Fmi2Slave, Boolean, Integer, Real, String

    class Foreign(Fmi2Slave):
        author = "test"
        description = "A slave written with pythonfmu"

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.gain = 2.0
            self.u = 0.0
            self.y = 0.0
            self.count = 0
            self.flag = False
            self.label = "hello"
            self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
            self.register_variable(Real("u", causality=Fmi2Causality.input))
            self.register_variable(Real("y", causality=Fmi2Causality.output))
            self.register_variable(Integer("count", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))
            self.register_variable(Boolean("flag", causality=Fmi2Causality.local, variability=Fmi2Variability.discrete))
            self.register_variable(String("label", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))

        def do_step(self, current_time, step_size):
            self.y = self.gain * self.u
            self.count += 1
            return True
''')


@pytest.fixture(scope="module")
def foreign_fmu(tmp_path_factory):
    d = tmp_path_factory.mktemp("pythonfmu")
    src = d / "foreign.py"
    src.write_text(SLAVE)
    exe = pathlib.Path(sys.executable).with_name("pythonfmu")
    subprocess.run([str(exe), "build", "-f", str(src), "-d", str(d)], check=True, capture_output=True)
    fmus = list(d.glob("*.fmu"))
    assert len(fmus) == 1, fmus
    return fmus[0]


def test_levelsim_info_reads_a_pythonfmu_description(foreign_fmu):
    r = subprocess.run([str(levelsim_exe()), "info", str(foreign_fmu)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    md = read_model_description(str(foreign_fmu))
    assert md.guid in r.stdout
    for v in md.modelVariables:
        assert v.name in r.stdout, (v.name, r.stdout)
    assert "Co-Simulation" in r.stdout


def test_levelsim_info_refuses_a_non_fmu(tmp_path):
    bad = tmp_path / "x.fmu"
    bad.write_bytes(b"not a zip")
    r = subprocess.run([str(levelsim_exe()), "info", str(bad)], capture_output=True, text=True)
    assert r.returncode != 0
    assert "x.fmu" in r.stderr and "zip" in r.stderr, r.stderr


def test_levelsim_info_load_on_a_pythonfmu_binary(foreign_fmu):
    # pythonfmu's binary expects the host process to provide libpython's symbols (a Python
    # master has them): levelsim loads the Python runtime itself when a binary asks for it,
    # with no LD_PRELOAD
    env = {k: v for k, v in __import__("os").environ.items() if k != "LD_PRELOAD"}
    r = subprocess.run([str(levelsim_exe()), "info", "--load", str(foreign_fmu)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "instantiated and freed" in r.stdout