"""Algebraic loops between FMUs: solved by fixed-point iteration at every communication point,
against the analytic solution; a loop that does not converge is an error naming its connections."""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim import SlaveError


def loop(cfmus, ka, kb, *, fmi="", stop=1.0):
    # a.y = ka b.y + 1 + 2 t and b.y = kb a.y - 0.5: a.y = (ka (-0.5) + 1 + 2 t) / (1 - ka kb)
    f = str(cfmus["Gain" + fmi])
    return {"experiment": {"stop_time": stop, "step_size": 0.1},
            "slaves": {"a": {"fmu": f, "parameters": {"k": ka, "c": 1.0, "s": 2.0}},
                       "b": {"fmu": f, "interface": "me", "parameters": {"k": kb, "c": -0.5}}},
            "connections": [{"from": "a.y", "to": "b.u"}, {"from": "b.y", "to": "a.u"}],
            "outputs": {"variables": ["a.y", "b.y"]}}


@pytest.mark.parametrize("fmi", ["", "3"])
def test_loop_is_solved_at_every_communication_point(cfmus, fmi):
    ka, kb = 0.8, -0.6
    r = cosim.simulate(loop(cfmus, ka, kb, fmi=fmi), progress=False)
    ya = (ka * -0.5 + 1.0 + 2.0 * r.time) / (1 - ka * kb)
    np.testing.assert_allclose(r["a.y"], ya, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r["b.y"], kb * ya - 0.5, rtol=1e-9, atol=1e-12)


def test_relaxation_makes_a_divergent_loop_converge(cfmus, monkeypatch):
    # loop gain -1.5: plain iteration diverges; x <- x + w (g(x) - x) contracts for w = 0.5
    monkeypatch.setattr("cosim.algorithm.FixedStepAlgorithm.loop_relaxation", 0.5)
    r = cosim.simulate(loop(cfmus, 1.5, -1.0), progress=False)
    np.testing.assert_allclose(r["a.y"], (1.5 * -0.5 + 1.0 + 2.0 * r.time) / 2.5, rtol=1e-9)


def test_loop_that_does_not_converge_names_its_connections(cfmus):
    with pytest.raises(SlaveError, match=r"algebraic loop through a.y -> b.u; b.y -> a.u did not converge") as e:
        cosim.simulate(loop(cfmus, 1.5, -1.0), progress=False)
    assert e.value.result is not None and e.value.time == 0.0
