"""Identification on synthetic ARMA(3,1) and ARIMA(3,1,1) data with known coefficients.

Tolerances: each estimate must lie within 3 of its standard errors of the truth. Under the
asymptotic normality of the MLE that holds with probability 0.997 per coefficient; with N = 1500
and these well-separated roots the asymptotics are good. Order selection by BIC is consistent,
but on finite data it can pick a neighbour; over 4 seeds the true order must win at least 3
times (with these seeds it wins all 4, so the test has slack for a library upgrade but still
fails if selection is broken, e.g. by a sign error, which picks a wrong order every time).
"""

import numpy as np
import pytest

from estimator.errors import DataError, ModelError
from estimator.identify import fit_arima, identify, min_samples
from estimator.series import Series

from estimator_testdata import AR, MA

SEEDS = range(4)
N = 1500


def _check_coefficients(model):
    truth = np.r_[AR, MA]
    est = np.r_[model.ar, model.ma]
    se = np.r_[model.bse["ar"], model.bse["ma"]]
    assert np.all(se > 0)
    assert np.all(np.abs(est - truth) < 3 * se), (est, truth, se)


@pytest.mark.parametrize("integrated", [False, True], ids=["ARMA(3,1)", "ARIMA(3,1,1)"])
def test_identification_recovers_order_and_coefficients(arma_sample, integrated):
    hits = 0
    for seed in SEEDS:
        w = arma_sample(N, seed)
        y = np.cumsum(w) if integrated else w + 3.0
        result = identify(Series(y, 0.1, "acc"))
        expected = (3, int(integrated), 1)
        if result.model.order == expected:
            hits += 1
            _check_coefficients(result.model)
            assert result.model.sigma2 == pytest.approx(1.0, abs=3 * result.model.bse["sigma2"])
            assert result.model.ljung_box["pvalue"] > 0.01  # residuals white
        # d is decided by ADF every time, whatever (p, q) wins
        assert result.model.order[1] == int(integrated)
        assert result.stationarity[-1].stationary
    assert hits >= 3, f"true order chosen for {hits} of {len(SEEDS)} seeds"


def test_stationary_mean_is_kept(arma_sample):
    model = fit_arima(arma_sample(N, 0) + 3.0, (3, 0, 1))
    assert model.mean == pytest.approx(3.0, abs=0.3)
    assert model.state_space(r=0.1).offset == model.mean


def test_report_fields_and_json_round_trip(arma_sample):
    result = identify(Series(np.cumsum(arma_sample(600, 1)), 0.1, "acc"), order=(3, 1, 1))
    d = result.to_dict()
    assert d["order"] == [3, 1, 1] and len(d["ar"]) == 3 and len(d["ma"]) == 1
    assert d["runs_test_u"] < -1.96  # the raw integrated series fails the runs test, as in the paper
    from estimator.identify import ArimaModel
    again = ArimaModel.from_dict({k: d[k] for k in ArimaModel.__dataclass_fields__})
    assert again.order == (3, 1, 1) and again.ar == result.model.ar


def test_too_few_samples_for_the_order():
    y = np.cumsum(np.random.default_rng(0).normal(size=40))
    need = min_samples((3, 1, 1))
    assert need == 51
    with pytest.raises(DataError, match=rf"40 samples; ARIMA\(3,1,1\) needs at least {need}"):
        fit_arima(y, (3, 1, 1))
    with pytest.raises(DataError, match="needs at least"):
        identify(Series(y, 1.0), order=(3, 1, 1))


def test_constant_and_linear_series():
    with pytest.raises(DataError, match="constant"):
        identify(Series(np.full(200, 1.5), 1.0))
    ramp = np.linspace(0.0, 1.0, 200)
    with pytest.raises(DataError, match="differenced 1 time.*constant"):
        fit_arima(ramp, (1, 1, 0))


def test_bad_order():
    y = np.random.default_rng(0).normal(size=200)
    with pytest.raises(ModelError, match="three integers"):
        fit_arima(y, (1, 2))
    with pytest.raises(ModelError, match=">= 0"):
        fit_arima(y, (1, -1, 0))
