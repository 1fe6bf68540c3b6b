"""Stationarity tests: the runs test (as in the paper), ADF and KPSS (from statsmodels)."""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats
from statsmodels.tools.sm_exceptions import InterpolationWarning
from statsmodels.tsa.stattools import adfuller
from statsmodels.tsa.stattools import kpss as sm_kpss

from estimator.errors import DataError
from estimator.series import check_values

__all__ = ["RunsTest", "TestResult", "StationarityReport", "runs_test", "adf", "kpss", "stationarity"]


@dataclass(frozen=True)
class RunsTest:
    """Result of :func:`runs_test`: the U statistic, its two-sided p-value and the counts."""

    u: float
    pvalue: float
    runs: int
    n_above: int
    n_below: int
    cutoff: float


@dataclass(frozen=True)
class TestResult:
    """Statistic and p-value of a statsmodels test (ADF or KPSS)."""

    statistic: float
    pvalue: float
    lags: int


@dataclass(frozen=True)
class StationarityReport:
    """The three tests on one series and the decision taken from ADF and KPSS."""

    runs: RunsTest
    adf: TestResult
    kpss: TestResult
    alpha: float

    @property
    def stationary(self) -> bool:
        """The decision: ADF rejects a unit root at ``alpha``.

        KPSS (null: stationary) is reported as a cross-check, not combined into the decision:
        requiring both would add KPSS's own 5 % false rejections and over-difference one
        stationary series in twenty. The runs test is reported but does not decide either: it
        tests randomness, so a stationary but positively autocorrelated series (any ARMA with a
        dominant positive root) has too few runs and fails it as surely as a random walk does.
        """
        return self.adf.pvalue < self.alpha

    @property
    def tests_agree(self) -> bool:
        """Whether KPSS agrees with the ADF decision at ``alpha``."""
        return (self.kpss.pvalue >= self.alpha) == self.stationary

    def to_dict(self) -> dict:
        return {"runs": asdict(self.runs), "adf": asdict(self.adf), "kpss": asdict(self.kpss),
                "alpha": self.alpha, "stationary": self.stationary, "tests_agree": self.tests_agree}


def runs_test(x, cutoff="mean", *, correction: bool = True) -> RunsTest:
    r"""Wald–Wolfowitz runs test of a series about a cutoff (the paper's stationarity check).

    Each sample is marked above (:math:`x_k \ge c`) or below the cutoff; with :math:`N_1`
    above, :math:`N_2` below, :math:`N = N_1 + N_2` and :math:`r` runs,

    .. math::

        E[r] = \frac{2N_1N_2}{N} + 1, \qquad
        \operatorname{Var}[r] = \frac{2N_1N_2\,(2N_1N_2 - N)}{N^2 (N - 1)}, \qquad
        U = \frac{r - E[r]}{\sqrt{\operatorname{Var}[r]}}

    and :math:`|U| \le 1.96` accepts randomness at 5 %. For :math:`N < 50` and ``correction``,
    :math:`|r - E[r]|` is reduced by 0.5 (the SAS convention that statsmodels also follows).

    Parameters
    ----------
    x : array_like
        The series.
    cutoff : {"mean", "median"} or float
        Level that splits the samples.
    correction : bool
        Apply the small-sample continuity correction.

    Returns
    -------
    RunsTest

    Raises
    ------
    DataError
        If the series is invalid or all samples fall on one side of the cutoff.

    References
    ----------
    Wald, A. and Wolfowitz, J. (1940), On a test whether two samples are from the same
    population, *Ann. Math. Statist.* 11(2), 147–162.
    """
    x = check_values(x, name="runs test input", min_samples=3)
    if cutoff == "mean":
        level = float(np.mean(x))
    elif cutoff == "median":
        level = float(np.median(x))
    elif isinstance(cutoff, str):
        raise DataError(f"runs test cutoff must be 'mean', 'median' or a number, got {cutoff!r}")
    else:
        level = float(cutoff)
    above = x >= level
    n1 = int(above.sum())
    n2 = x.size - n1
    if n1 == 0 or n2 == 0:
        raise DataError(f"runs test: all {x.size} samples are on one side of the cutoff {level:g}")
    runs = 1 + int(np.count_nonzero(above[1:] != above[:-1]))
    n = x.size
    mean = 2.0 * n1 * n2 / n + 1.0
    var = 2.0 * n1 * n2 * (2.0 * n1 * n2 - n) / (n**2 * (n - 1.0))
    dev = runs - mean
    if correction and n < 50:
        dev = math.copysign(max(abs(dev) - 0.5, 0.0), dev)
    u = dev / math.sqrt(var)
    return RunsTest(u, float(2.0 * stats.norm.sf(abs(u))), runs, n1, n2, level)


def adf(x) -> TestResult:
    """Augmented Dickey–Fuller test (H0: unit root), lag order by AIC (statsmodels ``adfuller``)."""
    x = check_values(x, name="ADF input", min_samples=10)
    statistic, pvalue, lags, *_ = adfuller(x, autolag="AIC", result_object=False)
    return TestResult(float(statistic), float(pvalue), int(lags))


def kpss(x) -> TestResult:
    """KPSS test (H0: level stationarity), statsmodels ``kpss`` with automatic lags.

    statsmodels tabulates p-values only within [0.01, 0.1]; outside, the bound is returned.
    """
    x = check_values(x, name="KPSS input", min_samples=10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InterpolationWarning)
        statistic, pvalue, lags, _ = sm_kpss(x, regression="c", nlags="auto", result_object=False)
    return TestResult(float(statistic), float(pvalue), int(lags))


def stationarity(x, *, alpha: float = 0.05) -> StationarityReport:
    """Run the runs test, ADF and KPSS on ``x``; the decision is :attr:`StationarityReport.stationary`."""
    return StationarityReport(runs_test(x), adf(x), kpss(x), alpha)
