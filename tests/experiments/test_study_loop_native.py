"""The study's loop in the compiled inner loop gives the Python path's results bit for bit."""

from __future__ import annotations

import pytest

import cosim
from cosim import native
from cosim.algorithm import FixedStepAlgorithm
from estimator.identify import ArimaModel
from experiments.levelling import configure, load_base_scenario


def run(scenario, use_native, monkeypatch, algorithms):
    def make(system):
        algorithms.append(FixedStepAlgorithm(system, use_native=use_native))
        return algorithms[-1]

    monkeypatch.setattr("cosim.execution.FixedStepAlgorithm", make)
    return cosim.simulate(scenario, stop_time=1.2, seed=5, progress=False)


@pytest.mark.skipif(native.load() is None, reason="the compiled inner loop cannot be built here (no gcc)")
def test_filtered_loop_in_c_equals_every_block_stepped_in_python(monkeypatch):
    # the filter model of the paper's form at 50 Hz; the converter and the PID have compiled steps
    model = ArimaModel(order=(3, 1, 1), ar=[0.6, -0.2, 0.1], ma=[0.3], sigma2=1e-4, r=1e-3, rate=50.0).state_space()
    sc = configure(load_base_scenario(), phi0_deg=5.0, variant="adaptive", model=model)
    assert sc["slaves"]["sensor"]["step_size"] == model.dt == 0.02  # stepped only at its samples
    every_step = configure(load_base_scenario(), phi0_deg=5.0, variant="adaptive", model=model)
    del every_step["slaves"]["sensor"]["step_size"]  # as before: called every base step, filtering every 20th
    algs: list = []
    fast = run(sc, True, monkeypatch, algs)
    slow = run(every_step, False, monkeypatch, algs)
    assert {e.slave.name for e in algs[0].entries if e.native is not None} == {
        "aircraft", "platform", "adc", "controller", "sensor_noise", "turbulence"}
    assert fast.names == slow.names and "sensor.estimate" in fast.names and len(fast) == 61
    assert fast.data.tobytes() == slow.data.tobytes()
    assert fast.statistics.per_slave["sensor"]["steps"] == 60 and slow.statistics.per_slave["sensor"]["steps"] == 1200
    est = fast["sensor.estimate"]
    assert len(set(est[1:].tolist())) > 50  # the filter ran: a new estimate at every 50 Hz sample
