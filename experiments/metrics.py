"""Scalar metrics of a recorded signal: RMS, spread, peak, final value, settling time, overshoot.

Every metric takes ``(result, variable, *, after=None, before=None, ...)`` and returns a float.
``result`` is what a run gives: a :class:`cosim.Result`, a pandas DataFrame indexed by time
(``Result.to_pandas()``), or a mapping with a ``"time"`` array; ``result`` may also be a
``(t, y)`` pair, with ``variable`` left out. The window keeps the samples with
``after <= t <= before`` (seconds), so a metric can skip a start-up transient.

Sweeps name them in their ``[metrics]`` table (``function = "rms"`` or, for any other
function with this signature, ``function = "package.module:function"``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["BUILTIN", "rms", "std", "mean", "max_abs", "final", "settling_time", "overshoot", "window"]


def window(result: Any, variable: str | None = None, *, after: float | None = None,
           before: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Times and values of ``variable`` inside ``[after, before]``.

    Raises
    ------
    KeyError
        When ``variable`` is not recorded in ``result``.
    ValueError
        When the window holds no sample.
    """
    if variable is None:
        t, y = result
    elif hasattr(result, "time_ns"):  # cosim.Result
        t, y = result.time, result[variable]
    elif hasattr(result, "index") and hasattr(result, "columns"):  # DataFrame
        if variable not in result.columns:
            raise KeyError(f"no recorded variable {variable!r}")
        t = result["time"].to_numpy() if "time" in result.columns else result.index.to_numpy()
        y = result[variable].to_numpy()
    elif isinstance(result, Mapping):
        t, y = result["time"], result[variable]
    else:
        raise TypeError(f"cannot read {variable!r} from a {type(result).__name__}")
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    keep = np.ones(t.shape, dtype=bool)
    if after is not None:
        keep &= t >= after
    if before is not None:
        keep &= t <= before
    if not keep.any():
        span = f"[{t[0]:.6g}, {t[-1]:.6g}] s" if len(t) else "no samples"
        raise ValueError(f"no samples of {variable or 'the signal'} with {after} <= t <= {before} (recorded: {span})")
    return t[keep], y[keep]


def rms(result: Any, variable: str | None = None, *, after: float | None = None, before: float | None = None) -> float:
    r"""Root mean square :math:`\sqrt{\frac1N\sum y_k^2}` over the window."""
    _, y = window(result, variable, after=after, before=before)
    return float(np.sqrt(np.mean(y * y)))


def std(result: Any, variable: str | None = None, *, after: float | None = None, before: float | None = None) -> float:
    """Standard deviation over the window (population, ``ddof = 0``)."""
    _, y = window(result, variable, after=after, before=before)
    return float(np.std(y))


def mean(result: Any, variable: str | None = None, *, after: float | None = None, before: float | None = None) -> float:
    """Mean over the window."""
    _, y = window(result, variable, after=after, before=before)
    return float(np.mean(y))


def max_abs(result: Any, variable: str | None = None, *, after: float | None = None, before: float | None = None) -> float:
    """Largest absolute value over the window."""
    _, y = window(result, variable, after=after, before=before)
    return float(np.max(np.abs(y)))


def final(result: Any, variable: str | None = None, *, after: float | None = None, before: float | None = None) -> float:
    """Last value in the window."""
    _, y = window(result, variable, after=after, before=before)
    return float(y[-1])


def settling_time(result: Any, variable: str | None = None, *, band: float, target: float | None = None,
                  after: float | None = None, before: float | None = None) -> float:
    """Time from the window start until ``|y - target| <= band`` holds for good.

    Parameters
    ----------
    band : float
        Half-width of the tolerance band, in the variable's unit (> 0).
    target : float, optional
        Value settled to (default: the last value in the window).

    Returns
    -------
    float
        Seconds after the first sample of the window; 0 when it is inside the band throughout,
        ``inf`` when the last sample is outside it (it has not settled).
    """
    if not band > 0:
        raise ValueError(f"band must be positive, got {band}")
    t, y = window(result, variable, after=after, before=before)
    ref = y[-1] if target is None else target
    outside = np.flatnonzero(np.abs(y - ref) > band)
    if len(outside) == 0:
        return 0.0
    if outside[-1] == len(y) - 1:
        return float("inf")
    return float(t[outside[-1] + 1] - t[0])


def overshoot(result: Any, variable: str | None = None, *, target: float | None = None, initial: float | None = None,
              after: float | None = None, before: float | None = None) -> float:
    r"""Overshoot beyond ``target`` in per cent of the step from ``initial``.

    .. math:: 100\,\max\big(0, \max_k\, (y_k - y_\infty)\,\mathrm{sign}(y_\infty - y_0)\big) / |y_\infty - y_0|

    Parameters
    ----------
    target : float, optional
        :math:`y_\infty` (default: the last value in the window).
    initial : float, optional
        :math:`y_0` (default: the first value in the window).
    """
    _, y = window(result, variable, after=after, before=before)
    y_end = y[-1] if target is None else target
    y0 = y[0] if initial is None else initial
    step = y_end - y0
    if step == 0:
        raise ValueError(f"overshoot of {variable or 'the signal'}: no step (initial = target = {y0})")
    return float(100.0 * max(0.0, float(np.max((y - y_end) * np.sign(step)))) / abs(step))


#: The metrics a sweep names without a module.
BUILTIN = {f.__name__: f for f in (rms, std, mean, max_abs, final, settling_time, overshoot)}
