import numpy as np
import pytest
from statsmodels.tsa.statespace.sarimax import SARIMAX

from estimator.errors import ModelError
from estimator.kalman import KalmanFilter
from estimator.statespace import StateSpace, arima_state_space, observer_form

from estimator_testdata import AR, MA


def test_stationary_arma_matrices_equal_statsmodels():
    mod = SARIMAX(np.zeros(10), order=(3, 0, 1), measurement_error=True)
    mod.update(np.r_[AR, MA, 0.2, 1.5])
    ours = arima_state_space(AR, MA, 1.5, r=0.2)
    ssm = mod.ssm
    np.testing.assert_allclose(ours.A, ssm["transition"], atol=1e-15)
    np.testing.assert_allclose(ours.C, ssm["design"][0], atol=1e-15)
    sel = ssm["selection"]
    np.testing.assert_allclose(ours.Q, sel @ ssm["state_cov"] @ sel.T, rtol=1e-14)
    assert ours.R == pytest.approx(ssm["obs_cov"][0, 0])


@pytest.mark.parametrize("order", [(3, 0, 1), (3, 1, 1), (1, 2, 0), (0, 1, 2)])
def test_filter_predictions_equal_statsmodels(arma_sample, order):
    """Our state space + our filter reproduce statsmodels' one-step predictions (after the prior)."""
    p, d, q = order
    ar, ma = AR[:p], MA[:q] + (0.2,) * max(0, q - 1)
    y = arma_sample(800, 5, ar=ar, ma=ma)
    for _ in range(d):
        y = np.cumsum(y)
    z = y + np.random.default_rng(9).normal(scale=0.7, size=y.size)
    res = SARIMAX(z, order=order, measurement_error=True).filter(np.r_[ar, ma, 0.49, 1.0])
    sm_pred = res.filter_results.forecasts[0]
    ours = KalmanFilter.from_model(arima_state_space(ar, ma, 1.0, d=d, r=0.49)).filter(z)
    our_pred = z - ours.innovation
    burn = 100  # our integrated states start from an approximate diffuse prior, statsmodels' exact
    scale = np.std(z)
    np.testing.assert_allclose(our_pred[burn:], sm_pred[burn:], atol=1e-7 * scale)
    Z = res.filter_results.design[0, :, 0]
    sm_var = np.einsum("i,ijt,j->t", Z, res.filter_results.filtered_state_cov, Z)
    np.testing.assert_allclose(ours.variance[burn:], sm_var[burn:], rtol=1e-6)


def test_integrated_polynomial():
    m = arima_state_space([0.5], [], 1.0, d=1, r=1.0)
    # (1 - 0.5L)(1 - L) = 1 - 1.5L + 0.5L^2
    np.testing.assert_allclose(m.A[:, 0], [1.5, -0.5])
    assert m.P0[0, 0] > 1e5  # diffuse


def test_non_stationary_ar_needs_differencing():
    with pytest.raises(ModelError, match="not stationary"):
        arima_state_space([1.0], [], 1.0, r=1.0)


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_observer_form_is_a_similarity_transform(n):
    rng = np.random.default_rng(n)
    A = rng.normal(size=(n, n)) / n
    C = rng.normal(size=n)
    a, M, M_inv = observer_form(A, C)
    target = np.eye(n, k=1)
    target[:, 0] = a
    np.testing.assert_allclose(M @ A @ M_inv, target, atol=1e-10)
    np.testing.assert_allclose(C @ M_inv, np.eye(n)[0], atol=1e-10)
    np.testing.assert_allclose(np.poly(A)[1:], -a, atol=1e-10)


def test_unobservable_pair_is_refused():
    a, M, _ = observer_form(np.eye(2), np.array([1.0, 0.0]))
    assert a is None and M is None


@pytest.mark.parametrize("kwargs, message", [
    ({"A": np.eye(2), "C": [1.0], "Q": np.eye(2), "R": 1.0}, "C must have 2"),
    ({"A": np.eye(2), "C": [1.0, 0.0], "Q": np.eye(3), "R": 1.0}, "Q must be 2x2"),
    ({"A": np.eye(2), "C": [1.0, 0.0], "Q": -np.eye(2), "R": 1.0}, "Q must be positive semi-definite"),
    ({"A": np.eye(2), "C": [1.0, 0.0], "Q": [[1, 2], [0, 1]], "R": 1.0}, "Q must be symmetric"),
    ({"A": np.eye(2), "C": [1.0, 0.0], "Q": np.eye(2), "R": 0.0}, "R must be positive"),
    ({"A": [[np.nan, 0], [0, 1]], "C": [1.0, 0.0], "Q": np.eye(2), "R": 1.0}, "A contains NaN"),
])
def test_state_space_validation(kwargs, message):
    with pytest.raises(ModelError, match=message):
        StateSpace(**kwargs)
