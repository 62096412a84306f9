"""Shared fixtures: the exported FMUs (built by `tests/run`, or exported here on demand)."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def levelsim_exe() -> pathlib.Path:
    exe = ROOT / "target" / "release" / "levelsim"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "--workspace"], cwd=ROOT, check=True)
    return exe


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> pathlib.Path:
    d = os.environ.get("LEVELSIM_FMU_DIR")
    if d:
        return pathlib.Path(d)
    out = tmp_path_factory.mktemp("fmus")
    subprocess.run([str(levelsim_exe()), "export", "--out", str(out)], check=True)
    return out


@pytest.fixture(scope="session")
def leveler_fmu(fmu_dir) -> str:
    p = fmu_dir / "PayloadLeveler.fmu"
    assert p.exists(), p
    return str(p)


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir) -> str:
    p = fmu_dir / "TransportPlant.fmu"
    assert p.exists(), p
    return str(p)


@pytest.fixture(scope="session")
def fmu3_dir(tmp_path_factory) -> pathlib.Path:
    """The FMI 3.0 exports (`levelsim export --fmi-version 3`, built by `tests/run` into
    $LEVELSIM_FMU3_DIR, or exported here on demand)."""
    d = os.environ.get("LEVELSIM_FMU3_DIR")
    if d:
        return pathlib.Path(d)
    out = tmp_path_factory.mktemp("fmus3")
    subprocess.run([str(levelsim_exe()), "export", "--fmi-version", "3", "--out", str(out)], check=True)
    return out
