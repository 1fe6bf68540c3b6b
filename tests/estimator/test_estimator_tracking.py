"""Our filter in a levelling transient: it follows the signal where Sage–Husa's R̂ inflates and freezes it.

The measured series is a levelling angle: level at 5° for 20 s, then an exponential settling to 0°
(time constant 0.3 s, so 98 % done after about 1.2 s), plus the accelerometer's ARIMA(3,1,1) error
and white noise, at 50 Hz. The parameters are those identified on the levelling study's static record
(quick run, seed 2024). The filter model is fitted (ARIMA(3,1,1) + white noise) on a separate *static*
record of the same error, as in the study, so the transient is a model mismatch the filters must survive.
The error statistics are against y = signal + ARIMA error, the filters' target; the raw signal's error
is the white noise alone. Five seeds; numbers are the ensemble means.
"""

import numpy as np
import pytest
from statsmodels.tsa.arima_process import arma_generate_sample

from estimator.adaptive import AdaptiveKalmanFilter, SageHusaFilter
from estimator.identify import fit_arima

AR, MA, S2, R = (-0.88, -0.467, -0.122), (-0.478,), 0.0044, 0.0052
RATE, T0, TAU, N = 50.0, 20.0, 0.3, 3000
SEEDS = range(5)


def _error(n, rng):
    w = arma_generate_sample(np.r_[1.0, -np.asarray(AR)], np.r_[1.0, MA], n, scale=np.sqrt(S2),
                             distrvs=rng.standard_normal)
    return np.cumsum(w)


def _lag(est, t, level=2.5):
    """Seconds after T0 until the signal first falls below ``level`` degrees (half-way)."""
    after = t >= T0
    return float(t[after][np.argmax(est[after] < level)] - T0)


@pytest.fixture(scope="module")
def transient():
    rng = np.random.default_rng(0)
    static = _error(6000, rng) + np.sqrt(R) * rng.standard_normal(6000)
    model = fit_arima(static, (3, 1, 1), measurement_error=True, rate=RATE).state_space()
    t = np.arange(N) / RATE
    signal = np.where(t < T0, 5.0, 5.0 * np.exp(-(t - T0) / TAU))
    windows = {"transient": (t >= T0) & (t < T0 + 2.0), "steady": t >= T0 + 5.0}
    out = {v: {"transient": [], "steady": [], "lag": [], "r_max": []} for v in ("raw", "sage-husa", "adaptive")}
    fading = []
    for seed in SEEDS:
        rng = np.random.default_rng(10 + seed)
        y = signal + _error(N, rng)
        z = y + np.sqrt(R) * rng.standard_normal(N)
        results = {"raw": z}
        for cls in (SageHusaFilter, AdaptiveKalmanFilter):
            res = cls.from_model(model).filter(z)
            results[cls.name] = res.estimate
            out[cls.name]["r_max"].append(res.r_hat[windows["transient"]].max() / model.R)
            if cls is AdaptiveKalmanFilter:
                fading.append(res.fading)
        for name, est in results.items():
            for w, mask in windows.items():
                out[name][w].append(np.sqrt(np.mean((est[mask] - y[mask]) ** 2)))
            out[name]["lag"].append(_lag(est, t))
    summary = {name: {k: float(np.mean(v)) for k, v in d.items() if v} for name, d in out.items()}
    return summary, np.array(fading), windows


def test_ours_tracks_the_transient_where_sage_husa_freezes(transient):
    s, _, _ = transient
    raw, sh, ours = s["raw"], s["sage-husa"], s["adaptive"]
    # RMS error over the first 2 s of the transient: measured raw 0.069°, ours 0.113°, Sage-Husa 2.68°
    assert ours["transient"] < 2.0 * raw["transient"]
    assert sh["transient"] > 20.0 * raw["transient"]
    assert ours["transient"] < 0.1 * sh["transient"]
    # half-way time: measured raw 0.212 s (0.3 ln 2 plus sampling), ours 0.216 s, Sage-Husa 1.31 s
    assert ours["lag"] < raw["lag"] + 0.05
    assert sh["lag"] > 1.0
    # Sage-Husa's R-hat inflates to its ceiling R_max = 100 R; ours grows for the few samples before
    # the whiteness gate opens, then is paused: measured peak 8.8 R
    assert sh["r_max"] == pytest.approx(100.0)
    assert ours["r_max"] < 20.0


def test_ours_matches_sage_husa_in_steady_state(transient):
    s, fading, windows = transient
    raw, sh, ours = s["raw"], s["sage-husa"], s["adaptive"]
    # 5 s after the transient both filter the white noise away alike: measured 0.053° both, raw 0.072°
    assert ours["steady"] == pytest.approx(sh["steady"], rel=0.02)
    assert ours["steady"] < 0.8 * raw["steady"]
    # the fading factor acts in the transient and (almost) never in steady state
    assert np.mean(fading[:, windows["transient"]] > 1.0) > 0.15
    assert np.mean(fading[:, windows["steady"]] > 1.0) < 0.01
