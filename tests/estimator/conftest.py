"""Synthetic series with known models, shared by the estimator tests."""

from __future__ import annotations

import numpy as np
import pytest
from statsmodels.tsa.arima_process import arma_generate_sample

from estimator_testdata import AR, MA


def _arma_sample(n: int, seed: int, *, ar=AR, ma=MA, scale: float = 1.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return arma_generate_sample(np.r_[1.0, -np.asarray(ar)], np.r_[1.0, np.asarray(ma)], n, scale=scale,
                                distrvs=rng.standard_normal, burnin=500)


@pytest.fixture
def arma_sample():
    """``arma_sample(n, seed, ar=, ma=, scale=)``: statsmodels' ARMA generator (independent of our code)."""
    return _arma_sample


@pytest.fixture
def tmp_csv(tmp_path):
    """Write a dict of columns to a CSV file and return its path."""
    import pandas as pd

    def write(columns: dict, name: str = "data.csv"):
        path = tmp_path / name
        pd.DataFrame(columns).to_csv(path, index=False)
        return path

    return write
