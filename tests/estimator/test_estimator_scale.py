"""Identification does not depend on the units of the series (angles in rad are ~1e-4)."""

from __future__ import annotations

import numpy as np
import pytest
from statsmodels.tsa.arima_process import arma_generate_sample

from estimator.identify import fit_arima


def test_fit_is_invariant_to_the_series_scale():
    rng = np.random.default_rng(11)
    e = arma_generate_sample([1, -0.6, 0.2], [1, 0.3], nsample=3000, distrvs=rng.standard_normal)
    y = np.cumsum(e)
    unit, tiny = fit_arima(y, (2, 1, 1)), fit_arima(y * 1e-4, (2, 1, 1))
    np.testing.assert_allclose(tiny.ar, unit.ar, atol=1e-4)
    np.testing.assert_allclose(tiny.ma, unit.ma, atol=1e-4)
    assert tiny.sigma2 == pytest.approx(unit.sigma2 * 1e-8, rel=1e-3)
    # ln L of y*c is ln L of y minus N ln c: the criteria stay comparable across units
    assert tiny.llf - unit.llf == pytest.approx(-unit.nobs * np.log(1e-4), rel=1e-3)
