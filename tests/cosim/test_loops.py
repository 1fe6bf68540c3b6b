"""Algebraic loops between FMUs, solved at every communication point and compared with the
analytic solution: linear loops (fixed point, with and without relaxation), a nonlinear loop
with loop gain 2 to 6 that only Newton solves (with the FMUs' directional derivatives or with
finite differences), and loops that cannot be solved, which are errors naming the connections."""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim import PythonBlock, ScenarioError, SlaveError
from cosim.slaves.python_block import BlockSlave


def loop(cfmus, a, b, *, fmi="", kinds=("Gain", "Gain"), method=None, **options):
    """a.y = k3a b.y^3 + ka b.y + ca + sa t and b.y = k3b a.y^3 + kb a.y + cb; ``a``/``b`` are parameter dicts."""
    exp = {"stop_time": 1.0, "step_size": 0.1}
    if method or options:
        exp["algebraic_loops"] = {**({"method": method} if method else {}), **options}
    return {"experiment": exp,
            "slaves": {"a": {"fmu": str(cfmus[kinds[0] + fmi]), "parameters": a},
                       "b": {"fmu": str(cfmus[kinds[1] + fmi]), "interface": "me", "parameters": b}},
            "connections": [{"from": "a.y", "to": "b.u"}, {"from": "b.y", "to": "a.u"}],
            "outputs": {"variables": ["a.y", "b.y"]}}


def linear(cfmus, ka, kb, **kw):
    # a.y = ka b.y + 1 + 2 t and b.y = kb a.y - 0.5: a.y = (ka (-0.5) + 1 + 2 t) / (1 - ka kb)
    return loop(cfmus, {"k": ka, "c": 1.0, "s": 2.0}, {"k": kb, "c": -0.5}, **kw)


def cubic_root(t):
    """The real root of 2 x^3 + x - (1 + 2 t) = 0 (Cardano; the cubic is increasing, one real root)."""
    p, q = 0.5, -(1.0 + 2.0 * t) / 2.0
    d = np.sqrt((q / 2) ** 2 + (p / 3) ** 3)
    return np.cbrt(-q / 2 + d) + np.cbrt(-q / 2 - d)


def cubic(cfmus, **kw):
    # a.y = b.y + 1 + 2 t and b.y = -2 a.y^3: x = a.y solves 2 x^3 + x = 1 + 2 t; the loop gain
    # d(a.y)/d(a.y) = -6 x^2 runs from -2.1 (t = 0) to -6 (t = 1), so plain iteration diverges
    return loop(cfmus, {"k": 1.0, "c": 1.0, "s": 2.0}, {"k": 0.0, "k3": -2.0, "c": 0.0}, **kw)


@pytest.mark.parametrize("fmi", ["", "3"])
def test_linear_loop_is_solved_at_every_communication_point(cfmus, fmi):
    ka, kb = 0.8, -0.6
    r = cosim.simulate(linear(cfmus, ka, kb, fmi=fmi, method="fixed-point"), progress=False)
    ya = (ka * -0.5 + 1.0 + 2.0 * r.time) / (1 - ka * kb)
    np.testing.assert_allclose(r["a.y"], ya, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r["b.y"], kb * ya - 0.5, rtol=1e-9, atol=1e-12)


def test_relaxation_makes_a_divergent_loop_converge(cfmus):
    # loop gain -1.5: plain iteration diverges; x <- x + w (g(x) - x) contracts for w = 0.5
    r = cosim.simulate(linear(cfmus, 1.5, -1.0, method="fixed-point", relaxation=0.5), progress=False)
    np.testing.assert_allclose(r["a.y"], (1.5 * -0.5 + 1.0 + 2.0 * r.time) / 2.5, rtol=1e-9)


@pytest.mark.parametrize("fmi", ["", "3"])
@pytest.mark.parametrize("kinds, jacobian", [(("GainJacobian", "GainJacobian"), "directional"),
                                             (("Gain", "Gain"), "finite differences")])
def test_newton_solves_a_nonlinear_loop_with_gain_above_one(cfmus, fmi, kinds, jacobian):
    r = cosim.simulate(cubic(cfmus, fmi=fmi, kinds=kinds), progress=False)
    x = cubic_root(r.time)
    assert x[-1] == pytest.approx(1.0, abs=1e-12)   # the root at t = 1 is 1
    np.testing.assert_allclose(r["a.y"], x, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r["b.y"], -2.0 * x ** 3, rtol=1e-9, atol=1e-12)
    stats, = r.info["loop_statistics"]
    other = "finite differences" if jacobian == "directional" else "directional"
    assert stats["method"] == "newton" and stats["jacobians"][jacobian] > 0 and stats["jacobians"][other] == 0
    # started from the previous communication point's solution: a handful of Newton steps each
    assert stats["solves"] == 11 and stats["max_iterations"] <= 8


def test_mixed_jacobians_in_one_loop(cfmus):
    # a provides directional derivatives, b does not: both kinds are used, the result is the same
    r = cosim.simulate(cubic(cfmus, fmi="3", kinds=("GainJacobian", "Gain")), progress=False)
    np.testing.assert_allclose(r["a.y"], cubic_root(r.time), rtol=1e-9, atol=1e-12)
    jac = r.info["loop_statistics"][0]["jacobians"]
    assert jac["directional"] > 0 and jac["finite differences"] > 0


def test_fixed_point_fails_on_the_nonlinear_loop_and_names_connections_and_time(cfmus):
    with pytest.raises(SlaveError, match=r"algebraic loop through a.y -> b.u; b.y -> a.u did not converge") as e:
        cosim.simulate(cubic(cfmus, method="fixed-point"), progress=False)
    assert e.value.result is not None and e.value.time == 0.0


def test_loop_without_a_solution_is_a_clear_error(cfmus):
    # a.y = b.y + 1, b.y = a.y: x = x + 1 has no solution; Newton's Jacobian is singular
    sc = loop(cfmus, {"k": 1.0, "c": 1.0}, {"k": 1.0, "c": 0.0})
    with pytest.raises(SlaveError, match=r"a.y -> b.u; b.y -> a.u did not converge .*Jacobian is singular") as e:
        cosim.simulate(sc, progress=False)
    assert e.value.time == 0.0


@pytest.mark.parametrize("options, message", [({"method": "secant"}, "not one of newton, fixed-point"),
                                              ({"relaxation": 1.5}, r"relaxation must be in \(0, 1\]"),
                                              ({"rtol": "tight"}, "rtol must be a number, got 'tight'"),
                                              ({"tolerance": 1e-3}, "unknown key 'tolerance'")])
def test_bad_loop_options_are_scenario_errors(cfmus, options, message):
    with pytest.raises(ScenarioError, match=message):
        cosim.simulate(linear(cfmus, 0.5, 0.5, **options), progress=False)


class Cube(PythonBlock):
    """y = k3 u^3, stateless, so it can say what its output is for new inputs."""

    inputs, outputs, parameters = {"u": 0.0}, {"y": 0.0}, {"k3": -2.0}

    def evaluate(self, t):
        self["y"] = self.p["k3"] * self["u"] ** 3

    def step(self, t, dt):
        self.evaluate(t)


def test_python_block_in_a_nonlinear_loop_by_finite_differences(cfmus):
    sc = cubic(cfmus, fmi="3", kinds=("GainJacobian", "Gain"))
    sc["slaves"]["b"] = {"instance": BlockSlave("b", Cube())}
    r = cosim.simulate(sc, progress=False)
    np.testing.assert_allclose(r["a.y"], cubic_root(r.time), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r["b.y"], -2.0 * cubic_root(r.time) ** 3, rtol=1e-9, atol=1e-12)
    jac = r.info["loop_statistics"][0]["jacobians"]
    assert jac["directional"] > 0 and jac["finite differences"] > 0


def test_python_block_without_evaluate_is_an_unsolvable_loop(cfmus):
    class StepOnly(PythonBlock):
        inputs, outputs = {"u": 0.0}, {"y": 0.0}

        def step(self, t, dt):
            self["y"] = self["u"]

    sc = linear(cfmus, 0.5, 0.5)
    sc["slaves"]["b"] = {"instance": BlockSlave("b", StepOnly())}
    with pytest.raises(ScenarioError, match=r"algebraic loop .*a.y -> b.u"):
        cosim.simulate(sc, progress=False)
