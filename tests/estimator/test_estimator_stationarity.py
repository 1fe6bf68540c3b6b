import numpy as np
import pytest
from statsmodels.sandbox.stats.runs import runstest_1samp

from estimator.errors import DataError
from estimator.stationarity import runs_test, stationarity


@pytest.mark.parametrize("n", [20, 49, 50, 360, 5000])
@pytest.mark.parametrize("cutoff", ["mean", "median", 0.1])
@pytest.mark.parametrize("correction", [True, False])
def test_runs_test_u_equals_statsmodels(n, cutoff, correction):
    rng = np.random.default_rng(n)
    compared = 0
    for x in (rng.normal(size=n), np.cumsum(rng.normal(size=n)), np.round(rng.normal(size=n), 1),
              (rng.normal(size=n) > 0.3) + 0.5 * rng.normal(size=n)):
        ours = runs_test(x.astype(float), cutoff, correction=correction)
        u, p = runstest_1samp(x.astype(float), cutoff=cutoff, correction=correction)
        assert ours.n_above + ours.n_below == n
        expected_runs = 2.0 * ours.n_above * ours.n_below / n + 1
        if correction and n < 50 and abs(ours.runs - expected_runs) < 0.5:
            continue  # statsmodels' known asymmetry, pinned in the next test
        assert ours.u == pytest.approx(u, rel=1e-12, abs=1e-12)
        assert ours.pvalue == pytest.approx(p, rel=1e-9)
        compared += 1
    assert compared >= 3


def test_small_sample_correction_differs_from_statsmodels_only_near_zero():
    # 20 samples, runs r = E[r] - 0.1: the correction shrinks |r - E[r]| by 0.5, clamped at 0,
    # so U = 0. statsmodels instead adds 0.5 to any deviation below +0.5 (its branch reads
    # ``elif rdemean < 0.5``), giving U = 0.4/sd: a sample with exactly the expected number
    # of runs can be "non-random" there. We keep the symmetric SAS rule and document it.
    rng = np.random.default_rng(7)
    for _ in range(2000):
        x = rng.normal(size=20)
        ours = runs_test(x, "mean", correction=True)
        dev = ours.runs - (2.0 * ours.n_above * ours.n_below / 20 + 1)
        if -0.5 < dev < 0:
            break
    else:
        pytest.fail("no sample with -0.5 < r - E[r] < 0 found")
    u_sm, _ = runstest_1samp(x, cutoff="mean", correction=True)
    n1n2 = ours.n_above * ours.n_below
    sd = np.sqrt(2.0 * n1n2 * (2.0 * n1n2 - 20) / (20**2 * 19))
    assert ours.u == 0.0
    assert u_sm == pytest.approx((dev + 0.5) / sd) and u_sm > 0


def test_runs_test_hand_count():
    # above mean (2.5): F T F T T F -> runs F|T|F|TT|F = 5, N1 = 3, N2 = 3
    r = runs_test([1, 4, 2, 3, 4, 1], "mean", correction=False)
    assert (r.runs, r.n_above, r.n_below) == (5, 3, 3)
    mean, var = 2 * 9 / 6 + 1, 2 * 9 * (18 - 6) / (36 * 5)
    assert r.u == pytest.approx((5 - mean) / np.sqrt(var), rel=1e-12)


def test_runs_test_rejects_one_sided_data():
    with pytest.raises(DataError, match="one side of the cutoff"):
        runs_test([1.0, 2.0, 3.0], cutoff=0.0)
    with pytest.raises(DataError, match="cutoff must be"):
        runs_test([1.0, 2.0, 3.0], cutoff="mode")


def test_random_walk_is_non_stationary_and_its_difference_stationary():
    walk = np.cumsum(np.random.default_rng(3).normal(size=2000))
    assert not stationarity(walk).stationary
    report = stationarity(np.diff(walk))
    assert report.stationary and report.tests_agree
    assert abs(report.runs.u) < 1.96  # white noise also passes the runs test


def test_runs_test_fails_a_stationary_arma_that_adf_accepts(arma_sample):
    # Why the runs test does not decide: positive autocorrelation means few runs.
    report = stationarity(arma_sample(1500, seed=0))
    assert report.stationary
    assert report.runs.u < -10
