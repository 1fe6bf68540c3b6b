"""Deterministic trials of the adaptive filters: the figures the tests bound and the docs print.

Three trials on synthetic data with fixed seeds, each returning its measured figures as a
JSON-serializable dict, so that ``tests/estimator`` asserts bounds on exactly the numbers that
``python -m bench estimator`` writes into ``docs/estimator.md`` (one computation, no copy):

- :func:`tracking_trial`: the measurement noise variance steps from :data:`R1` to :data:`R2`;
  how fast R̂ follows, and steady-state agreement of ours with Sage–Husa
  (``tests/estimator/test_estimator_adaptation.py``).
- :func:`outlier_trial`: 10⁶ samples with switching noise and 100σ spikes; no divergence
  (same test file).
- :func:`transient_trial`: a levelling transient, a model mismatch where Sage–Husa's R̂ inflates
  and freezes the estimate (``tests/estimator/test_estimator_tracking.py``).

The trials are deterministic (seeded generators), so one run of each gives the figures.
"""

from __future__ import annotations

import numpy as np
from statsmodels.tsa.arima_process import arma_generate_sample

from estimator.adaptive import AdaptiveKalmanFilter, SageHusaFilter
from estimator.identify import fit_arima
from estimator.kalman import KalmanFilter
from estimator.statespace import arima_state_space

__all__ = ["AR", "MA", "SIGMA2", "R1", "R2", "B", "STEP_SAMPLES", "STEP_AT", "STEP_SEEDS", "STEADY",
           "AFTER_STEP", "LATE", "SETTLED", "LONG_SAMPLES", "LONG_SEED", "LONG_SWITCH", "LONG_SPIKES",
           "LONG_SPIKE_SIGMAS", "LEVEL_AR", "LEVEL_MA", "LEVEL_ORDER", "LEVEL_SIGMA2", "LEVEL_R", "LEVEL_RATE",
           "LEVEL_T0", "LEVEL_TAU", "LEVEL_SAMPLES", "LEVEL_HEIGHT", "LEVEL_SEEDS", "LEVEL_STATIC_SAMPLES",
           "LEVEL_TRANSIENT_S", "LEVEL_STEADY_AFTER_S", "integrated_arma", "analytic_settling",
           "tracking_trial", "outlier_trial", "transient_trial"]

# --- Tracking and outlier trials: ARIMA(3,1,1) signal, model known to the filters -----------------

#: The ARMA(3,1) of the first difference: the roots of 1 - 0.6L + 0.4L^2 - 0.3L^3 have modulus
#: ~1.5 (stationary), theta = 0.5 (invertible). statsmodels' sign convention.
AR = (0.6, -0.4, 0.3)
MA = (0.5,)
#: Innovation variance of the ARMA.
SIGMA2 = 1e-4
#: Measurement noise variance before and after the step (and the two levels of the outlier trial).
R1, R2 = 1e-2, 1e-1
#: Sage–Husa's forgetting factor (and ours in steady state).
B = 0.97
#: Samples per run, the sample where R steps, and the ensemble: single-run crossing times vary by
#: +-10 samples, so the comparison is of ensemble means, not of one realisation's luck.
STEP_SAMPLES, STEP_AT, STEP_SEEDS = 6000, 3000, range(30)
#: Steady window before the step (after the start-up from the diffuse prior has died out).
STEADY = slice(1000, STEP_AT)
#: Samples after the step over which the state MSE "just after the step" is taken.
AFTER_STEP = 100
#: R̂ is "settled at the new level" from this many samples after the step on.
LATE = 1000
#: Fraction of R2 the ensemble-mean R̂ must reach to count as having tracked the step.
SETTLED = 0.8

#: Outlier trial: samples, seed, noise level switching between R1 and R2 every LONG_SWITCH samples,
#: LONG_SPIKES spikes of +-LONG_SPIKE_SIGMAS * sqrt(R2).
LONG_SAMPLES, LONG_SEED, LONG_SWITCH = 1_000_000, 123, 100_000
LONG_SPIKES, LONG_SPIKE_SIGMAS = 1000, 100.0

# --- Levelling transient trial ---------------------------------------------------------------------

#: The accelerometer's ARIMA(3,1,1) error and white noise identified on the levelling study's static
#: record (quick run, seed 2024); degrees and deg^2.
LEVEL_AR, LEVEL_MA, LEVEL_SIGMA2, LEVEL_R = (-0.88, -0.467, -0.122), (-0.478,), 0.0044, 0.0052
#: Order of the error model, and of the filter model fitted on the static record.
LEVEL_ORDER = (3, 1, 1)
#: Sample rate (Hz), start of the transient (s), its time constant (s: 98 % done after ~1.2 s), samples.
LEVEL_RATE, LEVEL_T0, LEVEL_TAU, LEVEL_SAMPLES = 50.0, 20.0, 0.3, 3000
#: Level held before the transient (degrees); the half-way mark is half of it.
LEVEL_HEIGHT = 5.0
#: Seeds of the ensemble (generators seeded 10 + seed; the static record uses seed 0).
LEVEL_SEEDS = range(5)
#: Samples of the separate static record the filter model is fitted on, as in the study.
LEVEL_STATIC_SAMPLES = 6000
#: Error windows: the first LEVEL_TRANSIENT_S seconds of the transient, and steady from
#: LEVEL_STEADY_AFTER_S seconds after its start.
LEVEL_TRANSIENT_S, LEVEL_STEADY_AFTER_S = 2.0, 5.0


def integrated_arma(n: int, rng: np.random.Generator, ar=AR, ma=MA, sigma2: float = SIGMA2) -> np.ndarray:
    """``n`` samples of an ARIMA(p, 1, q): the cumulative sum of statsmodels' ARMA sample.

    Parameters
    ----------
    n : int
        Number of samples.
    rng : numpy.random.Generator
        Source of the innovations (advanced by ``n`` draws plus statsmodels' burn-in, none by default).
    ar, ma : sequence of float
        ARMA coefficients of the first difference, statsmodels' sign convention.
    sigma2 : float
        Innovation variance.

    Returns
    -------
    ndarray
        The integrated series.
    """
    w = arma_generate_sample(np.r_[1.0, -np.asarray(ar)], np.r_[1.0, ma], n, scale=np.sqrt(sigma2),
                             distrvs=rng.standard_normal)
    return np.cumsum(w)


def analytic_settling(b: float = B, r1: float = R1, r2: float = R2, fraction: float = SETTLED) -> float:
    """Samples for Sage–Husa with saturated memory to reach ``fraction`` of ``r2`` after a step from ``r1``.

    With d = 1 - b and CP⁻Cᵀ ignored, E[R̂_k] = r2 - (r2 - r1) b^k, which reaches ``fraction * r2``
    after ln((1 - fraction) r2 / (r2 - r1)) / ln b samples: the reference for the tracking trial.
    """
    return float(np.log((1.0 - fraction) * r2 / (r2 - r1)) / np.log(b))


def _settling(r_hat: np.ndarray) -> int:
    """Samples after the step until the ensemble-mean R̂ first reaches SETTLED of R2."""
    mean = r_hat.mean(axis=0)[STEP_AT:]
    return int(np.argmax(mean >= SETTLED * R2))


def tracking_trial() -> dict:
    """Step of the measurement noise variance from R1 to R2: Sage–Husa vs ours over STEP_SEEDS.

    The signal is :func:`integrated_arma` (AR, MA, SIGMA2); the noise variance steps from R1 to R2
    at sample STEP_AT. Both filters know the signal model, start from R1 and use b = B with their
    other defaults.

    Returns
    -------
    dict
        ``analytic_settling`` (samples, :func:`analytic_settling`), ``parameters`` (per filter, as
        the filter reports them) and, per filter name: ``settling`` (samples after the step until
        the ensemble-mean R̂ reaches SETTLED·R2), ``r_steady_mean`` and ``r_steady_spread`` (mean and
        standard deviation of R̂/R1 over STEADY, all seeds), ``mse_steady`` (state MSE over STEADY),
        ``mse_after_step`` (over the AFTER_STEP samples from the step), ``r_late_mean`` (mean R̂/R2
        from LATE samples after the step); for ``adaptive`` also ``b_steady_fraction`` (share of
        STEADY samples with b_k = B).
    """
    model = arima_state_space(AR, MA, SIGMA2, d=1, r=R1)
    filters = (SageHusaFilter, AdaptiveKalmanFilter)
    runs = {cls.name: {"r": [], "err": [], "b": []} for cls in filters}
    parameters = {}
    for seed in STEP_SEEDS:
        # the noise is drawn after the signal from the same generator, as it always was
        rng = np.random.default_rng(seed)
        y = integrated_arma(STEP_SAMPLES, rng)
        sd = np.where(np.arange(STEP_SAMPLES) < STEP_AT, np.sqrt(R1), np.sqrt(R2))
        z = y + sd * rng.standard_normal(STEP_SAMPLES)
        for cls in filters:
            f = cls.from_model(model, b=B)
            res = f.filter(z)
            parameters[cls.name] = f.parameters
            runs[cls.name]["r"].append(res.r_hat)
            runs[cls.name]["err"].append((res.estimate - y) ** 2)
            runs[cls.name]["b"].append(res.b)
    out = {"analytic_settling": analytic_settling(), "parameters": parameters}
    after = slice(STEP_AT, STEP_AT + AFTER_STEP)
    for name, d in runs.items():
        r, err, b = (np.array(v) for v in (d["r"], d["err"], d["b"]))
        out[name] = {"settling": _settling(r),
                     "r_steady_mean": float(r[:, STEADY].mean() / R1),
                     "r_steady_spread": float(r[:, STEADY].std() / R1),
                     "mse_steady": float(err[:, STEADY].mean()),
                     "mse_after_step": float(err[:, after].mean()),
                     "r_late_mean": float((r[:, STEP_AT + LATE:] / R2).mean())}
        if name == AdaptiveKalmanFilter.name:  # Sage-Husa's b_k is B by construction
            out[name]["b_steady_fraction"] = float(np.mean(b[:, STEADY] == B))
    return out


def outlier_trial() -> dict:
    """10⁶ samples with the noise level switching 10× and 100σ spikes: does any filter diverge?

    The signal is :func:`integrated_arma` (seed LONG_SEED); the noise variance alternates between
    R1 and R2 every LONG_SWITCH samples; LONG_SPIKES samples get ±LONG_SPIKE_SIGMAS·sqrt(R2) added.
    kf, sage-husa and ours run with their defaults (R_max = R_MAX_RELATIVE·R1), then sage-husa and
    ours again with R_max = ∞ (the behaviour before the ceiling). Errors are against the signal, on
    the samples without a spike.

    Returns
    -------
    dict
        ``raw_mse`` (of the measurement), ``parameters`` (per filter, default run) and, per filter
        name: ``mse``, ``halves`` (MSE of the first and second half), ``finite`` (every estimate
        finite), ``min_variance``, ``min_r_hat``, ``min_eig_p`` (smallest eigenvalue of the final P),
        ``capped`` (updates at R_max; not for kf); ``unbounded``: per adaptive filter, ``mse``
        with R_max = ∞.
    """
    n = LONG_SAMPLES
    rng = np.random.default_rng(LONG_SEED)
    y = integrated_arma(n, rng)
    r_true = np.where((np.arange(n) // LONG_SWITCH) % 2, R2, R1)
    z = y + np.sqrt(r_true) * rng.standard_normal(n)
    spikes = rng.choice(n, size=LONG_SPIKES, replace=False)
    z[spikes] += rng.choice([-1.0, 1.0], size=LONG_SPIKES) * LONG_SPIKE_SIGMAS * np.sqrt(R2)
    clean = np.ones(n, bool)
    clean[spikes] = False
    model = arima_state_space(AR, MA, SIGMA2, d=1, r=R1)
    out = {"raw_mse": float(np.mean((z[clean] - y[clean]) ** 2)), "parameters": {}, "unbounded": {}}
    for cls in (KalmanFilter, SageHusaFilter, AdaptiveKalmanFilter):
        f = cls.from_model(model)
        res = f.filter(z)
        err = (res.estimate - y)[clean] ** 2
        # the halves differ only by their share of high-noise segments: a growing error would show
        half = err.size // 2
        out[cls.name] = {"mse": float(err.mean()), "halves": [float(err[:half].mean()), float(err[half:].mean())],
                         "finite": bool(np.all(np.isfinite(res.estimate))),
                         "min_variance": float(res.variance.min()), "min_r_hat": float(res.r_hat.min()),
                         "min_eig_p": float(np.linalg.eigvalsh(f.P).min())}
        if cls is not KalmanFilter:
            out[cls.name]["capped"] = int(f.capped)
        out["parameters"][cls.name] = f.parameters
    for cls in (SageHusaFilter, AdaptiveKalmanFilter):
        res = cls.from_model(model, r_max=np.inf).filter(z)
        out["unbounded"][cls.name] = {"mse": float(np.mean(((res.estimate - y)[clean]) ** 2))}
    return out


def _half_way(est: np.ndarray, t: np.ndarray) -> float:
    """Seconds after LEVEL_T0 until ``est`` first falls below half of LEVEL_HEIGHT."""
    after = t >= LEVEL_T0
    return float(t[after][np.argmax(est[after] < LEVEL_HEIGHT / 2)] - LEVEL_T0)


def transient_trial() -> dict:
    """A levelling transient: LEVEL_HEIGHT held, then an exponential settling to 0 (ensemble of LEVEL_SEEDS).

    The measured series is the signal plus the levelling study's ARIMA error (LEVEL_AR, LEVEL_MA,
    LEVEL_SIGMA2) and white noise (LEVEL_R). The filter model is fitted (LEVEL_ORDER + white
    noise) on a separate *static* record of the same error, as in the study, so the transient is a
    model mismatch the filters must survive. Errors are against y = signal + ARIMA error, the
    filters' target; the raw signal's error is the white noise alone.

    Returns
    -------
    dict
        ``model_r`` (the fitted R, the reference of R̂), ``parameters`` (per filter) and, per
        ``raw``/``sage-husa``/``adaptive``, the ensemble means of ``transient`` (RMS error over the
        first LEVEL_TRANSIENT_S s), ``steady`` (RMS error from LEVEL_STEADY_AFTER_S s), ``lag``
        (seconds to half-way) and, for the filters, ``r_max`` (peak R̂/R in the transient window);
        ``fading_transient`` and ``fading_steady``: share of ours' samples with λ_k > 1 in each window.
    """
    rng = np.random.default_rng(0)
    static = (integrated_arma(LEVEL_STATIC_SAMPLES, rng, LEVEL_AR, LEVEL_MA, LEVEL_SIGMA2)
              + np.sqrt(LEVEL_R) * rng.standard_normal(LEVEL_STATIC_SAMPLES))
    model = fit_arima(static, LEVEL_ORDER, measurement_error=True, rate=LEVEL_RATE).state_space()
    t = np.arange(LEVEL_SAMPLES) / LEVEL_RATE
    signal = np.where(t < LEVEL_T0, LEVEL_HEIGHT, LEVEL_HEIGHT * np.exp(-(t - LEVEL_T0) / LEVEL_TAU))
    windows = {"transient": (t >= LEVEL_T0) & (t < LEVEL_T0 + LEVEL_TRANSIENT_S),
               "steady": t >= LEVEL_T0 + LEVEL_STEADY_AFTER_S}
    filters = (SageHusaFilter, AdaptiveKalmanFilter)
    runs = {v: {"transient": [], "steady": [], "lag": [], "r_max": []} for v in ("raw", *(c.name for c in filters))}
    fading, parameters = [], {}
    for seed in LEVEL_SEEDS:
        rng = np.random.default_rng(10 + seed)
        y = signal + integrated_arma(LEVEL_SAMPLES, rng, LEVEL_AR, LEVEL_MA, LEVEL_SIGMA2)
        z = y + np.sqrt(LEVEL_R) * rng.standard_normal(LEVEL_SAMPLES)
        estimates = {"raw": z}
        for cls in filters:
            f = cls.from_model(model)
            res = f.filter(z)
            parameters[cls.name] = f.parameters
            estimates[cls.name] = res.estimate
            runs[cls.name]["r_max"].append(res.r_hat[windows["transient"]].max() / model.R)
            if cls is AdaptiveKalmanFilter:
                fading.append(res.fading)
        for name, est in estimates.items():
            for w, mask in windows.items():
                runs[name][w].append(np.sqrt(np.mean((est[mask] - y[mask]) ** 2)))
            runs[name]["lag"].append(_half_way(est, t))
    out = {name: {k: float(np.mean(v)) for k, v in d.items() if v} for name, d in runs.items()}
    fading = np.array(fading)
    out["fading_transient"] = float(np.mean(fading[:, windows["transient"]] > 1.0))
    out["fading_steady"] = float(np.mean(fading[:, windows["steady"]] > 1.0))
    out["model_r"] = float(model.R)
    out["parameters"] = parameters
    return out
