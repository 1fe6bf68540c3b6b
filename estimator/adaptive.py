r"""Adaptive Kalman filters: Sage–Husa with forgetting factor b, and ours with b corrected online.

Both estimate the measurement noise variance from the innovations and keep the process noise
:math:`Q` of the identified model fixed (:math:`Q` and :math:`R` are not reliably estimable
together; the noise means :math:`\hat q, \hat r` are taken as zero, since a constant bias is
absorbed by the model's level or mean).
"""

from __future__ import annotations

from estimator.errors import ModelError
from estimator.kalman import KalmanFilter

__all__ = ["SageHusaNoise", "InnovationRatioNoise", "SageHusaFilter", "AdaptiveKalmanFilter",
           "FILTERS", "R_MIN_RELATIVE"]

#: Default floor of :math:`\hat R` relative to the initial :math:`R_0`.
R_MIN_RELATIVE = 1e-6


def _check_b(name: str, value: float) -> float:
    value = float(value)
    if not 0.0 < value < 1.0:
        raise ModelError(f"{name} must be in (0, 1), got {value}")
    return value


class SageHusaNoise:
    r"""Sage–Husa estimate of the measurement noise variance with fading memory.

    .. math::

        N_k = 1 + b_k N_{k-1},\ N_{-1} = 0, \qquad d_k = 1/N_k

        \hat R_k = \max\!\left(R_{\min},\ (1 - d_k)\hat R_{k-1}
                   + d_k\left(\varepsilon_k^2 - C P_k^- C^\top\right)\right)

    With a constant :math:`b` this is :math:`d_k = (1-b)/(1-b^{k+1})`, the classic weight
    (equivalently :math:`d_{k+1} = d_k/(d_k+b)`, :math:`d_0 = 1`); :math:`N_k` is the
    effective number of samples averaged, so a :math:`b_k` that changes online keeps its meaning.

    **Guard.** The subtraction of :math:`CP^-C^\top` makes the raw estimate negative whenever the
    predicted state variance exceeds the squared innovation by more than
    :math:`\hat R_{k-1}(1-d_k)/d_k` — at start-up from a diffuse prior it always does — and an
    indefinite :math:`\hat R` makes :math:`S_k` and then :math:`P_k` indefinite: the known
    divergence. :math:`\hat R` is floored at :math:`R_{\min} > 0` (the clamp of PSINS
    ``shamn.m``), so :math:`S_k \ge R_{\min} > 0` and the updated variance
    :math:`CP_kC^\top = CP_k^-C^\top\,\hat R_k/S_k` stays positive. :attr:`floored` counts
    how often the floor acted.

    Parameters
    ----------
    r0 : float
        Initial :math:`\hat R` (replaced by the first sample, since :math:`d_0 = 1`).
    b : float
        Forgetting factor, :math:`0 < b < 1`; memory about :math:`1/(1-b)` samples.
    r_min : float, optional
        Floor :math:`R_{\min}`; default ``R_MIN_RELATIVE * r0``.

    References
    ----------
    Sage, A. P. and Husa, G. W. (1969), Adaptive filtering with unknown prior statistics,
    *Proc. Joint Automatic Control Conf.*, 760–769. Yan, G., PSINS toolbox,
    function ``shamn.m``.
    """

    def __init__(self, r0: float, b: float = 0.97, r_min: float | None = None) -> None:
        self.r = float(r0)
        self.b = _check_b("forgetting factor b", b)
        self.r_min = R_MIN_RELATIVE * self.r if r_min is None else float(r_min)
        if not self.r_min > 0:
            raise ModelError(f"r_min must be positive, got {r_min}")
        self.memory = 0.0
        self.floored = 0

    def _average(self, innovation: float, hph: float, b: float) -> tuple[float, float]:
        memory = 1.0 + b * self.memory
        d = 1.0 / memory
        r = (1.0 - d) * self.r + d * (innovation * innovation - hph)
        if r < self.r_min:
            r = self.r_min
            self.floored += 1
        self.r, self.b, self.memory = r, b, memory
        return r, b

    def update(self, innovation: float, hph: float) -> tuple[float, float]:
        """Return ``(R̂_k, b)`` from the innovation and :math:`CP^-C^\\top`."""
        return self._average(innovation, hph, self.b)


class InnovationRatioNoise(SageHusaNoise):
    r"""Sage–Husa estimate whose forgetting factor is corrected online from the innovations (ours).

    The normalised innovation squared :math:`\gamma_k = \varepsilon_k^2 / (CP_k^-C^\top +
    \hat R_{k-1})` has mean 1 when the filter's noise model is right. Its exponentially weighted
    mean :math:`\bar\gamma_k` is the consistency statistic of Bar-Shalom et al. (2001, §5.4);
    the mismatch :math:`m_k = \max(\bar\gamma_k, 1/\bar\gamma_k)` says by what factor the
    assumed innovation variance is off. Following Fortescue et al. (1981), who make the
    forgotten information proportional to the normalised prediction error, the memory is
    shortened in proportion to the mismatch once it is significant:

    .. math::

        \bar\gamma_k = \bar\gamma_{k-1} + \lambda(\gamma_k - \bar\gamma_{k-1}),\ \bar\gamma_{-1} = 1

        b_k = \begin{cases} b & m_k \le m^* \\
              \max\!\left(b_{\min},\ 1 - (1 - b)\,(m_k/m^*)^4\right) & m_k > m^* \end{cases}

    and :math:`b_k` enters :class:`SageHusaNoise`'s memory :math:`N_k = 1 + b_k N_{k-1}`.
    Under a consistent model :math:`\bar\gamma` is roughly :math:`\chi^2_\nu/\nu` with
    :math:`\nu \approx (2-\lambda)/\lambda` (19 for :math:`\lambda = 0.1`), so the default
    :math:`m^* = 2` is rarely exceeded and the steady state is Sage–Husa's with :math:`b`; after
    a change of the noise level :math:`m_k` grows within a few samples, :math:`b_k` drops and
    the memory shrinks from :math:`1/(1-b)` towards :math:`1/(1-b_{\min})` samples, and
    :math:`\hat R` reaches the new level several times faster. The fourth power makes the correction
    negligible just above the threshold (a chance excursion) and strong for a large mismatch.

    Parameters
    ----------
    r0, b, r_min
        As in :class:`SageHusaNoise`; ``b`` is the steady-state forgetting factor.
    b_min : float
        Lowest forgetting factor, :math:`0 < b_{\min} \le b`.
    threshold : float
        Mismatch :math:`m^* > 1` above which the memory is shortened.
    smoothing : float
        Weight :math:`\lambda \in (0, 1]` of the newest :math:`\gamma_k` in :math:`\bar\gamma_k`.

    References
    ----------
    Fortescue, T. R., Kershenbaum, L. S. and Ydstie, B. E. (1981), Implementation of
    self-tuning regulators with variable forgetting factors, *Automatica* 17(6), 831–835.
    Bar-Shalom, Y., Li, X. R. and Kirubarajan, T. (2001), *Estimation with Applications to
    Tracking and Navigation*, Wiley, §5.4.
    """

    def __init__(self, r0: float, b: float = 0.97, r_min: float | None = None, *, b_min: float = 0.7,
                 threshold: float = 2.0, smoothing: float = 0.1) -> None:
        super().__init__(r0, b, r_min)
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

    def update(self, innovation: float, hph: float) -> tuple[float, float]:
        """Return ``(R̂_k, b_k)`` from the innovation and :math:`CP^-C^\\top`."""
        g = self.ratio + self.smoothing * (innovation * innovation / (hph + self.r) - self.ratio)
        self.ratio = g
        m = g if g >= 1.0 else 1.0 / g
        b = self.b_nominal
        if m > self.threshold:
            b = max(self.b_min, 1.0 - (1.0 - b) * (m / self.threshold) ** 4)
        return self._average(innovation, hph, b)


class SageHusaFilter(KalmanFilter):
    r"""Kalman filter with the Sage–Husa measurement-noise estimate and a fixed forgetting factor.

    The filter of :class:`estimator.kalman.KalmanFilter` with :math:`R` replaced by
    :math:`\hat R_k` of :class:`SageHusaNoise`, computed from :math:`\varepsilon_k` before the
    gain :math:`K_k = P_k^-C^\top/(CP_k^-C^\top + \hat R_k)`.

    Parameters
    ----------
    A, C, Q, R, x0, P0, offset
        As in :class:`~estimator.kalman.KalmanFilter`; ``R`` is the initial :math:`\hat R`.
    b : float
        Forgetting factor (0 < b < 1).
    r_min : float, optional
        Floor of :math:`\hat R` (see :class:`SageHusaNoise`).

    References
    ----------
    Sage and Husa (1969); the forgetting factor as in Bao and Wu (2008), cited by the paper.
    """

    name = "sage-husa"

    def __init__(self, A, C, Q, R, x0=None, P0=None, *, offset: float = 0.0, b: float = 0.97,
                 r_min: float | None = None) -> None:
        self._options = {"b": b, "r_min": r_min}
        super().__init__(A, C, Q, R, x0, P0, offset=offset)

    def _make_noise(self, r: float):
        return SageHusaNoise(r, **self._options)

    @property
    def parameters(self) -> dict:
        return {**self._options, "r_min": self.noise.r_min}

    @property
    def floored(self) -> int:
        """How many updates the :math:`R_{\\min}` guard acted on."""
        return self.noise.floored


class AdaptiveKalmanFilter(SageHusaFilter):
    r"""Our adaptive filter: Sage–Husa with the forgetting factor corrected online (``adaptive``).

    :math:`\hat R_k` as in :class:`SageHusaFilter`, with :math:`b_k` from the innovation ratio
    of :class:`InnovationRatioNoise`.

    Parameters
    ----------
    A, C, Q, R, x0, P0, offset, b, r_min
        As in :class:`SageHusaFilter`; ``b`` is the steady-state forgetting factor.
    b_min, threshold, smoothing
        As in :class:`InnovationRatioNoise`.
    """

    name = "adaptive"

    def __init__(self, A, C, Q, R, x0=None, P0=None, *, offset: float = 0.0, b: float = 0.97,
                 r_min: float | None = None, b_min: float = 0.7, threshold: float = 2.0,
                 smoothing: float = 0.1) -> None:
        self._ratio_options = {"b_min": b_min, "threshold": threshold, "smoothing": smoothing}
        super().__init__(A, C, Q, R, x0, P0, offset=offset, b=b, r_min=r_min)

    def _make_noise(self, r: float):
        return InnovationRatioNoise(r, **self._options, **self._ratio_options)

    @property
    def parameters(self) -> dict:
        return {**super().parameters, **self._ratio_options}


#: Filters by CLI name.
FILTERS = {cls.name: cls for cls in (KalmanFilter, SageHusaFilter, AdaptiveKalmanFilter)}
