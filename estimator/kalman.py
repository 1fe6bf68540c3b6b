"""The Kalman filter with a scalar measurement: textbook ``predict``/``update`` and a fast ``filter``."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from estimator.errors import DataError, DivergenceError
from estimator.fastloop import kernel
from estimator.statespace import StateSpace, observer_form

__all__ = ["FixedNoise", "KalmanFilter", "FilterResult"]

log = logging.getLogger(__name__)


class FixedNoise:
    """Measurement noise of known, constant variance ``r`` (the standard Kalman filter)."""

    #: A fixed R has no forgetting factor; reported as NaN.
    b = math.nan
    #: No fading of the predicted covariance.
    fading = 1.0

    def __init__(self, r: float) -> None:
        self.r = float(r)

    def update(self, innovation: float, apa: float, q: float = 0.0) -> tuple[float, float, float]:
        """Return ``(R, b, λ)`` for this sample; here always ``(r, nan, 1)``.

        Parameters
        ----------
        innovation : float
            :math:`\\varepsilon_k`.
        apa : float
            :math:`CAP_{k-1}A^\\top C^\\top`, the propagated part of :math:`CP_k^-C^\\top`.
        q : float
            :math:`CQC^\\top`; :math:`CP_k^-C^\\top = \\lambda_k\\,` ``apa`` + ``q``.
        """
        return self.r, self.b, self.fading


@dataclass
class FilterResult:
    """Per-sample output of :meth:`KalmanFilter.filter`.

    Attributes
    ----------
    estimate : ndarray
        Filtered measurement :math:`C\\hat x_k + c`.
    variance : ndarray
        Its variance :math:`C P_k C^\\top`.
    innovation : ndarray
        :math:`\\varepsilon_k = z_k - C\\hat x_k^- - c`.
    r_hat : ndarray
        Measurement noise variance used at each sample.
    b : ndarray
        Forgetting factor :math:`b_k` (NaN for the standard filter).
    fading : ndarray
        Fading factor :math:`\\lambda_k \\ge 1` of the predicted covariance (1 unless strong tracking acts).
    state : ndarray, shape (N, n)
        Filtered state :math:`\\hat x_k`.
    filter : str
        Name of the filter that produced it.
    parameters : dict
        Its parameters, for provenance.
    rate : float or None
        Sample rate in Hz, for a time column.
    """

    estimate: np.ndarray
    variance: np.ndarray
    innovation: np.ndarray
    r_hat: np.ndarray
    b: np.ndarray
    fading: np.ndarray
    state: np.ndarray
    filter: str
    parameters: dict = field(default_factory=dict)
    rate: float | None = None

    def __len__(self) -> int:
        return int(self.estimate.size)

    def mse(self, truth) -> float:
        """Mean squared error of :attr:`estimate` against ``truth``."""
        truth = np.asarray(truth, dtype=float)
        if truth.shape != self.estimate.shape:
            raise DataError(f"truth has {truth.size} samples, the estimate {self.estimate.size}")
        return float(np.mean((self.estimate - truth) ** 2))

    def to_pandas(self) -> pd.DataFrame:
        """Columns ``estimate, variance, innovation, r_hat, b_k, lambda``; index time in s when the rate is known."""
        frame = pd.DataFrame({"estimate": self.estimate, "variance": self.variance,
                              "innovation": self.innovation, "r_hat": self.r_hat, "b_k": self.b,
                              "lambda": self.fading})
        if self.rate:
            frame.index = pd.Index(np.arange(len(self)) / self.rate, name="time")
        return frame

    def to_csv(self, path) -> Path:
        """Write :meth:`to_pandas` to ``path`` (CSV, or Parquet for ``.parquet``)."""
        path = Path(path)
        frame = self.to_pandas()
        if path.suffix.lower() in (".parquet", ".pq"):
            frame.to_parquet(path)
        else:
            frame.to_csv(path, index=self.rate is not None)
        return path


class KalmanFilter:
    r"""Kalman filter for :math:`x_k = A x_{k-1} + w_k`, :math:`z_k = C x_k + c + v_k` (scalar :math:`z`).

    .. math::

        \hat x_k^- = A \hat x_{k-1}, \qquad P_k^- = A P_{k-1} A^\top + Q

        \varepsilon_k = z_k - C\hat x_k^- - c, \qquad S_k = C P_k^- C^\top + R, \qquad
        K_k = P_k^- C^\top / S_k

        \hat x_k = \hat x_k^- + K_k \varepsilon_k, \qquad P_k = P_k^- - K_k S_k K_k^\top

    Subclasses replace the constant :math:`R` by an estimate :math:`\hat R_k` through the
    measurement-noise object :attr:`noise` (see :mod:`estimator.adaptive`).

    Parameters
    ----------
    A, C, Q, R, x0, P0
        The model, as in :class:`estimator.statespace.StateSpace`.
    offset : float
        Measurement offset :math:`c`.

    References
    ----------
    Kalman, R. E. (1960), A new approach to linear filtering and prediction problems,
    *J. Basic Eng.* 82(1), 35–45. Simon, D. (2006), *Optimal State Estimation*, Wiley, §5.1.
    """

    name = "kf"

    def __init__(self, A, C, Q, R, x0=None, P0=None, *, offset: float = 0.0) -> None:
        self.model = StateSpace(A, C, Q, R, x0, P0, offset=offset)
        self.x = self.model.x0.copy()
        self.P = self.model.P0.copy()
        self.innovation = math.nan
        self.samples = 0
        self.noise = self._make_noise(self.model.R)
        self._observer = None
        self._apa = None

    @classmethod
    def from_model(cls, model: StateSpace, **options) -> KalmanFilter:
        """Build the filter from a :class:`StateSpace`; ``options`` go to the constructor."""
        return cls(model.A, model.C, model.Q, model.R, model.x0, model.P0, offset=model.offset, **options)

    def _make_noise(self, r: float):
        return FixedNoise(r)

    @property
    def parameters(self) -> dict:
        """The filter's tuning parameters (none for the standard filter)."""
        return {}

    @property
    def R(self) -> float:
        """Measurement noise variance used at the last update."""
        return self.noise.r

    @property
    def b(self) -> float:
        """Forgetting factor used at the last update (NaN when R is fixed)."""
        return self.noise.b

    @property
    def fading(self) -> float:
        """Fading factor :math:`\\lambda_k` used at the last update (1 unless strong tracking acted)."""
        return self.noise.fading

    @property
    def estimate(self) -> float:
        """Current filtered measurement :math:`C\\hat x + c`."""
        return float(self.model.C @ self.x) + self.model.offset

    @property
    def variance(self) -> float:
        """Variance :math:`C P C^\\top` of :attr:`estimate`."""
        C = self.model.C
        return float(C @ self.P @ C)

    def predict(self) -> np.ndarray:
        """Time update: :math:`\\hat x^- = A\\hat x`, :math:`P^- = APA^\\top + Q`. Returns :math:`\\hat x^-`.

        A filter with strong tracking may replace :math:`P^-` by :math:`\\lambda_k APA^\\top + Q`
        in :meth:`update`, once the innovation is known.
        """
        A = self.model.A
        self.x = A @ self.x
        self._apa = A @ self.P @ A.T
        self.P = self._apa + self.model.Q
        return self.x

    def update(self, z: float) -> np.ndarray:
        """Measurement update with the scalar ``z``. Returns :math:`\\hat x`."""
        z = float(z)
        if not math.isfinite(z):
            raise DataError(f"{self.name}: measurement {z} at sample {self.samples} is not finite")
        C = self.model.C
        e = z - self.model.offset - float(C @ self.x)
        if self._apa is None:  # update without predict: all of P counts as propagated
            apa, Q = self.P, np.zeros_like(self.P)
        else:
            apa, Q = self._apa, self.model.Q
        self._apa = None
        r, _, lam = self.noise.update(e, float(C @ apa @ C), float(C @ Q @ C))
        if lam != 1.0:
            self.P = lam * apa + Q
        PCt = self.P @ C
        hph = float(C @ PCt)
        s = hph + r
        if not s > 0:
            raise DivergenceError(f"{self.name}: innovation variance {s} <= 0 at sample {self.samples}")
        K = PCt / s
        self.x = self.x + K * e
        P = self.P - np.outer(K, PCt)
        self.P = 0.5 * (P + P.T)
        self.innovation = e
        self.samples += 1
        return self.x

    def step(self, z: float) -> float:
        """``predict()`` then ``update(z)``; returns :attr:`estimate`."""
        self.predict()
        self.update(z)
        return self.estimate

    def filter(self, zs, *, rate: float | None = None) -> FilterResult:
        """Run :meth:`step` over a whole series, fast; the filter keeps its final state.

        The loop runs on Python floats in observer coordinates (:mod:`estimator.fastloop`), a
        change of basis under which the filter is exact; a model too poorly observable for
        that transform falls back to calling :meth:`predict` and :meth:`update`.

        Raises
        ------
        DataError
            If ``zs`` is not 1-D or has a NaN or infinite value (the index is given).
        DivergenceError
            If the state or covariance stops being finite.
        """
        zs = np.asarray(zs, dtype=float)
        if zs.ndim != 1:
            raise DataError(f"{self.name}: measurements must be 1-D, got shape {zs.shape}")
        bad = np.flatnonzero(~np.isfinite(zs))
        if bad.size:
            raise DataError(f"{self.name}: {bad.size} NaN or infinite measurement(s), first at sample {bad[0]}")
        if self._observer is None:
            self._observer = observer_form(self.model.A, self.model.C)
        a, M, M_inv = self._observer
        if a is None:
            log.warning("%s: model too poorly observable for the fast loop; using predict/update", self.name)
            result = self._filter_steps(zs)
        else:
            result = self._filter_fast(zs, a, M, M_inv)
        result.rate = rate
        bad = np.flatnonzero(~(np.isfinite(result.estimate) & np.isfinite(result.variance)))
        if bad.size or not np.all(np.isfinite(self.P)):
            raise DivergenceError(f"{self.name}: estimate stopped being finite at sample {bad[0] if bad.size else len(zs)}")
        return result

    def _result(self, est, var, innov, rhat, bk, lam, state) -> FilterResult:
        return FilterResult(np.asarray(est, dtype=float) + self.model.offset, np.asarray(var, dtype=float),
                            np.asarray(innov, dtype=float), np.asarray(rhat, dtype=float),
                            np.asarray(bk, dtype=float), np.asarray(lam, dtype=float), state, self.name,
                            self.parameters)

    def _filter_steps(self, zs: np.ndarray) -> FilterResult:
        N, n = zs.size, self.model.n
        est, var, innov, rhat, bk, lam = (np.empty(N) for _ in range(6))
        state = np.empty((N, n))
        for k, z in enumerate(zs):
            self.predict()
            self.update(z)
            est[k], var[k], innov[k] = self.estimate - self.model.offset, self.variance, self.innovation
            rhat[k], bk[k], lam[k], state[k] = self.R, self.b, self.fading, self.x
        return self._result(est, var, innov, rhat, bk, lam, state)

    def _filter_fast(self, zs, a, M, M_inv) -> FilterResult:
        N, n = zs.size, self.model.n
        iu = np.triu_indices(n)
        x = (M @ self.x).tolist()
        P = (M @ self.P @ M.T)[iu].tolist()
        q = (M @ self.model.Q @ M.T)[iu].tolist()
        est, var, innov, rhat, bk, lam = ([0.0] * N for _ in range(6))
        states = [[0.0] * N for _ in range(n)]
        z_centred = (zs - self.model.offset).tolist()
        try:
            x, P = kernel(n)(z_centred, a.tolist(), q, x, P, self.noise.update,
                             est, var, innov, rhat, bk, lam, states)
        except (ZeroDivisionError, OverflowError) as exc:
            raise DivergenceError(f"{self.name}: {exc} in the filter loop") from None
        P_full = np.zeros((n, n))
        P_full[iu] = P
        P_full = P_full + np.triu(P_full, 1).T
        self.x = M_inv @ np.asarray(x)
        self.P = M_inv @ P_full @ M_inv.T
        self.innovation = innov[-1] if N else self.innovation
        self.samples += N
        state = np.asarray(states).T @ M_inv.T if N else np.empty((0, n))
        return self._result(est, var, innov, rhat, bk, lam, state)
