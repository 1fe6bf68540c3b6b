"""Monte Carlo over seeds: run study functions, then means, 95 % intervals and paired differences.

:func:`run_cases` runs ``fn(params, seed)`` for every point of a grid and every seed on the
sweep engine (:mod:`experiments.sweep`, a dask LocalCluster by default) and returns the runs table (one row per run: the parameters, ``seed``, the metrics). :func:`interval` and
:func:`paired` summarise it: the arms of one seed share the noise, so the difference of two arms
is taken per seed and its interval is the paired one, much narrower than the two arms' own.
"""

from __future__ import annotations

import contextlib
import logging
import os
import math
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from experiments.errors import StudyError

__all__ = ["run_cases", "cluster", "interval", "paired"]

log = logging.getLogger(__name__)


def run_cases(fn: str, parameters: dict[str, list], seeds: Iterable[int], *, constants: dict | None = None,
              name: str = "runs", out: Path, workers: int | None = None, scheduler: str | None = None,
              progress: bool = True) -> pd.DataFrame:
    """Run the study function ``fn`` on every point of the ``parameters`` grid and every seed, through the sweep engine.

    Parameters
    ----------
    fn : str
        ``"module:function"``, called as ``fn(params, seed) -> dict[str, float]`` on the workers.
    parameters : dict of str to list
        The varied parameters (their grid is the product of the lists).
    seeds : iterable of int
    constants : dict, optional
        Reach the function inside ``params`` unchanged.
    name : str
        The sweep's name (progress bar, folder ``out/name``).
    out : Path
        Parent folder of the sweep's own (``runs.parquet`` and the journal).
    workers : int, optional
        Worker processes of the dask LocalCluster (default: one per CPU).
    scheduler : str, optional
        Address of a running dask cluster (:func:`cluster`) to use instead of starting one.

    Returns
    -------
    DataFrame
        One row per run: the parameters, ``seed``, the metrics, and the engine's ``status``, ``error``,
        ``wall_s``, ``worker``.

    Raises
    ------
    StudyError
        When a run failed (its error is in the message): a study with missing runs has no interval.
    """
    from experiments.sweep import run_sweep

    sweep = {"name": name, "run": fn, "parameters": parameters, "seeds": list(seeds), "constants": constants or {}}
    table = run_sweep(sweep, workers=workers, scheduler=scheduler, out=Path(out) / name, progress=progress)
    failed = table[table["status"] != "ok"]
    if len(failed):
        first = failed.iloc[0]
        raise StudyError(f"{len(failed)} of {len(table)} runs of {name} failed; first (seed {first['seed']}): "
                         f"{first['error']}; the runs table is {Path(out) / name / 'runs.parquet'}")
    return table


@contextlib.contextmanager
def cluster(workers: int | None = None):
    """A dask LocalCluster for several sweeps in a row; yields its scheduler address.

    Each sweep started without one starts its own cluster, and its workers' child interpreters
    import the toolchain again; a study of several sweeps pays that once this way.
    """
    from distributed import LocalCluster

    with LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=logging.ERROR) as lc:
        yield lc.scheduler_address


def interval(values, level: float = 0.95) -> dict:
    """Mean and the Student-t interval of the mean at ``level`` (``ci95``), with ``n`` and ``std``."""
    x = np.asarray(values, dtype=float)
    n = x.size
    mean = float(np.mean(x)) if n else math.nan
    if n < 2 or not np.all(np.isfinite(x)):
        return {"mean": mean, "ci95": [math.nan, math.nan], "n": int(n), "std": math.nan}
    sd = float(np.std(x, ddof=1))
    half = float(stats.t.ppf(0.5 + level / 2.0, n - 1)) * sd / math.sqrt(n)
    return {"mean": mean, "ci95": [mean - half, mean + half], "n": int(n), "std": sd}


def paired(table: pd.DataFrame, metric: str, a: str, b: str, *, by: str = "arm") -> dict:
    """``a − b`` of ``metric`` per seed (rows of ``table`` with ``by`` = a or b), its mean and interval.

    ``real`` says whether the interval excludes 0 (the difference is not chance at 5 %).
    """
    wide = table.pivot_table(index="seed", columns=by, values=metric, aggfunc="first")
    if a not in wide or b not in wide:
        raise StudyError(f"paired: arms {a!r} and {b!r} not both in the table (have {', '.join(map(str, wide))})")
    d = (wide[a] - wide[b]).dropna()
    out = interval(d.to_numpy())
    lo, hi = out["ci95"]
    out["real"] = bool(lo > 0 or hi < 0) if np.isfinite(lo) else False
    return out
