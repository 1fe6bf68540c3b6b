import numpy as np
import pytest
from filterpy.kalman import KalmanFilter as FilterpyKF

from estimator.adaptive import AdaptiveKalmanFilter, InnovationRatioNoise, SageHusaFilter, SageHusaNoise
from estimator.errors import DataError, ModelError
from estimator.kalman import KalmanFilter
from estimator.statespace import arima_state_space

from estimator_testdata import AR, MA

FILTERS = [KalmanFilter, SageHusaFilter, AdaptiveKalmanFilter]


def _random_system(n, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= 0.95 / max(abs(np.linalg.eigvals(A)))
    C = rng.normal(size=n)
    G = rng.normal(size=(n, n))
    return A, C, G @ G.T * 0.1 + 0.01 * np.eye(n), 0.5, rng.normal(size=n), np.eye(n) * 2.0


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_kalman_filter_equals_filterpy(n):
    A, C, Q, R, x0, P0 = _random_system(n, n)
    zs = np.random.default_rng(10 + n).normal(size=300)
    ref = FilterpyKF(dim_x=n, dim_z=1)
    ref.F, ref.H, ref.Q, ref.R, ref.x, ref.P = A, C[None, :], Q, np.array([[R]]), x0[:, None], P0.copy()
    expected = []
    for z in zs:
        ref.predict()
        ref.update(np.array([[z]]))
        expected.append(ref.x[:, 0].copy())
    kf = KalmanFilter(A, C, Q, R, x0, P0)
    result = kf.filter(zs)  # fast loop, through the observer-form transform for these A, C
    np.testing.assert_allclose(result.state, np.array(expected), rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(kf.P, ref.P, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(result.estimate, np.array(expected) @ C, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("cls", FILTERS)
@pytest.mark.parametrize("n", [1, 3, 4])
def test_fast_filter_equals_predict_update(cls, n):
    A, C, Q, R, x0, P0 = _random_system(n, 20 + n)
    zs = np.random.default_rng(n).normal(size=500) * np.r_[np.ones(250), 3 * np.ones(250)]
    fast, slow = cls(A, C, Q, R, x0, P0, offset=0.3), cls(A, C, Q, R, x0, P0, offset=0.3)
    res = fast.filter(zs)
    est = [slow.step(z) for z in zs]
    np.testing.assert_allclose(res.estimate, est, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(fast.x, slow.x, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(fast.P, slow.P, rtol=1e-8, atol=1e-10)
    assert fast.R == pytest.approx(slow.R, rel=1e-9)
    assert fast.samples == slow.samples == zs.size
    # the filter continues where it stopped
    more = np.random.default_rng(99).normal(size=50)
    np.testing.assert_allclose(fast.filter(more).estimate, [slow.step(z) for z in more], rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize("n", [1, 3, 4])
def test_fast_filter_equals_predict_update_while_fading_acts(n):
    # a drift the model does not have: the strong-tracking factor acts, both paths must agree
    A, C, Q, R, x0, P0 = _random_system(n, 30 + n)
    rng = np.random.default_rng(n)
    zs = np.r_[np.zeros(200), np.linspace(0.0, 40.0, 150), np.full(150, 40.0)] + rng.normal(size=500)
    fast, slow = (AdaptiveKalmanFilter(A, C, Q, R, x0, P0, offset=0.3) for _ in range(2))
    res = fast.filter(zs)
    steps = [(slow.step(z), slow.fading, slow.R, slow.b) for z in zs]
    assert np.sum(res.fading > 1.0) > 10 and fast.faded == slow.faded
    np.testing.assert_allclose(res.estimate, [s[0] for s in steps], rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(res.fading, [s[1] for s in steps], rtol=1e-9)
    np.testing.assert_allclose(res.r_hat, [s[2] for s in steps], rtol=1e-9)
    np.testing.assert_allclose(res.b, [s[3] for s in steps], rtol=1e-12)
    np.testing.assert_allclose(fast.P, slow.P, rtol=1e-8, atol=1e-10)


def test_r_hat_is_clamped_to_r_max():
    noise = SageHusaNoise(1.0, b=0.9)
    assert noise.r_max == pytest.approx(100.0)  # R_MAX_RELATIVE * R0
    for _ in range(50):
        r, _, lam = noise.update(1e3, 0.0)
    assert r == noise.r_max and noise.capped > 0 and lam == 1.0
    with pytest.raises(ModelError, match="must exceed r_min"):
        SageHusaNoise(1.0, r_min=1.0, r_max=0.5)


def test_unobservable_model_falls_back_to_predict_update():
    A, C = np.diag([0.9, 0.5]), np.array([1.0, 0.0])  # second state invisible
    kf = KalmanFilter(A, C, np.eye(2) * 0.1, 1.0)
    zs = np.random.default_rng(0).normal(size=100)
    ref = KalmanFilter(A, C, np.eye(2) * 0.1, 1.0)
    np.testing.assert_allclose(kf.filter(zs).estimate, [ref.step(z) for z in zs], rtol=1e-12)


def test_sage_husa_weights_are_the_textbook_ones():
    # with hph = 0, R_k is the weighted mean of e^2 with weights b^(k-i) / sum b^j
    b, es = 0.9, np.random.default_rng(1).normal(size=30)
    noise = SageHusaNoise(1.0, b=b)
    for e in es:
        r, _, _ = noise.update(e, 0.0)
    w = b ** np.arange(es.size)[::-1]
    assert r == pytest.approx(np.sum(w * es**2) / np.sum(w), rel=1e-12)
    # d_k = (1 - b) / (1 - b^(k+1))
    assert 1.0 / noise.memory == pytest.approx((1 - b) / (1 - b**es.size), rel=1e-12)


def test_guard_keeps_r_positive_from_a_diffuse_start():
    model = arima_state_space(AR, MA, 1e-4, d=1, r=1e-2)
    rng = np.random.default_rng(0)
    z = np.cumsum(rng.normal(scale=0.01, size=2000)) + rng.normal(scale=0.1, size=2000)
    for cls in (SageHusaFilter, AdaptiveKalmanFilter):
        f = cls.from_model(model)
        res = f.filter(z)
        # the raw estimate (1-d)R + d(e^2 - CPC') went below the floor: the known indefinite R
        assert f.floored > 0
        assert res.r_hat.min() == pytest.approx(f.noise.r_min)
        assert np.all(res.r_hat > 0) and np.all(res.variance > 0)


def test_innovation_ratio_lowers_b_only_on_mismatch():
    noise = InnovationRatioNoise(1.0, b=0.97, b_min=0.7)
    rng = np.random.default_rng(2)
    bs = [noise.update(e, 0.0)[1] for e in rng.normal(size=3000)]
    assert np.mean(np.array(bs[100:]) == 0.97) > 0.95  # consistent noise: b stays nominal
    bs = [noise.update(e, 0.0)[1] for e in rng.normal(scale=np.sqrt(10.0), size=40)]
    assert min(bs) < 0.8  # 10x the variance: b drops well below 0.97 within 40 samples
    assert noise.r > 5.0


@pytest.mark.parametrize("kwargs, message", [
    ({"b": 1.0}, r"forgetting factor b must be in \(0, 1\)"),
    ({"b": 0.9, "b_min": 0.95}, "must not exceed b"),
    ({"threshold": 1.0}, "threshold must be > 1"),
    ({"smoothing": 0.0}, "smoothing must be in"),
    ({"r_min": 0.0}, "r_min must be positive"),
    ({"rho": 0.0}, "rho must be in"),
    ({"beta": 0.5}, "beta must be >= 1"),
    ({"gate": 1.0}, "gate must be in"),
])
def test_adaptive_parameters_are_checked(kwargs, message):
    model = arima_state_space(AR, MA, 1.0, r=1.0)
    with pytest.raises(ModelError, match=message):
        AdaptiveKalmanFilter.from_model(model, **kwargs)


def test_nan_measurement_is_named():
    kf = KalmanFilter.from_model(arima_state_space(AR, MA, 1.0, r=1.0))
    with pytest.raises(DataError, match="1 NaN or infinite measurement.*sample 3"):
        kf.filter([0.0, 1.0, 2.0, np.nan])
    with pytest.raises(DataError, match="not finite"):
        kf.update(np.inf)
