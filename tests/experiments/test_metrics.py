"""Built-in metrics against analytic values of known signals."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import signal

from cosim import Result
from experiments import metrics

T = np.linspace(0.0, 10.0, 100_001)  # 0.1 ms spacing


def test_rms_std_mean_of_a_sine_with_offset_over_whole_periods():
    a, c, f = 2.0, 0.5, 3.0
    y = c + a * np.sin(2 * math.pi * f * T)
    # 30 whole periods in [0, 10] s: rms^2 = c^2 + a^2/2, std = a/sqrt 2, mean = c (up to the duplicated endpoint)
    assert metrics.rms((T, y)) == pytest.approx(math.sqrt(c**2 + a**2 / 2), rel=1e-4)
    assert metrics.std((T, y)) == pytest.approx(a / math.sqrt(2), rel=1e-4)
    assert metrics.mean((T, y)) == pytest.approx(c, abs=1e-4)
    assert metrics.max_abs((T, y)) == pytest.approx(c + a, rel=1e-6)


def test_windows_and_the_three_result_forms():
    y = T.copy()  # ramp: mean over [2, 4] is 3, final before 4 is 4
    names = ["s.y"]
    result = Result(np.round(T * 1e9).astype(np.int64), names, y[:, None])
    for form in (result, result.to_pandas(), {"time": T, "s.y": y}):
        assert metrics.mean(form, "s.y", after=2.0, before=4.0) == pytest.approx(3.0, abs=1e-12)
        assert metrics.final(form, "s.y", before=4.0) == pytest.approx(4.0, abs=1e-12)
    with pytest.raises(ValueError, match="no samples"):
        metrics.rms(result, "s.y", after=11.0)
    with pytest.raises(KeyError):
        metrics.rms(pd.DataFrame({"a": y}, index=T), "s.y")


def test_settling_time_of_an_exponential_decay():
    tau, band = 0.8, 0.02
    y = 5.0 * np.exp(-T / tau)
    # |y| <= band from t = tau ln(5 / band) on
    expected = tau * math.log(5.0 / band)
    assert metrics.settling_time((T, y), band=band, target=0.0) == pytest.approx(expected, abs=2e-4)
    assert metrics.settling_time((T, y), band=band, target=0.0, after=1.0) == pytest.approx(expected - 1.0, abs=2e-4)
    assert metrics.settling_time((T, np.sin(T)), band=0.1, target=0.0) == math.inf  # never settles


def test_overshoot_of_a_second_order_step_response():
    zeta, wn = 0.3, 4.0
    _, y = signal.step(([wn**2], [1.0, 2 * zeta * wn, wn**2]), T=T)
    expected = 100.0 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))  # textbook percent overshoot
    assert metrics.overshoot((T, y), target=1.0) == pytest.approx(expected, rel=1e-3)
    # a descending step (levelling from +5 deg to 0) overshoots below the target
    assert metrics.overshoot((T, 5.0 * (1.0 - y)), target=0.0) == pytest.approx(expected, rel=1e-3)
