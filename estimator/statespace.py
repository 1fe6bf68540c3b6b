r"""Linear state-space models with a scalar measurement, and the ARIMA model in that form.

.. math::

    x_k = A x_{k-1} + w_k,\quad w_k \sim N(0, Q); \qquad
    z_k = C x_k + c + v_k,\quad v_k \sim N(0, R)

with :math:`c` a constant measurement offset (the mean of a stationary ARMA model).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_discrete_lyapunov

from estimator.errors import ModelError

__all__ = ["StateSpace", "arima_state_space", "observer_form"]

#: Prior variance of the integrated (non-stationary) states, relative to the model's variance
#: scale: an approximate diffuse initialisation (Harvey 1989, §3.3.4).
DIFFUSE_SCALE = 1e6


def _psd(name: str, m: np.ndarray) -> None:
    if not np.allclose(m, m.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(m).max()))):
        raise ModelError(f"{name} must be symmetric")
    if m.size and float(np.linalg.eigvalsh(m).min()) < -1e-9 * max(1.0, float(np.abs(m).max())):
        raise ModelError(f"{name} must be positive semi-definite")


@dataclass(frozen=True)
class StateSpace:
    """A discrete-time model :math:`(A, C, Q, R)` with initial state ``x0`` and covariance ``P0``.

    Attributes
    ----------
    A : ndarray, shape (n, n)
        State transition matrix.
    C : ndarray, shape (n,)
        Measurement row (the measurement is scalar).
    Q : ndarray, shape (n, n)
        Process noise covariance.
    R : float
        Measurement noise variance, > 0.
    x0, P0 : ndarray
        Initial state estimate and its covariance; default zero and the identity.
    offset : float
        Constant added to :math:`C x` in the measurement equation.
    dt : float or None
        Sample period in seconds, if known (blocks use it to decide when to sample).
    """

    A: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    R: float
    x0: np.ndarray = field(default=None)
    P0: np.ndarray = field(default=None)
    offset: float = 0.0
    dt: float | None = None

    def __post_init__(self) -> None:
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        n = A.shape[0]
        if A.shape != (n, n):
            raise ModelError(f"A must be square, got shape {A.shape}")
        C = np.asarray(self.C, dtype=float).reshape(-1)
        if C.shape != (n,):
            raise ModelError(f"C must have {n} elements (one scalar measurement), got shape {np.shape(self.C)}")
        Q = np.atleast_2d(np.asarray(self.Q, dtype=float))
        if Q.shape != (n, n):
            raise ModelError(f"Q must be {n}x{n}, got shape {Q.shape}")
        x0 = np.zeros(n) if self.x0 is None else np.asarray(self.x0, dtype=float).reshape(-1)
        if x0.shape != (n,):
            raise ModelError(f"x0 must have {n} elements, got shape {np.shape(self.x0)}")
        P0 = np.eye(n) if self.P0 is None else np.atleast_2d(np.asarray(self.P0, dtype=float))
        if P0.shape != (n, n):
            raise ModelError(f"P0 must be {n}x{n}, got shape {P0.shape}")
        for name, m in (("A", A), ("C", C), ("Q", Q), ("x0", x0), ("P0", P0)):
            if not np.all(np.isfinite(m)):
                raise ModelError(f"{name} contains NaN or infinite values")
        _psd("Q", Q)
        _psd("P0", P0)
        R = float(self.R)
        if not (np.isfinite(R) and R > 0):
            raise ModelError(f"measurement noise variance R must be positive and finite, got {self.R}")
        if self.dt is not None and not self.dt > 0:
            raise ModelError(f"sample period dt must be positive, got {self.dt}")
        for name, value in (("A", A), ("C", C), ("Q", Q), ("R", R), ("x0", x0), ("P0", P0)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "offset", float(self.offset))

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]


def arima_state_space(ar, ma, sigma2: float, *, d: int = 0, r: float, mean: float = 0.0,
                      dt: float | None = None) -> StateSpace:
    r"""ARIMA(p, d, q) plus white measurement noise as a :class:`StateSpace` in Harvey's form.

    The integrated AR polynomial :math:`\phi^*(L) = \phi(L)(1 - L)^d` is expanded, so the
    measured series itself is the first state and one companion form covers every ``d``:

    .. math::

        \phi^*(L) = 1 - \sum_{i=1}^{p+d} \phi^*_i L^i, \qquad r = \max(p + d, q + 1)

        A = \begin{bmatrix} \phi^*_1 & 1 & & \\ \vdots & & \ddots & \\
            \phi^*_{r-1} & & & 1 \\ \phi^*_r & 0 & \cdots & 0 \end{bmatrix}, \quad
        G = \begin{bmatrix} 1 \\ \theta_1 \\ \vdots \\ \theta_{r-1} \end{bmatrix}, \quad
        Q = \sigma_a^2 G G^\top, \quad C = [1, 0, \dots, 0], \quad R = r

    The stationary case (``d = 0``) starts from the stationary covariance
    :math:`P_0 = A P_0 A^\top + Q`; an integrated model starts from an approximate diffuse prior
    :math:`P_0 = \kappa I` with :math:`\kappa` = ``DIFFUSE_SCALE`` times the model's variance
    scale. For ``d = 0`` this is exactly statsmodels' SARIMAX form; for ``d > 0`` statsmodels
    instead augments the state with the level, an equivalent model (the same likelihood and
    predictions once the diffuse prior is forgotten).

    Parameters
    ----------
    ar, ma : sequence of float
        :math:`\phi_1..\phi_p` and :math:`\theta_1..\theta_q` in
        :math:`\phi(L)\nabla^d y_k = \theta(L) a_k`, statsmodels' sign convention.
    sigma2 : float
        Innovation variance :math:`\sigma_a^2`.
    d : int
        Differencing order.
    r : float
        Measurement noise variance :math:`R`.
    mean : float
        Mean of the stationary series (``d = 0`` only), the measurement offset.
    dt : float, optional
        Sample period in seconds.

    References
    ----------
    Harvey, A. C. (1989), *Forecasting, Structural Time Series Models and the Kalman Filter*,
    Cambridge University Press, §3.4. Durbin, J. and Koopman, S. J. (2012), *Time Series
    Analysis by State Space Methods*, 2nd ed., §3.4.
    """
    if d < 0:
        raise ModelError(f"differencing order d must be >= 0, got {d}")
    if d and mean:
        raise ModelError("an integrated model (d > 0) has no mean; pass mean=0")
    if not sigma2 > 0:
        raise ModelError(f"innovation variance sigma2 must be positive, got {sigma2}")
    phi = np.asarray(ar, dtype=float).reshape(-1)
    theta = np.asarray(ma, dtype=float).reshape(-1)
    phi_star = np.r_[1.0, -phi]  # lag polynomial, lowest power first
    for _ in range(d):
        phi_star = np.convolve(phi_star, [1.0, -1.0])
    phi_star = -phi_star[1:]
    n = max(phi_star.size, theta.size + 1)
    A = np.zeros((n, n))
    A[: phi_star.size, 0] = phi_star
    A[np.arange(n - 1), np.arange(1, n)] = 1.0
    G = np.zeros(n)
    G[0] = 1.0
    G[1 : theta.size + 1] = theta
    Q = sigma2 * np.outer(G, G)
    C = np.zeros(n)
    C[0] = 1.0
    if d == 0:
        if np.any(np.abs(np.linalg.eigvals(A)) >= 1.0):
            raise ModelError(f"AR coefficients {phi.tolist()} are not stationary; difference the series (d > 0)")
        P0 = solve_discrete_lyapunov(A, Q)
    else:
        P0 = DIFFUSE_SCALE * (sigma2 + r) * np.eye(n)
    return StateSpace(A, C, Q, r, np.zeros(n), P0, offset=mean, dt=dt)


def observer_form(A: np.ndarray, C: np.ndarray, *, max_cond: float = 1e10):
    r"""Similarity transform of an observable single-output pair into observer (Harvey) form.

    Finds :math:`M` with :math:`M A M^{-1} = A'` (first column :math:`a`, ones on the
    superdiagonal, zeros elsewhere) and :math:`C M^{-1} = [1, 0, \dots]`. With the
    observability matrices :math:`\mathcal O = [C; CA; \dots; CA^{n-1}]` and
    :math:`\mathcal O'` of the target pair, :math:`M = \mathcal O'^{-1}\mathcal O`; the
    coefficients come from Cayley–Hamilton, :math:`C A^n = \sum_i a_i\, C A^{n-i}`.
    A Kalman filter is invariant under such a change of coordinates: estimates map back by
    :math:`x = M^{-1} x'`, covariances by :math:`P = M^{-1} P' M^{-\top}`.

    Returns
    -------
    a : ndarray or None
        First column of :math:`A'`; ``None`` when :math:`\mathcal O` has a condition number
        above ``max_cond`` (not observable enough for the transform to be accurate).
    M, M_inv : ndarray or None
        The transform and its inverse (identity when the pair is already in that form).

    References
    ----------
    Kailath, T. (1980), *Linear Systems*, Prentice-Hall, §2.3.
    """
    n = A.shape[0]
    shift = np.eye(n, k=1)
    e1 = np.eye(n)[0]
    if np.array_equal(A[:, 1:], shift[:, 1:]) and np.array_equal(C, e1):
        return A[:, 0].copy(), np.eye(n), np.eye(n)
    rows = [C]
    for _ in range(n):
        rows.append(rows[-1] @ A)
    obs = np.array(rows[:n])
    if np.linalg.cond(obs) > max_cond:
        return None, None, None
    # C A^n = sum_i alpha_i C A^(n-i): solve for alpha (row n of the sequence on rows n-1..0).
    alpha = np.linalg.solve(obs[::-1].T, rows[n])
    target_rows = [e1]
    Ap = shift.copy()
    Ap[:, 0] = alpha
    for _ in range(n - 1):
        target_rows.append(target_rows[-1] @ Ap)
    obs_t = np.array(target_rows)
    M = np.linalg.solve(obs_t, obs)
    return alpha, M, np.linalg.inv(M)
