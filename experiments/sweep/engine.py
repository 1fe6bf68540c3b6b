"""Run a sweep on Dask: a LocalCluster by default, or an existing cluster by its scheduler address.

The client plans the runs (:mod:`~experiments.sweep.plan`), skips those already in the folder's
table, ships the scenario and FMUs (:mod:`~experiments.sweep.shipping`), submits one task per
run and records each as it finishes (:mod:`~experiments.sweep.table`), with a progress bar of
runs done / failed / left and the time left.
"""

from __future__ import annotations

import contextlib
import gc
import json
import logging
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from experiments.sweep.errors import SweepError
from experiments.sweep.plan import plan_sweep
from experiments.sweep.shipping import ShipFiles, sha256
from experiments.sweep.spec import Sweep, load_sweep
from experiments.sweep.table import RunsTable
from experiments.sweep.task import run_on_worker

__all__ = ["run_sweep", "default_out"]

log = logging.getLogger(__name__)


def default_out(sw: Sweep) -> Path:
    """``experiments/out/sweeps/<name>/``."""
    return Path("experiments/out/sweeps") / sw.name


def _connect(scheduler: str, security: Any):
    from distributed import Client

    try:
        return Client(scheduler, security=security)
    except Exception as exc:  # OSError, TimeoutError, dask's TypeError for tls:// without certificates
        reason = f"{type(exc).__name__}: {exc}"
    # The Client that failed in its constructor still has its IO loop; its __del__ closes it by
    # waiting on that loop. Left to the garbage collector, that wait runs in whichever thread
    # collects next, often a new Client's IO-loop thread while it starts: dask gives that start 10 s,
    # then fails with a bare AssertionError (or hangs). Collect it here, outside the except block that
    # keeps its traceback alive.
    gc.collect()
    raise SweepError(f"cannot connect to the dask scheduler at {scheduler}: {reason}")


@contextlib.contextmanager
def _client(workers: int | None, scheduler: str | None, security: Any):
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        with _connect(scheduler, security) as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    # A run's crash is caught in its own process (isolation.py). A dask worker that still dies (out
    # of memory) takes only the run it was running with it: one task per worker at a time
    # (saturation 1), and that task is retried once elsewhere, then recorded as failed.
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        # dashboard on a free port: another cluster on this machine may hold dask's default 8787
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                          silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
            yield client


def _row(job: Mapping[str, Any], outcome: Mapping[str, Any]) -> dict[str, Any]:
    return {**job["point"], "seed": job["seed"], **outcome["metrics"], "status": outcome["status"],
            "error": outcome["error"], "wall_s": outcome["wall_s"], "worker": outcome["worker"], "key": job["key"]}


def run_sweep(sweep: str | Path | Mapping[str, Any] | Sweep, *, workers: int | None = None,
              scheduler: str | None = None, out: str | Path | None = None, progress: bool = True,
              security: Any = None, retry_failed: bool = False) -> pd.DataFrame:
    """Run a sweep (only the runs not done yet) and return its runs table.

    Parameters
    ----------
    sweep : path, dict or Sweep
        A sweep file, a dict with the same keys (``base_dir`` for relative paths), or a parsed sweep.
    workers : int, optional
        Worker processes of the LocalCluster (default: one per CPU). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of an existing cluster's scheduler (``tcp://host:8786``, ``tls://host:8786``).
    out : path, optional
        The sweep folder (default ``experiments/out/sweeps/<name>/``).
    progress : bool
        Show a progress bar.
    security : distributed.Security, optional
        TLS settings for a ``tls://`` scheduler (default: dask's configuration).
    retry_failed : bool
        Run failed and timed-out runs again too (default: only the missing ones).

    Returns
    -------
    pandas.DataFrame
        One row per run in design order: the swept parameters, ``seed``, the metrics, ``status``
        (``ok``/``failed``/``timeout``), ``error``, ``wall_s``, ``worker`` and ``key``.
        Also in ``OUT/runs.parquet``, written as runs finish.

    Raises
    ------
    SweepError
        Before anything runs, for a sweep that cannot run.
    """
    sw = load_sweep(sweep)
    out = Path(out) if out is not None else default_out(sw)
    plan = plan_sweep(sw)
    table = RunsTable(out, list(sw.parameters), list(sw.metrics), [j["key"] for j in plan.jobs])
    _write_meta(out, sw, plan)
    todo = [j for j in plan.jobs if table.status(j["key"]) is None
            or (retry_failed and table.status(j["key"]) != "ok")]
    try:
        if todo:
            _run(todo, plan, table, out, workers, scheduler, security, progress, len(plan.jobs))
    except BaseException:  # Ctrl-C or a lost scheduler: keep what finished, in runs.parquet too
        table.close()
        raise
    return table.close()


def _run(todo, plan, table: RunsTable, out: Path, workers, scheduler, security, progress: bool, total: int) -> None:
    from distributed import as_completed
    from tqdm import tqdm

    done_before = total - len(todo)
    ok = failed = 0
    bar = tqdm(total=len(todo), unit="run", disable=not progress, dynamic_ncols=True,
               desc=f"{out.name} ({done_before} of {total} done before)" if done_before else out.name)
    try:
        with _client(workers, scheduler, security) as client:
            if plan.files:
                name = "gyrocosim-files-" + sha256("".join(sorted(plan.files)))[:16]
                client.register_plugin(ShipFiles(plan.files), name=name)
            futures = {client.submit(run_on_worker, job, key=f"run-{job['key']}", pure=False): job for job in todo}
            for fut in as_completed(futures):
                job = futures.pop(fut)
                try:
                    outcome = fut.result()
                except Exception as exc:  # the dask worker itself died twice (KilledWorker), or similar
                    outcome = {"status": "failed", "metrics": {}, "error": f"dask: {type(exc).__name__}: {exc}",
                               "wall_s": float("nan"), "worker": ""}
                series = outcome.pop("timeseries", None)
                if series:
                    (out / "timeseries").mkdir(exist_ok=True)
                    (out / "timeseries" / f"{job['key']}.parquet").write_bytes(series)
                table.add(_row(job, outcome))
                ok += outcome["status"] == "ok"
                failed += outcome["status"] != "ok"
                bar.set_postfix_str(f"ok {ok}, failed {failed}, left {len(futures)}", refresh=False)
                bar.update()
    finally:
        bar.close()


def _write_meta(out: Path, sw: Sweep, plan) -> None:
    """``sweep.json``: what the summary needs to read the table (names, seeds, what ran)."""
    meta = {"name": sw.name, "title": sw.title, "parameters": list(sw.parameters), "metrics": list(sw.metrics),
            "seeds": sw.seeds, "method": sw.method, "runs": len(plan.jobs), "stop_time": sw.stop_time,
            "scenario": str(sw.scenario) if sw.scenario else None, "run": sw.run, "content": plan.content,
            "constants": sw.constants}
    (out / "sweep.json").write_text(json.dumps(meta, indent=2, default=str))
