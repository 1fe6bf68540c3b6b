"""Numbers of one recorded run: transient and steady precision of a levelling loop, filter activity.

Every function takes the 50 Hz record of :func:`experiments.runner.simulate` (angles in degrees,
index time in s) and returns plain floats and bools. Definitions: :data:`DEFINITIONS`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["DEFINITIONS", "DIVERGED", "LEVELLED", "TREND_WINDOW", "rms", "moving_average", "filter_activity",
           "transient_metrics", "steady_metrics", "settling_time"]

#: A levelling run whose |theta| over its last 5 s exceeds this is reported as diverged, degrees.
DIVERGED = 5.0
#: A levelling run has levelled when |theta| stays below this over its last 5 s, degrees.
LEVELLED = 1.0
#: Width of the centred moving average that separates the frame's vibration from its levelling trend, s.
TREND_WINDOW = 1.0

DEFINITIONS = {
    "static_sigma": "1σ (standard deviation about the mean) of the 50 Hz accelerometer levelling angle "
                    "theta_acc, and of each filter's output over the same samples, after a burn-in of "
                    "`burn_in` seconds (the filters start from a diffuse prior).",
    "static_error": "standard deviation of (signal − true frame attitude theta) over the same samples.",
    "average_sigma": "1σ of the `average`-second block means of the raw record (the series the paper plots).",
    "transient_mse": "'MSE of vibration' of the paper, taken as an RMS in degrees: sqrt(mean over the "
                     "50 Hz record at 0 < t ≤ `transient_window` of (controller.measurement − theta)²), "
                     "i.e. the error of the signal that closes the position loop against the true attitude.",
    "transient_vibration": "RMS over the same window of theta minus its centred `TREND_WINDOW`-s moving "
                           "average: how much the frame itself shakes about its levelling trajectory.",
    "steady_encoder": "encoder-measured frame error phi_enc (+ the aircraft's pitch theta_b in flight; the "
                      "bench's base is fixed): 1σ and RMS about 0 over `steady_start` ≤ t ≤ end.",
    "steady_true": "the same statistics of the true frame attitude theta.",
    "levelled": "a levelling run has levelled when |theta| < `LEVELLED` (1°) over its last 5 s; it has diverged "
                "when |theta| > `DIVERGED` (5°) there (steady runs: anywhere).",
    "filter_activity": "r_hat_max: largest R̂_k of the filter block in the window; b_lowered_share: share of "
                       "samples with b_k < b; faded_share: share with λ_k > 1 (strong tracking acting).",
}


def rms(x) -> float:
    """Root mean square of ``x``."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def moving_average(x, window: int) -> np.ndarray:
    """Centred moving average over ``window`` samples (shorter at the ends)."""
    x = np.asarray(x, dtype=float)
    kernel = np.ones(window)
    return np.convolve(x, kernel, "same") / np.convolve(np.ones_like(x), kernel, "same")


def filter_activity(df: pd.DataFrame, window) -> dict:
    """R̂ peak, and the shares of samples with b_k < b and with λ_k > 1, of a run's filter block."""
    if "sensor.r_hat" not in df:
        return {}
    out = {"r_hat_max": float(df["sensor.r_hat"].to_numpy()[window].max())}
    b = df["sensor.b_k"].to_numpy()[window]
    out["b_lowered_share"] = float(np.mean(b < np.nanmax(b)))
    if "sensor.lambda" in df:
        out["faded_share"] = float(np.mean(df["sensor.lambda"].to_numpy()[window] > 1.0))
    return out


def settling_time(df: pd.DataFrame, band: float) -> float:
    """First time after which |theta| stays within ``band`` degrees (inf if it never does)."""
    t = df.index.to_numpy()
    outside = np.flatnonzero(np.abs(df["platform.theta"].to_numpy()) > band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return float("inf")
    return float(t[outside[-1] + 1])


def transient_metrics(df: pd.DataFrame, window: float, sample_rate: float = 50.0) -> dict:
    """Transient numbers of a levelling run (see :data:`DEFINITIONS`)."""
    t = df.index.to_numpy()
    theta = df["platform.theta"].to_numpy()
    first = t <= window + 1e-9
    trend = moving_average(theta, round(TREND_WINDOW * sample_rate))
    last = t >= t[-1] - 5.0
    return {
        **filter_activity(df, first),
        "mse": rms(df["controller.measurement"].to_numpy()[first] - theta[first]),
        "vibration": rms((theta - trend)[first]),
        "final_mean": float(np.mean(theta[last])),
        "final_max_abs": float(np.max(np.abs(theta[last]))),
        "diverged": bool(np.max(np.abs(theta[last])) > DIVERGED),
        "levelled": bool(np.max(np.abs(theta[last])) < LEVELLED),
    }


def encoder_attitude(df: pd.DataFrame) -> np.ndarray:
    """The frame attitude as the encoder sees it: phi_enc, plus the aircraft's pitch when there is one."""
    enc = df["platform.phi_enc"].to_numpy()
    return enc + df["aircraft.theta_b"].to_numpy() if "aircraft.theta_b" in df else enc


def steady_metrics(df: pd.DataFrame, start: float) -> dict:
    """Steady-precision numbers of a run (see :data:`DEFINITIONS`)."""
    window = df.index.to_numpy() >= start
    enc = encoder_attitude(df)[window]
    theta = df["platform.theta"].to_numpy()[window]
    return {**filter_activity(df, window), "encoder_sigma": float(np.std(enc)), "encoder_rms": rms(enc),
            "true_sigma": float(np.std(theta)), "true_rms": rms(theta),
            "diverged": bool(np.max(np.abs(theta)) > DIVERGED)}
