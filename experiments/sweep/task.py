"""The dask task of one run: find the shipped files, run the point in the isolated child, time it."""

from __future__ import annotations

import time
from typing import Any

from experiments.sweep.isolation import RunDied, RunTimeout, runner
from experiments.sweep.shipping import cached_path

__all__ = ["run_on_worker"]


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except ValueError:  # called outside a worker (in-process use)
        import socket

        return socket.gethostname()


def run_on_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Run one job; return its outcome with ``status``, ``metrics``, ``error``, ``wall_s`` and ``worker``.

    ``status`` is ``ok``, ``failed`` (the run raised, or its process died) or ``timeout``.
    """
    local = dict(job)
    if job["kind"] == "scenario":
        local["scenario_file"] = cached_path(job["scenario"], ".toml")
        local["fmus"] = {slave: cached_path(digest, ".fmu") for slave, digest in job["fmus"].items()}
    child = runner()
    t0 = time.perf_counter()
    try:
        child.start()
        t0 = time.perf_counter()  # the run's own time, without the child's start-up
        out = child.call(local, job.get("timeout"))
    except RunDied as exc:
        out = {"status": "failed", "metrics": {}, "error": str(exc), "timeseries": None}
    except RunTimeout as exc:
        out = {"status": "timeout", "metrics": {}, "error": str(exc), "timeseries": None}
    return {**out, "wall_s": time.perf_counter() - t0, "worker": _worker_name()}
