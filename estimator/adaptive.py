r"""Adaptive Kalman filters: Sage–Husa with forgetting factor b, and ours with b corrected online.

Both estimate the measurement noise variance from the innovations and keep the process noise
:math:`Q` of the identified model fixed (:math:`Q` and :math:`R` are not reliably estimable
together; the noise means :math:`\hat q, \hat r` are taken as zero, since a constant bias is
absorbed by the model's level or mean).
"""

from __future__ import annotations

import math

from estimator.errors import ModelError
from estimator.kalman import KalmanFilter

__all__ = ["SageHusaNoise", "InnovationRatioNoise", "StrongTrackingNoise", "SageHusaFilter",
           "AdaptiveKalmanFilter", "FILTERS", "R_MIN_RELATIVE", "R_MAX_RELATIVE"]

#: Default floor of :math:`\hat R` relative to the initial :math:`R_0`.
R_MIN_RELATIVE = 1e-6
#: Default ceiling of :math:`\hat R` relative to the initial (identified) :math:`R_0`: a noise
#: standard deviation up to 10 times the identified one, PSINS' default ``Rmax = 100 R``.
R_MAX_RELATIVE = 100.0


def _check_b(name: str, value: float) -> float:
    value = float(value)
    if not 0.0 < value < 1.0:
        raise ModelError(f"{name} must be in (0, 1), got {value}")
    return value


class SageHusaNoise:
    r"""Sage–Husa estimate of the measurement noise variance with fading memory, clamped.

    .. math::

        N_k = 1 + b_k N_{k-1},\ N_{-1} = 0, \qquad d_k = 1/N_k

        \hat R_k = \min\!\left(R_{\max},\ \max\!\left(R_{\min},\ (1 - d_k)\hat R_{k-1}
                   + d_k\left(\varepsilon_k^2 - C P_k^- C^\top\right)\right)\right)

    With a constant :math:`b` this is :math:`d_k = (1-b)/(1-b^{k+1})`, the classic weight
    (equivalently :math:`d_{k+1} = d_k/(d_k+b)`, :math:`d_0 = 1`); :math:`N_k` is the
    effective number of samples averaged, so a :math:`b_k` that changes online keeps its meaning.

    **Guard.** The subtraction of :math:`CP^-C^\top` makes the raw estimate negative whenever the
    predicted state variance exceeds the squared innovation by more than
    :math:`\hat R_{k-1}(1-d_k)/d_k` — at start-up from a diffuse prior it always does — and an
    indefinite :math:`\hat R` makes :math:`S_k` and then :math:`P_k` indefinite: the known
    divergence. :math:`\hat R` is clamped to :math:`[R_{\min}, R_{\max}]` (PSINS ``shamn.m``),
    so :math:`S_k \ge R_{\min} > 0` and the updated variance
    :math:`CP_kC^\top = CP_k^-C^\top\,\hat R_k/S_k` stays positive. The ceiling bounds the other
    failure: innovations that grow because the *signal* left the model (a levelling manoeuvre)
    are read as noise, :math:`\hat R` grows, the gain falls and the estimate freezes; with
    :math:`R_{\max}` the gain cannot fall below :math:`CP^-C^\top/(CP^-C^\top + R_{\max})`.
    :attr:`floored` and :attr:`capped` count how often each bound acted.

    Parameters
    ----------
    r0 : float
        Initial :math:`\hat R` (replaced by the first sample, since :math:`d_0 = 1`).
    b : float
        Forgetting factor, :math:`0 < b < 1`; memory about :math:`1/(1-b)` samples.
    r_min : float, optional
        Floor :math:`R_{\min}`; default ``R_MIN_RELATIVE * r0``.
    r_max : float, optional
        Ceiling :math:`R_{\max} > R_{\min}`; default ``R_MAX_RELATIVE * r0`` (noise σ up to 10× the
        identified one).

    References
    ----------
    Sage, A. P. and Husa, G. W. (1969), Adaptive filtering with unknown prior statistics,
    *Proc. Joint Automatic Control Conf.*, 760–769. Yan, G., PSINS toolbox,
    function ``shamn.m`` (clamp of :math:`\hat R` to ``[Rmin, Rmax]``).
    """

    #: Sage–Husa does not fade the predicted covariance.
    fading = 1.0

    def __init__(self, r0: float, b: float = 0.97, r_min: float | None = None,
                 r_max: float | None = None) -> None:
        self.r = float(r0)
        self.b = _check_b("forgetting factor b", b)
        self.r_min = R_MIN_RELATIVE * self.r if r_min is None else float(r_min)
        if not self.r_min > 0:
            raise ModelError(f"r_min must be positive, got {r_min}")
        self.r_max = R_MAX_RELATIVE * self.r if r_max is None else float(r_max)
        if not self.r_max > self.r_min:
            raise ModelError(f"r_max ({self.r_max}) must exceed r_min ({self.r_min})")
        self.memory = 0.0
        self.floored = 0
        self.capped = 0

    def _average(self, innovation: float, hph: float, b: float) -> float:
        memory = 1.0 + b * self.memory
        d = 1.0 / memory
        r = (1.0 - d) * self.r + d * (innovation * innovation - hph)
        if r < self.r_min:
            r = self.r_min
            self.floored += 1
        elif r > self.r_max:
            r = self.r_max
            self.capped += 1
        self.r, self.b, self.memory = r, b, memory
        return r

    def update(self, innovation: float, apa: float, q: float = 0.0) -> tuple[float, float, float]:
        r"""Return ``(R̂_k, b, 1)`` from :math:`\varepsilon_k`, :math:`CAPA^\top C^\top` and :math:`CQC^\top`."""
        return self._average(innovation, apa + q, self.b), self.b, 1.0


class InnovationRatioNoise(SageHusaNoise):
    r"""Sage–Husa estimate whose forgetting factor is corrected online from the innovations.

    The normalised innovation squared :math:`\gamma_k = \varepsilon_k^2 / (CP_k^-C^\top +
    \hat R_{k-1})` has mean 1 when the filter's noise model is right. Its exponentially weighted
    mean :math:`\bar\gamma_k` is the consistency statistic of Bar-Shalom et al. (2001, §5.4);
    the mismatch :math:`m_k = \max(\bar\gamma_k, 1/\bar\gamma_k)` says by what factor the
    assumed innovation variance is off. Following Fortescue et al. (1981), who make the
    forgotten information proportional to the normalised prediction error, the memory is
    shortened in proportion to the mismatch once it is significant:

    .. math::

        \bar\gamma_k = \bar\gamma_{k-1} + \alpha(\gamma_k - \bar\gamma_{k-1}),\ \bar\gamma_{-1} = 1

        b_k = \begin{cases} b & m_k \le m^* \\
              \max\!\left(b_{\min},\ 1 - (1 - b)\,(m_k/m^*)^4\right) & m_k > m^* \end{cases}

    and :math:`b_k` enters :class:`SageHusaNoise`'s memory :math:`N_k = 1 + b_k N_{k-1}`.
    Under a consistent model :math:`\bar\gamma` is roughly :math:`\chi^2_\nu/\nu` with
    :math:`\nu \approx (2-\alpha)/\alpha` (19 for :math:`\alpha = 0.1`), so the default
    :math:`m^* = 2` is rarely exceeded and the steady state is Sage–Husa's with :math:`b`; after
    a change of the noise level :math:`m_k` grows within a few samples, :math:`b_k` drops and
    the memory shrinks from :math:`1/(1-b)` towards :math:`1/(1-b_{\min})` samples, and
    :math:`\hat R` reaches the new level several times faster. The fourth power makes the correction
    negligible just above the threshold (a chance excursion) and strong for a large mismatch.

    Parameters
    ----------
    r0, b, r_min, r_max
        As in :class:`SageHusaNoise`; ``b`` is the steady-state forgetting factor.
    b_min : float
        Lowest forgetting factor, :math:`0 < b_{\min} \le b`.
    threshold : float
        Mismatch :math:`m^* > 1` above which the memory is shortened.
    smoothing : float
        Weight :math:`\alpha \in (0, 1]` of the newest sample in the running means.

    References
    ----------
    Fortescue, T. R., Kershenbaum, L. S. and Ydstie, B. E. (1981), Implementation of
    self-tuning regulators with variable forgetting factors, *Automatica* 17(6), 831–835.
    Bar-Shalom, Y., Li, X. R. and Kirubarajan, T. (2001), *Estimation with Applications to
    Tracking and Navigation*, Wiley, §5.4.
    """

    def __init__(self, r0: float, b: float = 0.97, r_min: float | None = None, r_max: float | None = None, *,
                 b_min: float = 0.7, threshold: float = 2.0, smoothing: float = 0.1) -> None:
        super().__init__(r0, b, r_min, r_max)
        self.b_nominal = self.b
        self.b_min = _check_b("b_min", b_min)
        if self.b_min > self.b_nominal:
            raise ModelError(f"b_min ({b_min}) must not exceed b ({b})")
        if not threshold > 1.0:
            raise ModelError(f"threshold must be > 1, got {threshold}")
        if not 0.0 < smoothing <= 1.0:
            raise ModelError(f"smoothing must be in (0, 1], got {smoothing}")
        self.threshold = float(threshold)
        self.smoothing = float(smoothing)
        self.ratio = 1.0

    def _corrected(self, innovation: float, hph: float) -> tuple[float, float]:
        """Update :math:`\\bar\\gamma_k`, choose :math:`b_k`, update :math:`\\hat R_k`; return both."""
        g = self.ratio + self.smoothing * (innovation * innovation / (hph + self.r) - self.ratio)
        self.ratio = g
        m = g if g >= 1.0 else 1.0 / g
        b = self.b_nominal
        if m > self.threshold:
            b = max(self.b_min, 1.0 - (1.0 - b) * (m / self.threshold) ** 4)
        return self._average(innovation, hph, b), b

    def update(self, innovation: float, apa: float, q: float = 0.0) -> tuple[float, float, float]:
        r"""Return ``(R̂_k, b_k, 1)`` from :math:`\varepsilon_k`, :math:`CAPA^\top C^\top` and :math:`CQC^\top`."""
        r, b = self._corrected(innovation, apa + q)
        return r, b, 1.0


class StrongTrackingNoise(InnovationRatioNoise):
    r"""Our combined estimator: strong-tracking fading factor, R̂ paused while it acts, online b_k.

    Sage–Husa reads every excess of the innovations over their predicted variance as measurement
    noise. When the *signal* leaves the model instead — the frame levels from 5° while the model
    was identified on a level frame — :math:`\hat R` grows, the gain falls, the estimate freezes
    and a loop closed through the filter opens. The two causes are told apart by the
    orthogonality principle on which the strong tracking filter rests (Zhou & Frank 1996): with
    the right model the innovations are white, whatever the noise level; a model mismatch makes
    them correlated. Per sample, with :math:`M_k = CAP_{k-1}A^\top C^\top` and
    :math:`q = CQC^\top`:

    .. math::

        c_{0,k} = c_{0,k-1} + \alpha(\varepsilon_k^2 - c_{0,k-1}), \qquad
        c_{1,k} = c_{1,k-1} + \alpha(\varepsilon_k\varepsilon_{k-1} - c_{1,k-1})

        V_k = \frac{\rho V_{k-1} + \varepsilon_k^2}{1 + \rho},\ V_0 = \varepsilon_0^2, \qquad
        \tilde N_k = V_k - q - \beta\hat R_{k-1}

        \lambda_k = \begin{cases} \max(1,\ \tilde N_k/M_k) & c_{1,k} > \kappa\, c_{0,k} \\
                    1 & \text{otherwise} \end{cases}

        P_k^- = \lambda_k A P_{k-1} A^\top + Q

    :math:`c_{1}/c_{0}` is the running lag-1 autocorrelation of the innovations, about
    :math:`\mathcal N(0, \alpha/(2-\alpha))` (σ ≈ 0.23 for α = 0.1) when they are white,
    close to 1 when a drift dominates them (:math:`\tilde N_k` is Zhou's :math:`N_k`, renamed to
    keep :math:`N_k` for the Sage–Husa memory); the gate :math:`\kappa` (default 0.6, about 2.6σ)
    opens the fading factor only for correlated innovations. :math:`\lambda_k` is Zhou's
    suboptimal fading factor for a scalar measurement: it scales the propagated covariance
    so that the predicted innovation variance :math:`\lambda_k M_k + q + \beta\hat R` matches the
    observed :math:`V_k`, which raises the gain and makes the estimate follow the signal.

    While :math:`\lambda_k > 1`, the noise estimator is paused — :math:`\hat R_k = \hat R_{k-1}`,
    and neither :math:`N_k` (memory) nor :math:`\bar\gamma_k` moves — so motion is not mistaken
    for noise. Otherwise (:math:`\lambda_k = 1`) :math:`\hat R_k` and :math:`b_k` follow
    :class:`InnovationRatioNoise`: a change of the noise level (white innovations of a new
    variance) shortens the memory and :math:`\hat R` tracks it, as before. :math:`\hat R` stays
    clamped to :math:`[R_{\min}, R_{\max}]`.

    Why it behaves better than Sage–Husa: in a manoeuvre the mismatch goes to the state
    covariance (more gain, the estimate follows — the raw signal is the limit) instead of the
    noise variance (less gain, the estimate freezes); in steady state the gate is closed on
    about 98 % of samples and the filter is the Sage–Husa filter with online :math:`b_k`.

    Parameters
    ----------
    r0, b, r_min, r_max, b_min, threshold, smoothing
        As in :class:`InnovationRatioNoise`; ``smoothing`` is also the :math:`\alpha` of
        :math:`c_0, c_1`.
    rho : float
        Forgetting factor :math:`\rho \in (0, 1]` of :math:`V_k` (Zhou: 0.95).
    beta : float
        Softening factor :math:`\beta \ge 1` (Zhou's weakening factor).
    gate : float
        Lag-1 autocorrelation :math:`\kappa \in (0, 1)` above which the innovations count as
        correlated.

    References
    ----------
    Zhou, D. H. and Frank, P. M. (1996), Strong tracking filtering of nonlinear time-varying
    stochastic systems with coloured noise, *Int. J. Control* 65(2), 295–307.
    Zhou, D. H., Xi, Y. G. and Zhang, Z. J. (1991), A suboptimal multiple fading extended Kalman
    filter, *Acta Automatica Sinica* 17(6), 689–695. Xia, Q., Rao, M., Ying, Y. and Shen, X.
    (1994), Adaptive fading Kalman filter with an application, *Automatica* 30(8), 1333–1338.
    """

    def __init__(self, r0: float, b: float = 0.97, r_min: float | None = None, r_max: float | None = None, *,
                 b_min: float = 0.7, threshold: float = 2.0, smoothing: float = 0.1, rho: float = 0.95,
                 beta: float = 1.0, gate: float = 0.6) -> None:
        super().__init__(r0, b, r_min, r_max, b_min=b_min, threshold=threshold, smoothing=smoothing)
        if not 0.0 < rho <= 1.0:
            raise ModelError(f"rho must be in (0, 1], got {rho}")
        if not beta >= 1.0:
            raise ModelError(f"beta must be >= 1, got {beta}")
        if not 0.0 < gate < 1.0:
            raise ModelError(f"gate must be in (0, 1), got {gate}")
        self.rho, self.beta, self.gate = float(rho), float(beta), float(gate)
        self.c0 = self.c1 = 0.0
        self.v = math.nan
        self.previous = 0.0
        self.fading = 1.0
        self.faded = 0

    def update(self, innovation: float, apa: float, q: float = 0.0) -> tuple[float, float, float]:
        r"""Return ``(R̂_k, b_k, λ_k)`` from :math:`\varepsilon_k`, :math:`M_k = CAPA^\top C^\top` and :math:`CQC^\top`."""
        e2 = innovation * innovation
        a = self.smoothing
        self.c0 += a * (e2 - self.c0)
        self.c1 += a * (innovation * self.previous - self.c1)
        self.previous = innovation
        self.v = e2 if self.v != self.v else (self.rho * self.v + e2) / (1.0 + self.rho)
        lam = 1.0
        if self.c1 > self.gate * self.c0 and apa > 0.0:
            excess = self.v - q - self.beta * self.r
            if excess > apa:
                lam = excess / apa
        self.fading = lam
        if lam > 1.0:
            self.faded += 1
            return self.r, self.b, lam
        r, b = self._corrected(innovation, apa + q)
        return r, b, 1.0


class SageHusaFilter(KalmanFilter):
    r"""Kalman filter with the Sage–Husa measurement-noise estimate and a fixed forgetting factor.

    The filter of :class:`estimator.kalman.KalmanFilter` with :math:`R` replaced by
    :math:`\hat R_k` of :class:`SageHusaNoise` (clamped to :math:`[R_{\min}, R_{\max}]`),
    computed from :math:`\varepsilon_k` before the gain
    :math:`K_k = P_k^-C^\top/(CP_k^-C^\top + \hat R_k)`. The textbook baseline.

    Parameters
    ----------
    A, C, Q, R, x0, P0, offset
        As in :class:`~estimator.kalman.KalmanFilter`; ``R`` is the initial :math:`\hat R`.
    b : float
        Forgetting factor (0 < b < 1).
    r_min, r_max : float, optional
        Bounds of :math:`\hat R` (see :class:`SageHusaNoise`); defaults ``R_MIN_RELATIVE * R``
        and ``R_MAX_RELATIVE * R``.

    References
    ----------
    Sage and Husa (1969); the forgetting factor as in Bao and Wu (2008), cited by the paper.
    """

    name = "sage-husa"

    def __init__(self, A, C, Q, R, x0=None, P0=None, *, offset: float = 0.0, b: float = 0.97,
                 r_min: float | None = None, r_max: float | None = None) -> None:
        self._options = {"b": b, "r_min": r_min, "r_max": r_max}
        super().__init__(A, C, Q, R, x0, P0, offset=offset)

    def _make_noise(self, r: float):
        return SageHusaNoise(r, **self._options)

    @property
    def parameters(self) -> dict:
        return {**self._options, "r_min": self.noise.r_min, "r_max": self.noise.r_max}

    @property
    def floored(self) -> int:
        """How many updates the :math:`R_{\\min}` guard acted on."""
        return self.noise.floored

    @property
    def capped(self) -> int:
        """How many updates the :math:`R_{\\max}` bound acted on."""
        return self.noise.capped


class AdaptiveKalmanFilter(SageHusaFilter):
    r"""Our adaptive filter (``adaptive``): strong tracking on :math:`P^-`, Sage–Husa :math:`\hat R` with online :math:`b_k`.

    Per sample (scalar measurement; :class:`StrongTrackingNoise` has the details):

    .. math::

        P_k^- = \lambda_k A P_{k-1} A^\top + Q, \qquad
        \lambda_k = \max\!\left(1, \frac{V_k - CQC^\top - \beta\hat R_{k-1}}{CAP_{k-1}A^\top C^\top}\right)
        \ \text{if the innovations are correlated, else } 1

        \hat R_k = \begin{cases} \hat R_{k-1} & \lambda_k > 1 \\
        \operatorname{clamp}_{[R_{\min}, R_{\max}]}\left((1-d_k)\hat R_{k-1}
        + d_k(\varepsilon_k^2 - CP_k^-C^\top)\right),\ d_k = 1/N_k,\ N_k = 1 + b_k N_{k-1}
        & \lambda_k = 1 \end{cases}

    with :math:`b_k` lowered from :math:`b` towards :math:`b_{\min}` when the normalised innovation
    squared says the noise level changed (:class:`InnovationRatioNoise`). A manoeuvre (correlated
    innovations) raises the gain; a change of the noise level (white innovations) re-estimates
    :math:`\hat R` quickly; in steady state this is Sage–Husa.

    Parameters
    ----------
    A, C, Q, R, x0, P0, offset, b, r_min, r_max
        As in :class:`SageHusaFilter`; ``b`` is the steady-state forgetting factor.
    b_min, threshold, smoothing
        As in :class:`InnovationRatioNoise`.
    rho, beta, gate
        As in :class:`StrongTrackingNoise`.

    References
    ----------
    Sage and Husa (1969); Fortescue et al. (1981); Zhou and Frank (1996); Xia et al. (1994).
    """

    name = "adaptive"

    def __init__(self, A, C, Q, R, x0=None, P0=None, *, offset: float = 0.0, b: float = 0.97,
                 r_min: float | None = None, r_max: float | None = None, b_min: float = 0.7,
                 threshold: float = 2.0, smoothing: float = 0.1, rho: float = 0.95, beta: float = 1.0,
                 gate: float = 0.6) -> None:
        self._ratio_options = {"b_min": b_min, "threshold": threshold, "smoothing": smoothing,
                               "rho": rho, "beta": beta, "gate": gate}
        super().__init__(A, C, Q, R, x0, P0, offset=offset, b=b, r_min=r_min, r_max=r_max)

    def _make_noise(self, r: float):
        return StrongTrackingNoise(r, **self._options, **self._ratio_options)

    @property
    def parameters(self) -> dict:
        return {**super().parameters, **self._ratio_options}

    @property
    def faded(self) -> int:
        """How many updates had a fading factor :math:`\\lambda_k > 1`."""
        return self.noise.faded


#: Filters by CLI name.
FILTERS = {cls.name: cls for cls in (KalmanFilter, SageHusaFilter, AdaptiveKalmanFilter)}
