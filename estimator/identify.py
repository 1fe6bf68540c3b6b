"""Identification of an ARIMA error model: differencing order, ARMA order by AIC/BIC, fit, diagnostics."""

from __future__ import annotations

import logging
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np
from tqdm import tqdm
from statsmodels.tools.sm_exceptions import ConvergenceWarning
from statsmodels.tsa.statespace.sarimax import SARIMAX

from estimator.errors import DataError, FitError, ModelError
from estimator.series import Series, check_values, difference
from estimator.stationarity import StationarityReport, stationarity
from estimator.statespace import StateSpace, arima_state_space

__all__ = ["ArimaModel", "Identification", "fit_arima", "select_order", "choose_d", "identify",
           "min_samples", "SAMPLES_PER_PARAMETER"]

log = logging.getLogger(__name__)

#: Samples required per estimated parameter (after differencing) before a fit is attempted.
SAMPLES_PER_PARAMETER = 10


def min_samples(order: tuple[int, int, int], *, measurement_error: bool = False) -> int:
    """Samples of the raw series needed to fit ``order`` = (p, d, q).

    ``SAMPLES_PER_PARAMETER`` per parameter (AR, MA, innovation variance, the mean when
    ``d = 0``, the measurement variance if fitted) after losing ``d`` samples to differencing.
    """
    p, d, q = order
    k = p + q + 1 + (d == 0) + bool(measurement_error)
    return SAMPLES_PER_PARAMETER * k + d


def _check_order(order) -> tuple[int, int, int]:
    try:
        p, d, q = (int(v) for v in order)
    except (TypeError, ValueError):
        raise ModelError(f"order must be three integers p,d,q, got {order!r}") from None
    if min(p, d, q) < 0:
        raise ModelError(f"order {p},{d},{q}: p, d and q must be >= 0")
    return p, d, q


@dataclass
class ArimaModel:
    r"""A fitted ARIMA(p, d, q) model of a series, optionally with white measurement noise.

    .. math:: \phi(L)\,\nabla^d (y_k - \mu) = \theta(L)\,a_k, \quad a_k \sim N(0, \sigma_a^2),
              \qquad z_k = y_k + v_k,\ v_k \sim N(0, r)

    :math:`\mu` is only present for ``d = 0``; ``r`` is 0 unless fitted. ARIMA(p, 1, q) of
    the raw series is ARMA(p, q) of its first difference: the paper's "ARIMA(3,0,1)" of the
    differenced series is ``order=(3, 1, 1)`` here.

    Attributes
    ----------
    order : tuple of int
        (p, d, q).
    ar, ma : list of float
        :math:`\phi_1..\phi_p`, :math:`\theta_1..\theta_q` (statsmodels' sign convention).
    sigma2, mean, r : float
        :math:`\sigma_a^2`, :math:`\mu`, measurement noise variance.
    bse : dict
        Standard errors: ``ar``, ``ma`` (lists), ``sigma2``, ``r``.
    aic, bic, llf : float
        Information criteria and log-likelihood.
    nobs : int
        Samples fitted.
    ljung_box : dict
        Ljung–Box test of the standardised residuals: ``lags``, ``statistic``, ``pvalue``.
    rate : float or None
        Sample rate of the series fitted, Hz.
    """

    order: tuple[int, int, int]
    ar: list[float]
    ma: list[float]
    sigma2: float
    mean: float = 0.0
    r: float = 0.0
    bse: dict = field(default_factory=dict)
    aic: float = float("nan")
    bic: float = float("nan")
    llf: float = float("nan")
    nobs: int = 0
    ljung_box: dict = field(default_factory=dict)
    rate: float | None = None

    def state_space(self, *, r: float | None = None) -> StateSpace:
        """The model as a :class:`StateSpace` (:func:`arima_state_space`); ``r`` overrides the fitted R."""
        r = self.r if r is None else r
        if not r > 0:
            raise ModelError("measurement noise variance is 0 (not fitted); pass r > 0 "
                             "or fit with measurement_error=True")
        return arima_state_space(self.ar, self.ma, self.sigma2, d=self.order[1], r=r, mean=self.mean,
                                 dt=1.0 / self.rate if self.rate else None)

    def to_dict(self) -> dict:
        """JSON-serializable form; :meth:`from_dict` reads it back."""
        return {**asdict(self), "order": list(self.order)}

    @classmethod
    def from_dict(cls, data: dict) -> ArimaModel:
        """Read :meth:`to_dict` output (or ``identify --json``; other keys are ignored)."""
        known = {k: v for k, v in data.items() if k in cls.__dataclass_fields__}
        missing = sorted({"order", "ar", "ma", "sigma2"} - set(known))
        if missing:
            raise ModelError(f"not an ARIMA model description: missing {', '.join(missing)}")
        return cls(**{**known, "order": _check_order(known["order"])})


def fit_arima(y, order, *, measurement_error: bool = False, rate: float | None = None) -> ArimaModel:
    r"""Fit ARIMA(p, d, q) by exact maximum likelihood (statsmodels ``SARIMAX``).

    A stationary model (``d = 0``) is fitted to :math:`y - \bar y`, with :math:`\mu = \bar y`;
    an integrated one to :math:`y` directly, differencing inside the state space.

    Parameters
    ----------
    y : array_like
        The series.
    order : (int, int, int)
        (p, d, q).
    measurement_error : bool
        Also estimate the variance ``r`` of white noise added to the ARIMA process.
    rate : float, optional
        Sample rate, kept on the model.

    Raises
    ------
    DataError
        If the series is invalid or too short for the order (:func:`min_samples`).
    FitError
        If statsmodels fails.

    References
    ----------
    Box, G. E. P., Jenkins, G. M., Reinsel, G. C. and Ljung, G. M. (2015), *Time Series
    Analysis: Forecasting and Control*, 5th ed., Wiley, ch. 7. Ljung, G. M. and Box, G. E. P.
    (1978), On a measure of lack of fit in time series models, *Biometrika* 65(2), 297–303.
    """
    p, d, q = _check_order(order)
    need = min_samples((p, d, q), measurement_error=measurement_error)
    y = check_values(y, name="series", min_samples=2)
    if y.size < need:
        raise DataError(f"series has {y.size} samples; ARIMA({p},{d},{q}) needs at least {need} "
                        f"({SAMPLES_PER_PARAMETER} per parameter after differencing)")
    check_values(difference(y, d), name=f"series differenced {d} time(s)", min_samples=2)
    mean = float(np.mean(y)) if d == 0 else 0.0
    # Fit in units of the (differenced) series' spread: angles in rad are ~1e-4 and the
    # optimizer then stalls. AR/MA are scale-free; variances and the likelihood are mapped back.
    scale = float(np.std(difference(y, d))) or 1.0
    model = SARIMAX((y - mean) / scale, order=(p, d, q), trend="n", measurement_error=measurement_error)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        try:
            res = model.fit(disp=False)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise FitError(f"ARIMA({p},{d},{q}) fit failed: {exc}") from exc
    if any(issubclass(w.category, ConvergenceWarning) for w in caught):
        log.warning("ARIMA(%d,%d,%d): maximum likelihood did not fully converge", p, d, q)
    variance = {"sigma2", "var.measurement_error"}
    params = {n: v * scale**2 if n in variance else v for n, v in zip(res.param_names, np.asarray(res.params, float))}
    bse = {n: v * scale**2 if n in variance else v for n, v in zip(res.param_names, np.asarray(res.bse, float))}
    jacobian = 2.0 * res.nobs_effective * np.log(scale)  # -2 ln L of y = that of y/scale + this
    ar_names = [f"ar.L{i}" for i in range(1, p + 1)]
    ma_names = [f"ma.L{i}" for i in range(1, q + 1)]
    lags = max(1, min(10, (y.size - d) // 5))
    lb = res.test_serial_correlation("ljungbox", lags=[lags])[0]
    if not np.all(np.isfinite(res.params)):
        raise FitError(f"ARIMA({p},{d},{q}) fit returned non-finite parameters")
    return ArimaModel(
        order=(p, d, q),
        ar=[params[n] for n in ar_names],
        ma=[params[n] for n in ma_names],
        sigma2=params["sigma2"],
        mean=mean,
        r=params.get("var.measurement_error", 0.0),
        bse={"ar": [bse[n] for n in ar_names], "ma": [bse[n] for n in ma_names], "sigma2": bse["sigma2"],
             "r": bse.get("var.measurement_error", 0.0)},
        aic=float(res.aic + jacobian),
        bic=float(res.bic + jacobian),
        llf=float(res.llf - jacobian / 2),
        nobs=int(res.nobs),
        ljung_box={"lags": lags, "statistic": float(lb[0, -1]), "pvalue": float(lb[1, -1])},
        rate=rate,
    )


def select_order(y, d: int, *, max_p: int = 4, max_q: int = 2, criterion: str = "bic",
                 rate: float | None = None, progress: bool = False) -> tuple[ArimaModel, list[dict]]:
    r"""Fit ARIMA(p, d, q) for all :math:`p \le` ``max_p``, :math:`q \le` ``max_q``; keep the best.

    .. math:: \mathrm{AIC} = -2\ln L + 2k, \qquad \mathrm{BIC} = -2\ln L + k\ln N

    Orders the series is too short for (:func:`min_samples`) are skipped. ``progress`` shows
    a progress bar of the fits on stderr (long series take minutes).

    Returns
    -------
    model : ArimaModel
        The fit with the least ``criterion``.
    table : list of dict
        ``p``, ``q``, ``aic``, ``bic`` of every fit, in the order tried.

    References
    ----------
    Akaike, H. (1974), *IEEE Trans. Autom. Control* 19(6), 716–723. Schwarz, G. (1978),
    *Ann. Statist.* 6(2), 461–464.
    """
    if criterion not in ("aic", "bic"):
        raise ModelError(f"criterion must be 'aic' or 'bic', got {criterion!r}")
    y = check_values(y, name="series", min_samples=2)
    best, table = None, []
    orders = [(p, q) for p in range(max_p + 1) for q in range(max_q + 1)]
    for p, q in tqdm(orders, desc="ARIMA fits", unit="fit", disable=not progress, leave=False):
        if y.size < min_samples((p, d, q)):
            log.info("skipping ARIMA(%d,%d,%d): %d samples are too few", p, d, q, y.size)
            continue
        fit = fit_arima(y, (p, d, q), rate=rate)
        table.append({"p": p, "q": q, "aic": fit.aic, "bic": fit.bic})
        if best is None or getattr(fit, criterion) < getattr(best, criterion):
            best = fit
    if best is None:
        raise DataError(f"series has {y.size} samples, too few for any ARIMA(p,{d},q); "
                        f"ARIMA(0,{d},0) needs {min_samples((0, d, 0))}")
    return best, table


def choose_d(y, *, max_d: int = 2, alpha: float = 0.05) -> tuple[int, list[StationarityReport]]:
    """Smallest ``d`` for which :math:`\\nabla^d y` is stationary (ADF, see :attr:`StationarityReport.stationary`).

    Returns ``d`` and the report of every difference examined; ``max_d`` if none passes (logged).
    """
    reports = []
    for d in range(max_d + 1):
        x = check_values(difference(y, d), name=f"series differenced {d} time(s)", min_samples=10)
        reports.append(stationarity(x, alpha=alpha))
        if reports[-1].stationary:
            return d, reports
    log.warning("series still non-stationary after %d differences; using d=%d", max_d, max_d)
    return max_d, reports


@dataclass
class Identification:
    """Result of :func:`identify`: the tests, the order search and the fitted model."""

    series: Series
    stationarity: list[StationarityReport]
    model: ArimaModel
    criterion: str
    table: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        """One JSON object: the model's fields plus ``runs_test_u`` (raw series) and the tests."""
        raw = self.stationarity[0]
        return {
            **self.model.to_dict(),
            "runs_test_u": raw.runs.u,
            "runs_test_pvalue": raw.runs.pvalue,
            "adf_pvalue": raw.adf.pvalue,
            "kpss_pvalue": raw.kpss.pvalue,
            "stationarity": [r.to_dict() for r in self.stationarity],
            "criterion": self.criterion,
            "selection": self.table,
            "column": self.series.name,
            "source": self.series.source,
            "samples": len(self.series),
        }


def identify(series: Series, *, order=None, criterion: str = "bic", max_p: int = 4, max_q: int = 2,
             max_d: int = 2, measurement_error: bool = False, progress: bool = False) -> Identification:
    """Test stationarity, choose ``d``, select (p, q) by ``criterion`` and fit: the whole identification.

    Parameters
    ----------
    series : Series
        The (possibly block-averaged) series.
    order : (p, d, q), optional
        Fit this order instead of choosing one; the tests are still run and reported.
    criterion : {"bic", "aic"}
        Order selection criterion.
    max_p, max_q, max_d : int
        Search limits.
    measurement_error : bool
        Refit the chosen order with a white measurement noise variance (needed to filter).
    progress : bool
        Progress bar of the order search on stderr.
    """
    y = series.values
    if order is not None:
        order = _check_order(order)
        need = min_samples(order, measurement_error=measurement_error)
        if len(series) < need:
            raise DataError(f"{series.name}: {len(series)} samples; ARIMA{order} needs at least {need}")
        reports = [stationarity(check_values(difference(y, d), name=f"{series.name} differenced {d} time(s)",
                                             min_samples=10)) for d in range(order[1] + 1)]
        model = fit_arima(y, order, measurement_error=measurement_error, rate=series.rate)
        return Identification(series, reports, model, criterion)
    d, reports = choose_d(y, max_d=max_d)
    model, table = select_order(y, d, max_p=max_p, max_q=max_q, criterion=criterion, rate=series.rate,
                                progress=progress)
    if measurement_error:
        model = fit_arima(y, model.order, measurement_error=True, rate=series.rate)
    log.info("identified ARIMA%s by %s", model.order, criterion.upper())
    return Identification(series, reports, model, criterion, table)
