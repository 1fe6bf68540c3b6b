"""Sampled series: loading a column from CSV/Parquet, validation, block averaging, differencing."""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from estimator.errors import DataError

__all__ = ["Series", "load_series", "check_values", "block_average", "difference"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Series:
    """A uniformly sampled scalar series and where it came from.

    Attributes
    ----------
    values : numpy.ndarray
        The samples, 1-D float64.
    rate : float
        Sample rate in Hz.
    name : str
        Column or variable name.
    source : str
        File (and processing steps) it was derived from, for reports.
    """

    values: np.ndarray
    rate: float
    name: str = "y"
    source: str = ""

    @property
    def dt(self) -> float:
        """Sample period in seconds."""
        return 1.0 / self.rate

    @property
    def time(self) -> np.ndarray:
        """Sample times in seconds, starting at 0."""
        return np.arange(self.values.size) / self.rate

    def __len__(self) -> int:
        return int(self.values.size)


def check_values(values, *, name: str = "series", min_samples: int = 2) -> np.ndarray:
    """Return ``values`` as a 1-D float array, or raise :class:`DataError` naming the problem.

    Parameters
    ----------
    values : array_like
        The samples.
    name : str
        Used in the error message (column name, "differenced series", ...).
    min_samples : int
        The least number of samples the caller needs.

    Raises
    ------
    DataError
        If the data are not 1-D, contain NaN or infinite values, have fewer than
        ``min_samples`` samples, or are constant.
    """
    try:
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name}: values are not numeric ({exc})") from None
    if x.ndim != 1:
        raise DataError(f"{name}: expected a 1-D series, got shape {x.shape}")
    bad = ~np.isfinite(x)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise DataError(f"{name}: {int(bad.sum())} NaN or infinite value(s), first at sample {first}")
    if x.size < min_samples:
        raise DataError(f"{name}: {x.size} samples, at least {min_samples} needed")
    scale = max(float(np.max(np.abs(x))), np.finfo(float).tiny)
    if float(np.ptp(x)) <= 1e-12 * scale:
        raise DataError(f"{name}: series is constant (all samples equal {x[0]:g})")
    return x


def load_series(path, column: str, rate: float) -> Series:
    """Read one column of a CSV or Parquet file as a :class:`Series`.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.csv`` (comma-separated, header row) or ``.parquet`` / ``.pq`` file.
    column : str
        Column to read.
    rate : float
        Sample rate in Hz (the file's rows are taken as uniformly sampled).

    Raises
    ------
    DataError
        If the file is missing or of unknown type, the column is absent (the message lists the
        columns present), or the values fail :func:`check_values`.
    """
    path = Path(path)
    if not rate > 0:
        raise DataError(f"sample rate must be positive, got {rate}")
    if not path.is_file():
        raise DataError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame = pd.read_csv(path)
    elif suffix in (".parquet", ".pq"):
        frame = pd.read_parquet(path)
    else:
        raise DataError(f"{path}: unknown file type {suffix!r}; use .csv or .parquet")
    if column not in frame.columns:
        present = ", ".join(map(str, frame.columns)) or "none"
        raise DataError(f"{path}: no column {column!r}; columns present: {present}")
    values = check_values(frame[column].to_numpy(), name=f"{path.name}:{column}")
    log.debug("loaded %d samples of %s from %s at %g Hz", values.size, column, path, rate)
    return Series(values, float(rate), column, str(path))


def block_average(series: Series, seconds: float) -> Series:
    r"""Average consecutive blocks of ``seconds`` length (the paper averages 50 Hz data per 10 s).

    .. math:: \bar y_j = \frac{1}{m}\sum_{i=0}^{m-1} y_{jm+i}, \qquad m = \mathrm{round}(T f_s)

    An incomplete last block is dropped. The result is sampled at :math:`f_s / m`.

    Raises
    ------
    DataError
        If ``seconds`` is not a whole number of samples, or leaves fewer than two blocks.
    """
    m = round(seconds * series.rate)
    if m < 1 or abs(m - seconds * series.rate) > 1e-6 * m:
        raise DataError(f"averaging window {seconds} s is not a whole number of samples at {series.rate} Hz")
    blocks = len(series) // m
    if blocks < 2:
        raise DataError(f"{series.name}: {len(series)} samples give {blocks} block(s) of {m}; at least 2 needed")
    dropped = len(series) - blocks * m
    if dropped:
        log.info("block average of %s: dropped %d trailing samples (incomplete block)", series.name, dropped)
    values = series.values[: blocks * m].reshape(blocks, m).mean(axis=1)
    return replace(series, values=values, rate=series.rate / m, source=f"{series.source} | mean per {seconds:g} s")


def difference(values: np.ndarray, d: int = 1) -> np.ndarray:
    r"""The ``d``-th difference :math:`\nabla^d y`, with :math:`\nabla y_k = y_k - y_{k-1}`."""
    if d < 0:
        raise DataError(f"differencing order must be >= 0, got {d}")
    return np.diff(np.asarray(values, dtype=float), n=d) if d else np.asarray(values, dtype=float)
