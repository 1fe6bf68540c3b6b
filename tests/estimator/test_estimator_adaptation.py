"""Behaviour of the adaptive filters: tracking a step in R, steady state, no divergence.

The signal is ARIMA(3,1,1) with sigma_a^2 = 1e-4; the measurement noise variance steps from
R1 = 1e-2 to R2 = 10 R1 half-way. Both filters know the signal model and start from R1. Each
figure is an ensemble over 30 seeds, so the comparison is of expectations, not of one
realisation's luck: single-run crossing times vary by +-10 samples.
"""

import numpy as np
import pytest
from statsmodels.tsa.arima_process import arma_generate_sample

from estimator.adaptive import AdaptiveKalmanFilter, SageHusaFilter
from estimator.kalman import KalmanFilter
from estimator.statespace import arima_state_space

from estimator_testdata import AR, MA

S2, R1, R2 = 1e-4, 1e-2, 1e-1
N, STEP, SEEDS = 6000, 3000, range(30)
B = 0.97


def _signal(n, seed):
    rng = np.random.default_rng(seed)
    w = arma_generate_sample(np.r_[1.0, -np.asarray(AR)], np.r_[1.0, MA], n, scale=np.sqrt(S2),
                             distrvs=rng.standard_normal)
    return np.cumsum(w), rng


@pytest.fixture(scope="module")
def step_runs():
    model = arima_state_space(AR, MA, S2, d=1, r=R1)
    out = {"sage-husa": {"r": [], "err": []}, "adaptive": {"r": [], "err": [], "b": []}}
    for seed in SEEDS:
        y, rng = _signal(N, seed)
        z = y + np.where(np.arange(N) < STEP, np.sqrt(R1), np.sqrt(R2)) * rng.standard_normal(N)
        for cls in (SageHusaFilter, AdaptiveKalmanFilter):
            res = cls.from_model(model, b=B).filter(z)
            out[cls.name]["r"].append(res.r_hat)
            out[cls.name]["err"].append((res.estimate - y) ** 2)
            if cls is AdaptiveKalmanFilter:
                out[cls.name]["b"].append(res.b)
    return {name: {k: np.array(v) for k, v in d.items()} for name, d in out.items()}


def _settling(r_hat):
    """Samples after the step until the ensemble-mean R̂ first reaches 80 % of R2."""
    mean = r_hat.mean(axis=0)[STEP:]
    return int(np.argmax(mean >= 0.8 * R2))


def test_both_track_the_step_and_ours_is_faster(step_runs):
    sh, ours = _settling(step_runs["sage-husa"]["r"]), _settling(step_runs["adaptive"]["r"])
    # Analytic reference for Sage-Husa with saturated memory, d = 1 - b (ignoring CPC'):
    # E[R_k] = R2 - (R2 - R1) b^k reaches 0.8 R2 after ln(0.2 R2 / (R2 - R1)) / ln b = 49 samples.
    analytic = np.log(0.2 * R2 / (R2 - R1)) / np.log(B)
    assert 0.75 * analytic < sh < 1.1 * analytic  # measured: 43
    assert ours <= 0.6 * sh  # measured: 19 vs 43
    for name in ("sage-husa", "adaptive"):  # both end at the new value
        late = step_runs[name]["r"][:, STEP + 1000 :] / R2
        assert late.mean() == pytest.approx(1.0, abs=0.03)


def test_ours_matches_sage_husa_in_steady_state(step_runs):
    sh, ours = step_runs["sage-husa"], step_runs["adaptive"]
    steady = slice(1000, STEP)
    m_sh, m_ours = (d["r"][:, steady].mean() / R1 for d in (sh, ours))
    s_sh, s_ours = (d["r"][:, steady].std() / R1 for d in (sh, ours))
    assert m_sh == pytest.approx(1.0, abs=0.03) and m_ours == pytest.approx(m_sh, abs=0.01)  # 1.016 both
    assert s_ours == pytest.approx(s_sh, rel=0.05)  # 0.212 vs 0.211 (relative spread of R̂)
    e_sh, e_ours = sh["err"][:, steady].mean(), ours["err"][:, steady].mean()
    assert e_ours == pytest.approx(e_sh, rel=0.01)  # state MSE 2.166e-3 both
    assert np.mean(ours["b"][:, steady] == B) > 0.95  # b_k stays at b when nothing changes
    # just after the step the state MSE is no worse (8.35e-3 vs 8.44e-3 over 100 samples)
    after = slice(STEP, STEP + 100)
    assert ours["err"][:, after].mean() <= 1.02 * sh["err"][:, after].mean()


def test_no_divergence_on_a_million_samples_with_outliers():
    n = 1_000_000
    y, rng = _signal(n, 123)
    r_true = np.where((np.arange(n) // 100_000) % 2, R2, R1)  # noise level switching every 100k
    z = y + np.sqrt(r_true) * rng.standard_normal(n)
    outliers = rng.choice(n, size=1000, replace=False)
    z[outliers] += rng.choice([-1.0, 1.0], size=1000) * 100 * np.sqrt(R2)  # 100-sigma spikes
    clean = np.ones(n, bool)
    clean[outliers] = False
    raw_mse = np.mean((z[clean] - y[clean]) ** 2)
    model = arima_state_space(AR, MA, S2, d=1, r=R1)
    mses = {}
    for cls in (KalmanFilter, SageHusaFilter, AdaptiveKalmanFilter):
        f = cls.from_model(model)
        res = f.filter(z)
        assert np.all(np.isfinite(res.estimate)) and np.all(res.variance > 0) and np.all(res.r_hat > 0)
        assert np.linalg.eigvalsh(f.P).min() > 0
        err = (res.estimate - y)[clean] ** 2
        mse = err.mean()
        halves = err[: err.size // 2].mean(), err[err.size // 2 :].mean()
        # the error does not grow: the halves differ only by their share of high-noise segments
        # (2 of 5 vs 3 of 5); measured ratios 1.08 (kf), 1.19 (sage-husa), 1.27 (adaptive)
        assert max(halves) < 1.5 * min(halves), halves
        if cls is not KalmanFilter:
            # R̂ is updated from the spike before the gain is formed, so the spike is down-weighted:
            # the adaptive filters still halve the raw error; the fixed-R filter follows the spikes
            assert mse < 0.5 * raw_mse, (cls.name, mse, raw_mse)
        mses[cls.name] = mse
    # With the default ceiling R_max = 100 R0 both filters' R-hat hits R_max at every spike (~1000
    # times), which lets part of each spike through: measured sage-husa 0.0070, adaptive 0.0061.
    assert mses["adaptive"] < mses["sage-husa"]
    # Without the ceiling (as before it existed) the pinned behaviour is unchanged: measured raw 0.0549,
    # kf 0.0960, sage-husa 0.0084, adaptive 0.0055 -- re-adapting after each noise switch and each
    # spike sooner is what the online b_k buys
    for cls in (SageHusaFilter, AdaptiveKalmanFilter):
        res = cls.from_model(model, r_max=np.inf).filter(z)
        mses[cls.name] = np.mean(((res.estimate - y)[clean]) ** 2)
    assert mses["adaptive"] < 0.8 * mses["sage-husa"]
