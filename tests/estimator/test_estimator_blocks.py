import math

import numpy as np
import pytest

from cosim.block import PythonBlock
from estimator.adaptive import AdaptiveKalmanFilter
from estimator.blocks import AdaptiveKalmanBlock, KalmanFilterBlock, SageHusaBlock
from estimator.errors import ModelError
from estimator.statespace import arima_state_space

from estimator_testdata import AR, MA


@pytest.fixture
def model():
    return arima_state_space(AR, MA, 1e-4, d=1, r=1e-2, dt=0.02)


def _run(block, zs, dt, t0=0.0):
    block.initialize(t0)
    out = []
    for k, z in enumerate(zs):
        block.set("z", z)
        block.step(t0 + k * dt, dt)
        out.append({name: block.get(name) for name in block.outputs})
    return out


@pytest.mark.parametrize("cls", [KalmanFilterBlock, SageHusaBlock, AdaptiveKalmanBlock])
def test_block_equals_the_filter(cls, model):
    extra = {"lambda"} if cls is AdaptiveKalmanBlock else set()
    assert issubclass(cls, PythonBlock)
    assert set(cls.outputs) == {"estimate", "variance", "innovation", "r_hat", "b_k"} | extra
    zs = np.cumsum(np.random.default_rng(0).normal(scale=0.05, size=400))
    out = _run(cls(model=model), zs, 0.02)
    ref = cls.filter_class.from_model(model).filter(zs)
    np.testing.assert_allclose([o["estimate"] for o in out], ref.estimate, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose([o["r_hat"] for o in out], ref.r_hat, rtol=1e-9)
    np.testing.assert_allclose([o["b_k"] for o in out], ref.b, rtol=1e-12)
    if extra:
        np.testing.assert_allclose([o["lambda"] for o in out], ref.fading, rtol=1e-12)


def test_parameters_reach_the_filter(model):
    block = AdaptiveKalmanBlock(model=model, b=0.95, b_min=0.6)
    block.initialize(0.0)
    assert isinstance(block.filter, AdaptiveKalmanFilter)
    assert block.filter.noise.b_nominal == 0.95 and block.filter.noise.b_min == 0.6
    assert math.isnan(KalmanFilterBlock(model=model).get("b_k"))
    # the output b_k does not shadow the parameter b (a glob "sensor.*" records every output)
    assert not set(AdaptiveKalmanBlock.outputs) & set(AdaptiveKalmanBlock.parameters)
    with pytest.raises(ValueError, match="unknown parameter"):
        KalmanFilterBlock(model=model, b=0.9)


def test_sample_and_hold_in_a_faster_cosimulation(model):
    zs = np.random.default_rng(1).normal(size=200)
    block = SageHusaBlock(model=model)
    # 1 ms master steps, 20 ms model: the filter sees every 20th input and holds in between
    block.initialize(0.0)
    estimates = []
    for k in range(4000):
        block.set("z", zs[k // 20])
        block.step(k * 1e-3, 1e-3)
        estimates.append(block["estimate"])
    ref = SageHusaBlock.filter_class.from_model(model).filter(zs).estimate
    assert block.filter.samples == 200
    np.testing.assert_allclose(estimates[19::20], ref, rtol=1e-9, atol=1e-12)
    assert estimates[20] == estimates[38]  # held


def test_bad_block_use(model):
    with pytest.raises(ModelError, match="must be a StateSpace"):
        KalmanFilterBlock(model="acc.json").initialize(0.0)
    block = KalmanFilterBlock(model=model)
    with pytest.raises(ModelError, match="before initialize"):
        block.step(0.0, 0.02)
    block.initialize(0.0)
    with pytest.raises(ModelError, match="longer than the model's sample period"):
        block.step(0.0, 0.05)
