"""One sweep run: a scenario with ``--seed`` and ``--set`` values, or a study function; its metrics.

:func:`run_point` is what the isolated child process calls (:mod:`experiments.sweep.isolation`);
it never raises for a failing run but returns the error, so the sweep records it and goes on.
A scenario run is exactly ``python -m cosim run SCENARIO --seed S --set NAME=VALUE ...``: the
same :func:`cosim.simulate` call on the same scenario file and FMUs (shipped copies, identical
by content), recording the scenario's outputs plus the metrics' variables.
"""

from __future__ import annotations

import math
import os
import tempfile
import tomllib
import traceback
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["run_point"]


def _scenario(job: Mapping[str, Any]):
    from cosim.scenario import Scenario
    from cosim.sourcemap import SourceMap

    path = Path(job["scenario_file"])
    text = path.read_text()
    data = tomllib.loads(text)
    for slave, fmu in job["fmus"].items():  # the worker's cached copies, found by content hash
        data["slaves"][slave]["fmu"] = fmu
    name = job["scenario_name"]
    return Scenario.from_dict(data, base_dir=path.parent, path=Path(name), source=SourceMap(text, name))


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            value = float(value)  # numpy scalars
        except (TypeError, ValueError):
            raise TypeError(f"metric {name!r} is {value!r}, not a number") from None
    return float(value)


def _run_scenario(job: Mapping[str, Any]) -> tuple[dict[str, float], bytes | None]:
    import cosim
    from experiments.sweep.spec import Metric

    result = cosim.simulate(_scenario(job), stop_time=job["stop_time"], start_values=job["params"], seed=job["seed"],
                            output=job["output"], progress=False)
    metrics = {}
    for name, function, variable, options in job["metrics"]:
        try:
            metrics[name] = _number(name, Metric(name, function, variable, options).resolve()(result, variable, **options))
        except Exception as exc:
            raise RuntimeError(f"metric {name!r} ({function} of {variable}): {exc}") from exc
    series = None
    if job.get("timeseries"):
        fd, tmp = tempfile.mkstemp(suffix=".parquet")
        os.close(fd)
        try:
            series = Path(result.to_parquet(tmp)).read_bytes()
        finally:
            os.unlink(tmp)
    return metrics, series


def _run_function(job: Mapping[str, Any]) -> dict[str, float]:
    from experiments.sweep.spec import RESERVED, load_callable

    fn = load_callable(job["run"], what="study function")
    out = fn(dict(job["params"]), job["seed"])
    if not isinstance(out, Mapping):
        raise TypeError(f"{job['run']} returned {type(out).__name__}, not a dict of metrics")
    clash = [k for k in out if k in RESERVED or k in job["point"]]
    if clash:
        raise ValueError(f"{job['run']} returned {clash[0]!r}, which is a column of the runs table already")
    return {str(k): _number(str(k), v) for k, v in out.items()}


def run_point(job: Mapping[str, Any]) -> dict[str, Any]:
    """Run one job and return ``{"status", "metrics", "error", "timeseries"}``.

    ``status`` is ``"ok"`` or ``"failed"`` (with ``error``: the exception's type and message
    and the ``file:line`` it was raised at). An ``ok`` run whose metrics include NaN says so in
    ``error``.
    """
    try:
        if job["kind"] == "scenario":
            metrics, series = _run_scenario(job)
        else:
            metrics, series = _run_function(job), None
    except Exception as exc:  # a failing run is a result, not a crash of the sweep
        return {"status": "failed", "metrics": {}, "error": _error_text(exc), "timeseries": None}
    bad = [k for k, v in metrics.items() if math.isnan(v)]
    error = f"metric(s) {', '.join(bad)} are NaN" if bad else ""
    return {"status": "ok", "metrics": metrics, "error": error, "timeseries": series}


def _error_text(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}"
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        f = frames[-1]
        text += f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"
    return text
