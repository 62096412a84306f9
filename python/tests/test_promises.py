"""The Python API keeps its documented promises: each docstring's claim (``Run.ok``, the
exceptions of :func:`levelsim.run`, the keys ``Simulation.controller_outputs`` names, the CLI
command :func:`levelsim.scenarios` points to) checked against what the package does."""
import re
import subprocess

import pytest

import levelsim
from cli_util import cli  # noqa: F401 (a fixture)


@pytest.mark.parametrize("duration, status", [(3.0, "startup_not_done"),
                                              (20.0, "route_not_completed")])
def test_run_ok_is_false_whenever_the_cli_exits_non_zero(tmp_path, cli, duration, status):
    r = levelsim.run("heightmap", {"duration": duration})
    assert r.fault is None and r.metrics["status"] == status
    assert not r.ok
    p = subprocess.run([str(cli), "run", "heightmap", "--no-plots", "--set",
                        f"duration={duration}", "--out", str(tmp_path)], capture_output=True)
    assert p.returncode != 0
    assert levelsim.run("tilt-5-0", {"duration": 8.0}).ok


def test_the_documented_exceptions(tmp_path):
    with pytest.raises(FileNotFoundError):
        levelsim.run(tmp_path / "missing.toml")
    with pytest.raises(FileNotFoundError):
        levelsim.run("no-such-scenario")
    with pytest.raises(TypeError):
        levelsim.run(3)
    with pytest.raises(TypeError):
        levelsim.run("tilt-5-0", [("duration", 1.0)])
    with pytest.raises(TypeError):
        levelsim.run("tilt-5-0", {"duration": object()})
    with pytest.raises(ValueError, match="controller.gain"):
        levelsim.run("tilt-5-0", {"controller.gain": -1.0})
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = [1\n")
    with pytest.raises(ValueError, match=r"line 1"):
        levelsim.run(bad)


def test_controller_outputs_has_the_keys_its_docstring_names():
    sim = levelsim.Simulation("tilt-5-0")
    sim.run_until(0.1)
    keys = set(sim.controller_outputs()[0])
    doc = levelsim.Simulation.controller_outputs.__doc__
    named = set(re.findall(r"``(\w+)``", doc))
    assert named == keys, (named, keys)


def test_scenarios_points_to_a_command_that_exists(cli):
    doc = levelsim.scenarios.__doc__
    cmd = re.search(r"``levelsim (\w+)``", doc).group(1)
    p = subprocess.run([str(cli), cmd], capture_output=True, text=True)
    assert p.returncode == 0 and "heightmap" in p.stdout
    assert set(levelsim.scenarios()) <= set(p.stdout.split())


def test_overrides_nested_too_deep_are_a_value_error_not_a_crash():
    nested = 1.0
    for _ in range(10_000):
        nested = [nested]
    with pytest.raises(ValueError, match="nested more than 16"):
        levelsim.run("tilt-5-0", {"duration": nested})
    with pytest.raises(ValueError, match="at most 16 parts"):
        levelsim.run("tilt-5-0", {".".join(["k"] * 100_000): 1.0})
