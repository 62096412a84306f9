"""levelsim from Python: co-simulation of a multi-robot team keeping a payload level.

A thin layer over the Rust core (the same code as the ``levelsim`` command line), in-process:

- :func:`run` runs a scenario to its end and returns a :class:`Run` (the metrics.json keys and
  run.csv's columns as numpy arrays);
- :class:`Simulation` steps one from Python (notebooks, other masters);
- :func:`sweep` runs the cartesian product of overrides, on local worker processes or, given a
  ``dask.distributed.Client``, one task per run on a Dask cluster: the same numbers either way.

Scenarios are the built-in names (:func:`scenarios`) or scenario files; overrides are dotted
keys with the values ``levelsim run --set KEY=VALUE`` takes (``{"controller.gain": 0.4}``).
Bad scenarios raise ``ValueError`` with the CLI's message (line and column for file errors). A
fault (the plant's, a stall, ...) does not raise from :func:`run`: it is reported in
``Run.fault`` and ``Run.metrics["fault"]`` (``check=True`` raises :class:`FaultError`);
:class:`Simulation` raises :class:`FaultError` from the step that hit it. Ctrl-C stops a run
(``KeyboardInterrupt``); the GIL is released while the simulation steps.

Units are SI; angles in radians, except columns and metrics named ``*_deg``.
"""

from __future__ import annotations

import itertools
import json
import os
import sys
import uuid
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence, Union

import numpy as np

from . import _levelsim
from ._levelsim import METRIC_COLUMNS, FaultError

if TYPE_CHECKING:  # pragma: no cover
    import pandas

# The models' libraries (packed into FMUs at run time) and ODE ship in this folder.
_levelsim.set_library_dir(str(Path(__file__).resolve().parent))

__all__ = [
    "FaultError",
    "LevelsimWarning",
    "METRIC_COLUMNS",
    "ScenarioNotFoundError",
    "Run",
    "Simulation",
    "run",
    "scenarios",
    "sweep",
]
__version__ = "0.1.0"

Scenario = Union[str, "os.PathLike[str]"]
"""A built-in scenario name or the path of a scenario file."""

Overrides = Mapping[str, Any]
"""Dotted scenario keys to values: bool, int, float, str or lists of them."""


class LevelsimWarning(UserWarning):
    """What ``levelsim run`` prints as ``levelsim: warning: ...`` (e.g. an envelope warning)."""


def scenarios() -> list[str]:
    """The built-in scenario names (``levelsim scenarios``)."""
    return _levelsim.scenarios()


def _scenario_arg(scenario: Scenario) -> str:
    s = os.fspath(scenario)
    if not isinstance(s, str):
        raise TypeError(f"scenario must be a name or a path, not {type(scenario).__name__}")
    if s not in _levelsim.scenarios() and not os.path.exists(s):
        raise ScenarioNotFoundError(
            2,
            "neither a built-in scenario (levelsim.scenarios()) nor a file",
            s,
        )
    return s


class ScenarioNotFoundError(FileNotFoundError, ValueError):
    """The scenario is neither a built-in name nor a file: a ``FileNotFoundError`` (and, as
    before it existed, a ``ValueError``)."""


def _pairs(overrides: Overrides | None) -> list[tuple[str, Any]]:
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise TypeError(f"overrides must be a dict of dotted keys, not {type(overrides).__name__}")
    out = []
    for k, v in overrides.items():
        if not isinstance(k, str):
            raise TypeError(f"override key {k!r} is not a str (dotted keys: 'controller.gain')")
        out.append((k, v))
    return out


class Run:
    """A finished run: what ``levelsim run`` writes, in memory.

    Attributes:
        scenario: the scenario's name.
        metrics: the metrics.json keys (``tilt_rms_deg``, ``fault``, ...).
        columns: run.csv's columns (``time``, ``payload_roll_deg``, ...) as float64 numpy
            arrays, one value per row of run.csv (every step unless ``output_interval``).
    """

    __slots__ = ("scenario", "metrics", "columns")

    def __init__(self, scenario: str, metrics: dict[str, Any], columns: dict[str, np.ndarray]):
        self.scenario = scenario
        self.metrics = metrics
        self.columns = columns

    @property
    def fault(self) -> str | None:
        """Why the run stopped early (the fault's text), or None if it ran to its end."""
        return self.metrics.get("fault")

    @property
    def ok(self) -> bool:
        """True if the run did its job: no fault, start-up done, and the route completed if it
        has one (``metrics["status"] == "ok"``); False exactly when ``levelsim run`` would exit
        non-zero (``failed``, ``startup_not_done``, ``route_not_completed``)."""
        return self.metrics.get("status") == "ok"

    def raise_for_fault(self) -> None:
        """Raise :class:`FaultError` with the fault's text if the run stopped on one."""
        if self.fault is not None:
            raise FaultError(self.fault)

    def to_pandas(self) -> "pandas.DataFrame":
        """run.csv as a pandas DataFrame (the same columns, in order)."""
        import pandas as pd

        return pd.DataFrame(self.columns, copy=False)

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __repr__(self) -> str:
        m = self.metrics
        state = f"fault {self.fault!r}" if self.fault else "ok"
        return (
            f"<levelsim.Run {self.scenario}: {len(self)} rows, tilt rms {m.get('tilt_rms_deg')} deg, "
            f"max {m.get('tilt_max_deg')} deg, {state}>"
        )


def run(
    scenario: Scenario,
    overrides: Overrides | None = None,
    fidelity: str | None = None,
    *,
    output_interval: float | None = None,
    check: bool = False,
) -> Run:
    """Run ``scenario`` to its end (or a fault), like ``levelsim run``, without writing files.

    Args:
        scenario: a built-in name (:func:`scenarios`) or a scenario file.
        overrides: dotted keys to values, as ``--set KEY=VALUE`` (``{"controller.gain": 0.4}``).
        fidelity: physics preset, as ``--fidelity``: ``"reference"``, ``"default"`` or ``"fast"``.
        output_interval: keep a row every this many seconds (a multiple of the step) and the
            last, as ``--output-interval``; the metrics still see every step.
        check: raise :class:`FaultError` if the run stopped on a fault (default: report it in
            ``Run.fault``).

    Returns:
        The :class:`Run`: ``metrics`` equal metrics.json's, ``columns`` run.csv's, number for
        number.

    Raises:
        ValueError: the scenario or an override is wrong (the CLI's message; line and column for
            errors in a file).
        TypeError: ``scenario`` is not a str or path, ``overrides`` not a dict of str keys, or a
            value not a bool, int, float, str or list or dict of them (a dict replaces a whole
            table: ``{"terrain": {"kind": "slope", "grade_deg": 5.0}}``).
        FileNotFoundError: the scenario is neither a built-in nor a file, or a file it names
            is missing.
        KeyboardInterrupt: Ctrl-C (the run stops within a step).
    """
    metrics_json, names, values, warning = _levelsim.run(
        _scenario_arg(scenario), _pairs(overrides), fidelity, output_interval
    )
    if warning:
        warnings.warn(warning, LevelsimWarning, stacklevel=2)
    table = np.frombuffer(values, dtype=np.float64).reshape(-1, len(names))
    data = table.T.copy()  # one column per row: contiguous, writable arrays
    metrics = json.loads(metrics_json)
    r = Run(metrics["scenario"], metrics, {n: data[k] for k, n in enumerate(names)})
    if check:
        r.raise_for_fault()
    return r


class Simulation:
    """A co-simulation stepped from Python: the blocks ``levelsim run`` wires, at the scenario's
    communication step.

    >>> sim = Simulation("tilt-5-0")
    >>> sim.run_until(2.0)
    >>> sim.plant_outputs()["payload_roll"]  # rad

    A fault raises :class:`FaultError` from the step that hit it (and from every later step);
    :attr:`fault` keeps its text.
    """

    __slots__ = ("_sim", "_external")

    def __init__(
        self,
        scenario: Scenario,
        overrides: Overrides | None = None,
        fidelity: str | None = None,
        *,
        controller: str | None = None,
    ):
        if controller not in (None, "python"):
            raise ValueError(f"controller must be None (the scenario's) or 'python', not {controller!r}")
        self._external = controller == "python"
        self._sim = _levelsim.Simulation(_scenario_arg(scenario), _pairs(overrides), fidelity,
                                         self._external)
        for w in self._sim.build_warnings():
            warnings.warn(w, LevelsimWarning, stacklevel=2)

    def step(self) -> None:
        """One communication step. Raises ``RuntimeError`` once the run is :attr:`done` by its
        duration."""
        self._sim.step()

    def run_until(self, t: float) -> None:
        """Step until the time ``t`` [s], at most the scenario's duration (Ctrl-C stops it
        between steps)."""
        self._sim.run_until(t)

    @property
    def done(self) -> bool:
        """True once the run is over: its duration reached, its route completed, or a fault."""
        return self._sim.done

    def metrics(self) -> dict[str, Any]:
        """The metrics of the steps so far, with metrics.json's keys (``tilt_rms_deg``,
        ``status``, ``controller``, ...), as ``levelsim run`` computes them."""
        return json.loads(self._sim.metrics_json())

    def controller_inputs(self) -> list[dict[str, float]]:
        """Each robot's controller inputs as the next step gives them (robot 1 first), by
        PayloadLeveler's names: ``payload_roll``, ``payload_pitch`` [rad] (the IMU),
        ``piston_length`` [m], ``piston_velocity`` [m/s], ``target_roll``, ``target_pitch``
        [rad], ``preview_roll_rate``, ``preview_pitch_rate`` [rad/s] and ``piston_load`` [N]
        (the motion law is evaluated once for the coming step to give the preview)."""
        return self._sim.controller_inputs()

    def controller_parameters(self) -> list[dict[str, float]]:
        """Each robot's parameters as levelsim gives its own leveler (PayloadLeveler's names:
        ``robot_x``, ``robot_y`` [m], ``kp`` [N/m], ``update_period`` [s], ..., ``mode``), for a
        controller of one's own that wants the same geometry and gains."""
        return self._sim.controller_parameters()

    def set_controller_outputs(self, outputs: Sequence[float | Mapping[str, Any]]) -> None:
        """With ``controller="python"``: each robot's outputs for the next step, robot 1 first:
        a piston force [N], or a dict with ``piston_force`` [N] and optionally
        ``piston_target`` [m] (default: the measured length), ``saturated`` and
        ``leveling_active`` (default False: the team drives only once every robot says its
        start-up is done)."""
        if not self._external:
            raise ValueError("set_controller_outputs needs Simulation(..., controller='python')")
        outputs = list(outputs)
        n = len(self._sim.controller_inputs())
        if len(outputs) != n:
            raise ValueError(f"set_controller_outputs: {len(outputs)} outputs for {n} robots")
        for i, o in enumerate(outputs):
            if isinstance(o, Mapping):
                unknown = set(o) - {"piston_force", "piston_target", "saturated", "leveling_active"}
                if unknown:
                    raise ValueError(f"set_controller_outputs: robot {i + 1}: unknown keys {sorted(unknown)}")
                self._sim.set_leveler_outputs(i, float(o["piston_force"]), o.get("piston_target"),
                                              bool(o.get("saturated", False)),
                                              bool(o.get("leveling_active", False)))
            else:
                self._sim.set_leveler_outputs(i, float(o))

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._sim.time

    @property
    def steps(self) -> int:
        """Communication steps taken."""
        return self._sim.steps

    @property
    def step_size(self) -> float:
        """The communication step [s]."""
        return self._sim.step_size

    @property
    def fault(self) -> str | None:
        """The fault that stopped the simulation, or None."""
        return self._sim.fault

    def plant_outputs(self) -> dict[str, float]:
        """The plant's outputs now, by TransportPlant.fmu variable name (``payload_roll`` [rad],
        ``robot[1].piston_length`` [m], ...)."""
        return self._sim.plant_outputs()

    def controller_outputs(self) -> list[dict[str, float]]:
        """Each robot's controller outputs (robot 1 first): ``piston_force`` [N],
        ``piston_target`` [m], ``saturated`` and ``leveling_active`` (1.0 or 0.0)."""
        return self._sim.controller_outputs()

    def row(self) -> dict[str, float]:
        """The run.csv row of now, by column."""
        return self._sim.row()

    def set_target(self, roll: float, pitch: float) -> None:
        """Set the desired payload roll and pitch [rad] of every leveler, from the next step."""
        self._sim.set_target(roll, pitch)

    def __repr__(self) -> str:
        return f"<levelsim.Simulation t={self.time:.3f} s, {self.steps} steps>"


# ---- sweeps -----------------------------------------------------------------------------


def _run_task(base: str, case: list[tuple[str, Any]]) -> tuple[str, str]:
    """One sweep run (a Dask task): ("ran", metrics JSON) or ("failed", message)."""
    return _levelsim.run_case(base, case)


def _sweep_base(scenario: Scenario) -> str:
    s = _scenario_arg(scenario)
    if s in _levelsim.scenarios():
        return s
    # a file: the workers may run elsewhere (another folder, another machine with the same
    # shared file system), so send its absolute path
    return str(Path(s).resolve())


def _cases(
    axes: Mapping[str, Sequence[Any]] | None,
    fixed: Overrides | None,
    explicit: Sequence[Overrides] | None = None,
) -> tuple[list[str], list[list[tuple[str, Any]]]]:
    if axes is None:
        axes = {}
    if not isinstance(axes, Mapping):
        raise ValueError("sweep: axes must be a dict of dotted keys to lists of values")
    if not axes and not explicit:
        raise ValueError(
            "sweep: nothing to run: give axes (a non-empty dict of dotted keys to lists of values) "
            "or cases (a list of dicts of overrides)"
        )
    names = sorted(axes)  # as `levelsim sweep` reads [axes]: keys sorted, the last varies fastest
    lists = []
    for k in names:
        v = axes[k]
        if isinstance(v, (str, bytes)) or not isinstance(v, Iterable):
            raise ValueError(f"sweep: axes[{k!r}] must be a list of values")
        v = list(v)
        if not v:
            raise ValueError(f"sweep: axes[{k!r}] is empty")
        lists.append(v)
    base = _pairs(fixed)
    runs = [base + list(zip(names, point)) for point in itertools.product(*lists)] if names else []
    # explicit runs after the product, as a sweep file's [[cases]]; their keys are columns too
    for j, c in enumerate(explicit or []):
        if not isinstance(c, Mapping):
            raise ValueError(f"sweep: cases[{j}] must be a dict of dotted keys to values")
        pairs = _pairs(c)
        for key, _ in pairs:
            if key not in names:
                names.append(key)
        runs.append(base + pairs)
    return names, runs


def _frame(
    names: list[str], cases: list[list[tuple[str, Any]]], outcomes: list[tuple[str, str]]
) -> "pandas.DataFrame":
    import pandas as pd

    extra: list[str] = []
    rows = []
    for k, (case, (status, payload)) in enumerate(zip(cases, outcomes)):
        point = dict(case)
        row: dict[str, Any] = {"run": k, **{n: point.get(n) for n in names}}
        if status == "ran":
            m = json.loads(payload)
            row["status"] = "fault" if m.get("fault") is not None else "ok"
            row["error"] = None
            for key, v in m.items():
                if key == "status":
                    # metrics.json's own status (ok, failed, startup_not_done, ...): the
                    # frame's `status` says whether the run ran, as sweep.csv's does
                    continue
                row[key] = v
                if key not in METRIC_COLUMNS and key not in extra:
                    extra.append(key)
        else:
            row["status"] = "error"
            row["error"] = payload
        rows.append(row)
    columns = ["run", *names, "status", "error", *METRIC_COLUMNS, *extra]
    df = pd.DataFrame(rows, columns=columns)
    for c in [*METRIC_COLUMNS, *extra]:
        values = [v for v in df[c] if v is not None and not (isinstance(v, float) and v != v)]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            # numbers: float64 with NaN where a run has none (int64 where every run has one)
            df[c] = pd.to_numeric(df[c])
    return df


def sweep(
    scenario: Scenario,
    axes: Mapping[str, Sequence[Any]] | None = None,
    client: Any = None,
    *,
    set: Overrides | None = None,
    cases: Sequence[Overrides] | None = None,
    jobs: int | None = None,
    retries: int = 2,
) -> "pandas.DataFrame":
    """Run ``scenario`` once per point of the cartesian product of ``axes``.

    Args:
        scenario: the base scenario (a built-in name or a file; with a Dask cluster, a file must
            be readable at the same absolute path on the workers).
        axes: dotted keys to lists of values (``{"controller.gain": [0.2, 0.4], "seed": [1, 2]}``);
            keys are taken sorted and the last varies fastest, as in ``levelsim sweep``.
        client: a ``dask.distributed.Client``: one task per run on its cluster. ``None``: local
            worker processes (``jobs`` of them, default one per core).
        set: overrides for every run (a sweep file's ``[set]``).
        cases: explicit runs after the product, each a dict of overrides (a sweep file's
            ``[[cases]]``; their keys become columns too, empty where a run does not set them).
        jobs: local worker processes (ignored with a client).
        retries: Dask retries of a task that raised (a worker that died is rescheduled by the
            scheduler, up to ``distributed.scheduler.allowed-failures`` times).

    Returns:
        One row per run, in product order: ``run``, the axes' keys, ``status`` (``ok``,
        ``fault``: ran and stopped on a fault, ``error``: did not run, see ``error``), ``error``,
        then every metric (sweep.csv's columns, then the wall-clock ``wall_s`` and
        ``real_time_factor``, which differ between runs of the same case). No run is left out:
        one that could not run (a bad value, a task Dask gave up on) is a row with its error.
    """
    names, runs = _cases(axes, set, cases)
    base = _sweep_base(scenario)
    if client is None:
        n = jobs or len(os.sched_getaffinity(0))
        results, failure = _levelsim.run_cases(
            base, runs, max(1, n), sys.executable, ["-m", "levelsim._worker"]
        )
        outcomes = [
            r if r is not None else ("failed", f"not run: {failure or 'its worker stopped'}")
            for r in results
        ]
    else:
        outcomes = _dask_outcomes(client, base, runs, retries)
    return _frame(names, runs, outcomes)


def _dask_outcomes(
    client: Any, base: str, cases: list[list[tuple[str, Any]]], retries: int
) -> list[tuple[str, str]]:
    from distributed import wait

    tag = uuid.uuid4().hex[:8]
    futures = client.map(
        _run_task,
        [base] * len(cases),
        cases,
        key=[f"levelsim-run-{tag}-{k}" for k in range(len(cases))],
        pure=False,
        retries=retries,
    )
    try:
        wait(futures)
        out = []
        for f in futures:
            if f.status == "finished":
                out.append(tuple(f.result()))
            elif f.status == "error":
                e = f.exception()
                out.append(("failed", f"dask: {type(e).__name__}: {e}"))
            else:
                out.append(("failed", f"dask: task {f.key} ended {f.status}"))
        return out
    except BaseException:
        client.cancel(futures)
        raise
