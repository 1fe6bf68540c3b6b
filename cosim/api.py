"""The one high-level call: :func:`simulate`."""

from __future__ import annotations

import copy
import logging
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from cosim.execution import Execution
from cosim.results import Result
from cosim.scenario import Scenario, apply_overrides, build, load_scenario

__all__ = ["simulate", "prepare", "load"]

log = logging.getLogger(__name__)


def load(path: str | Path) -> Scenario:
    """A scenario from a file: TOML (``.toml``) or a System Structure Package (``.ssp``)."""
    if Path(path).suffix.lower() == ".ssp":
        from cosim.ssp import load_ssp

        return load_ssp(path)
    return load_scenario(path)


def prepare(
    scenario: str | Path | Scenario | Mapping[str, Any],
    *,
    stop_time: float | None = None,
    step_size: float | None = None,
    start_time: float | None = None,
    start_values: Mapping[str, Any] | None = None,
    output: Sequence[str] | None = None,
    output_interval: float | None = None,
    real_time: bool | float | None = None,
    seed: int | None = None,
    progress: bool | None = None,
) -> Execution:
    """Validate a scenario and return the :class:`~cosim.execution.Execution` (not started).

    Parameters are those of :func:`simulate`.
    """
    if isinstance(scenario, (str, Path)):
        sc = load(scenario)
    elif isinstance(scenario, Scenario):
        sc = copy.copy(scenario)
        sc.slaves = {k: copy.copy(v) for k, v in scenario.slaves.items()}
        for v in sc.slaves.values():
            v.parameters = dict(v.parameters)
    else:
        sc = Scenario.from_dict(scenario)
    if start_values:
        apply_overrides(sc, start_values)
    if output is not None:
        sc.outputs = list(output)
    if output_interval is not None:
        sc.output_interval = output_interval
    if seed is not None:
        sc.seed = int(seed)
    system, settings = build(sc, stop_time=stop_time, step_size=step_size, start_time=start_time)
    if real_time is not None:
        settings["real_time"] = real_time
    if progress is None:
        progress = sys.stderr.isatty()
    start_ns, stop_ns = settings.pop("start_ns"), settings.pop("stop_ns")
    return Execution(system, start_ns, stop_ns, progress=progress, **settings)


def simulate(
    scenario: str | Path | Scenario | Mapping[str, Any],
    *,
    stop_time: float | None = None,
    step_size: float | None = None,
    start_time: float | None = None,
    start_values: Mapping[str, Any] | None = None,
    output: Sequence[str] | None = None,
    output_interval: float | None = None,
    real_time: bool | float | None = None,
    seed: int | None = None,
    progress: bool | None = None,
) -> Result:
    """Run a co-simulation scenario.

    ``None`` means "take it from the scenario, else from the FMUs' default experiment".

    Parameters
    ----------
    scenario : path, Scenario or dict
        A TOML file or ``.ssp`` package, a parsed :class:`~cosim.scenario.Scenario`, or a dict
        with the TOML layout.
    stop_time, step_size, start_time : float, optional
        Override the experiment times (seconds).
    start_values : mapping, optional
        ``{"slave.variable": value}``: parameters and start values (like ``--set``).
    output : sequence of str, optional
        Variables or glob patterns to record (default: the scenario's, else all inputs and outputs).
    output_interval : float, optional
        Recording interval in seconds (a multiple of the step).
    real_time : bool or float, optional
        Pace to real time (True) or to a real-time factor.
    seed : int, optional
        Override the scenario seed.
    progress : bool, optional
        Show a progress bar (default: when stderr is a terminal).

    Returns
    -------
    Result

    Raises
    ------
    ScenarioError
        Before any slave starts, for a scenario that cannot run.
    SlaveError
        When a slave fails while running; ``exc.result`` holds the results recorded so far.
    """
    execution = prepare(scenario, stop_time=stop_time, step_size=step_size, start_time=start_time,
                        start_values=start_values, output=output, output_interval=output_interval,
                        real_time=real_time, seed=seed, progress=progress)
    return execution.run()
