"""Monte Carlo over seeds: run study functions, then means, 95 % intervals and paired differences.

:func:`run_cases` runs ``fn(params, seed)`` for every point of a grid and every seed and returns
the runs table (one row per run: the parameters, ``seed``, the metrics). :func:`interval` and
:func:`paired` summarise it: the arms of one seed share the noise, so the difference of two arms
is taken per seed and its interval is the paired one, much narrower than the two arms' own.
"""

from __future__ import annotations

import importlib
import logging
import math
from collections.abc import Callable, Iterable

import numpy as np
import pandas as pd
from scipy import stats
from tqdm import tqdm

from experiments.errors import StudyError

__all__ = ["run_cases", "interval", "paired", "resolve"]

log = logging.getLogger(__name__)


def resolve(fn: str | Callable) -> Callable:
    """A study function from ``"module:function"`` (or the function itself)."""
    if callable(fn):
        return fn
    module, _, name = str(fn).partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise StudyError(f"study function {fn!r} not found: {exc}") from None


def run_cases(fn: str | Callable, grid: Iterable[dict], seeds: Iterable[int], *, constants: dict | None = None,
              label: str = "runs", progress: bool = True) -> pd.DataFrame:
    """Run ``fn(params, seed)`` for each point of ``grid`` and each seed, in a plain loop.

    Parameters
    ----------
    fn : str or callable
        ``"module:function"`` returning ``dict[str, float]``.
    grid : iterable of dict
        The varied parameters of each point.
    seeds : iterable of int
    constants : dict, optional
        Passed inside ``params`` unchanged (not recorded in the table).
    label : str
        Progress-bar label.

    Returns
    -------
    DataFrame
        One row per run: the grid's parameters, ``seed``, the metrics.
    """
    fn = resolve(fn)
    points, seeds = list(grid), list(seeds)
    rows = []
    with tqdm(total=len(points) * len(seeds), desc=label, unit="run", disable=not progress) as bar:
        for point in points:
            for seed in seeds:
                metrics = fn({**(constants or {}), **point}, seed)
                rows.append({**point, "seed": seed, **metrics})
                bar.update()
    return pd.DataFrame(rows)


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
