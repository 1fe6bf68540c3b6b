"""Step events: ``completedIntegratorStep`` after every integrator step, not once per communication
step, with its ``enterEventMode`` and ``terminateSimulation`` honoured, for each Model Exchange
integrator (CVode, DOPRI5 in the compiled loop, a scipy explicit and a scipy implicit method), FMI 2
and 3. The StepCounter
test FMU counts the calls and requests a step event at the first step at or after each multiple
of its period; ``max_step`` bounds the integrator's steps, so the number of calls has a lower
bound independent of the master."""

from __future__ import annotations

import pytest

import cosim

MAX_STEP, PERIOD, STOP, COMM = 0.01, 0.25, 0.9, 0.3


def run(cfmus, fmi, method, **params):
    sc = {"experiment": {"stop_time": STOP, "step_size": COMM},
          "slaves": {"c": {"fmu": str(cfmus["StepCounter" + fmi]), "interface": "me",
                           "solver": {"method": method, "max_step": MAX_STEP}, "parameters": {"period": PERIOD, **params}}},
          "outputs": {"variables": ["c.x", "c.calls", "c.events", "c.sampled", "c.last_call"]}}
    return cosim.simulate(sc, progress=False)


@pytest.mark.parametrize("fmi", ["", "3"])
@pytest.mark.parametrize("method", ["CVode", "DOPRI5", "RK45", "Radau"])
def test_completed_integrator_step_after_every_step_and_step_events(cfmus, fmi, method):
    r = run(cfmus, fmi, method)
    stats = r.statistics.per_slave["c"]
    calls = int(r["c.calls"][-1])
    # at least one integrator step per max_step (3 communication steps would give 3 calls)
    assert calls >= STOP / MAX_STEP and calls == stats["completed_steps"]
    assert r["c.last_call"][-1] == pytest.approx(STOP, abs=1e-12)   # the last step ends the run
    # a step event at the first step at or after 0.25, 0.5, 0.75: x (= t) sampled within one max_step
    assert int(r["c.events"][-1]) == stats["step_events"] == 3
    assert 0.75 - 1e-12 <= r["c.sampled"][-1] <= 0.75 + MAX_STEP + 1e-9
    assert r["c.x"][-1] == pytest.approx(STOP, rel=1e-9)   # the event did not disturb the state


@pytest.mark.parametrize("fmi", ["", "3"])
@pytest.mark.parametrize("method", ["CVode", "DOPRI5", "RK45"])
def test_terminate_from_completed_integrator_step_ends_the_run_there(cfmus, fmi, method):
    r = run(cfmus, fmi, method, max_events=2)
    assert r.status == "terminated" and r.info["terminated_by"] == "c"
    # the call after the second step event (at a step in [0.5, 0.51]) asks to terminate
    assert 0.5 <= r.info["termination_time"] <= 0.5 + 2 * MAX_STEP + 1e-9
    assert int(r["c.events"][-1]) == 2

