"""Type stubs of the Rust extension (python/src/lib.rs). Use the ``levelsim`` package's API;
these are its building blocks."""

from os import PathLike
from typing import Any, Optional, Sequence, final

__all__ = [
    "FaultError",
    "METRIC_COLUMNS",
    "Simulation",
    "Worlds",
    "run",
    "run_case",
    "run_cases",
    "scenarios",
    "set_library_dir",
    "sweep_worker",
]

METRIC_COLUMNS: list[str]
"""sweep.csv's metric columns: the metrics.json keys without the wall clock."""

class FaultError(RuntimeError):
    """A run stopped by a fault (the plant's, a stall, a block that failed): the fault's text."""

def scenarios() -> list[str]:
    """The built-in scenario names."""

def set_library_dir(dir: str | PathLike[str]) -> bool:
    """Look for the models' libraries in ``dir`` first (once per process)."""

def run(
    scenario: str,
    overrides: Sequence[tuple[str, Any]],
    fidelity: Optional[str] = None,
    output_interval: Optional[float] = None,
) -> tuple[str, list[str], bytes, Optional[str]]:
    """(metrics JSON, run.csv columns, the values as native float64 bytes row-major, warning)."""

def run_case(base: str, case: Sequence[tuple[str, Any]]) -> tuple[str, str]:
    """One sweep run: ("ran", metrics JSON) or ("failed", message)."""

def run_cases(
    base: str,
    cases: Sequence[Sequence[tuple[str, Any]]],
    jobs: int,
    program: str | PathLike[str],
    args: Sequence[str],
) -> tuple[list[Optional[tuple[str, str]]], Optional[str]]:
    """Runs on ``jobs`` worker processes ``program args.. base``; (outcome or None per case,
    the error that ended a worker)."""

def sweep_worker(base: str) -> None:
    """The worker side of run_cases: cases on stdin, answers on stdout, until stdin closes."""

@final
class Simulation:
    """A co-simulation stepped from Python."""

    def __new__(
        cls,
        scenario: str,
        overrides: Sequence[tuple[str, Any]],
        fidelity: Optional[str] = None,
        external: bool = False,
    ) -> "Simulation": ...
    def step(self) -> None:
        """One communication step."""
    @property
    def done(self) -> bool:
        """Duration reached, route completed or a fault."""
    def controller_parameters(self) -> list[dict[str, float]]:
        """Each robot's PayloadLeveler parameters as levelsim sets them."""
    def build_warnings(self) -> list[str]:
        """Warnings made when the blocks were built."""
    def metrics_json(self) -> str:
        """The metrics so far, as JSON."""
    def controller_inputs(self) -> list[dict[str, float]]:
        """Each robot's leveler inputs, by port name."""
    def set_leveler_outputs(
        self,
        i: int,
        force: float,
        target: Optional[float] = None,
        saturated: bool = False,
        active: bool = False,
    ) -> None:
        """Set robot ``i``'s leveler outputs (an external controller)."""
    def run_until(self, t: float) -> None:
        """Step until ``t`` [s]."""
    @property
    def time(self) -> float:
        """Simulated time [s]."""
    @property
    def steps(self) -> int:
        """Communication steps taken."""
    @property
    def step_size(self) -> float:
        """The communication step [s]."""
    @property
    def fault(self) -> Optional[str]:
        """The fault that stopped the run, or None."""
    def plant_outputs(self) -> dict[str, float]:
        """The plant's outputs now, by FMU variable name."""
    def controller_outputs(self) -> list[dict[str, float]]:
        """Each robot's leveler outputs, by FMU variable name."""
    def row(self) -> dict[str, float]:
        """The run.csv row of now, by column."""
    def set_target(self, roll: float, pitch: float) -> None:
        """Set every leveler's desired payload roll and pitch [rad]."""

# One world's observation: (obs, tilt_deg, fault or None, done, time [s]).
_WorldObs = tuple[list[float], float, Optional[str], bool, float]

@final
class Worlds:
    """Many simulations of one scenario, each on a thread of its own (levelsim.gym)."""

    def __new__(cls, count: int) -> "Worlds": ...
    def __len__(self) -> int: ...
    def reset(
        self,
        worlds: Sequence[int],
        scenario: str,
        overrides: Sequence[tuple[str, Any]],
        seeds: Sequence[Optional[int]],
    ) -> list[_WorldObs]: ...
    def step(
        self, forces: Sequence[Sequence[float]], worlds: Optional[Sequence[int]] = None
    ) -> list[_WorldObs]: ...
    def metrics_json(self, i: int) -> str: ...
