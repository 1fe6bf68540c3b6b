"""Events the Co-Simulation integrators locate: in stiff models, the Rosenbrock path locates
relations, sample() and time events and re-starts after them, as the Dormand-Prince path does;
and a relation flipped by an input the importer set is an event at the start of the step.

References are independent: scipy's Radau with event functions, integrated piecewise from event to
event (rtol 1e-11), and the bouncing ball's closed-form flight. The Rosenbrock method is of 2nd order
and locates events on its own dense output: at tolerance 1e-6 each relay switch is placed within
~1 µs (the states then agree to 5e-5 V), at 1e-8 ten times closer, so the error is the integrator's
and shrinks with the tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.fmus.drive import Driven

TAU_F, T_RC, ON, OFF, T_BOOST = 1e-7, 0.1, 0.5, -0.2, 0.37


def _run(fmu, model, names, h, n, tolerance=1e-6):
    log = []
    d = Driven(fmu(f"CsEvents.{model}", 2), "cs", tolerance=tolerance, log=log)
    rows = [d.get(names)]
    for k in range(n):
        d.fmu.doStep(k * h, h)  # fmpy raises on an error status
        rows.append(d.get(names))
    d.free()
    assert any("switching to the Rosenbrock method" in text for _, text in log), log
    return np.arange(n + 1) * h, np.array(rows)


def _relay_reference(t_out):
    """(v, y, s) at t_out and the relay's switching instants, Radau piecewise between events."""
    def rhs(t, x, s):
        boost = 0.5 if t > T_BOOST else 0.0
        return [(s + boost - x[0]) / T_RC, (x[0] - x[1]) / TAU_F]

    t, x, s, switches = 0.0, np.array([0.0, 0.0]), 1.0, []
    out = np.full((len(t_out), 3), np.nan)
    while t < t_out[-1]:
        hit = (lambda tt, xx, s: xx[1] - ON) if s > 0 else (lambda tt, xx, s: xx[1] - OFF)
        hit.terminal, hit.direction = True, (1 if s > 0 else -1)
        end = T_BOOST if t < T_BOOST else t_out[-1]
        sol = solve_ivp(rhs, (t, end), x, method="Radau", args=(s,), events=hit, rtol=1e-11, atol=1e-13,
                        dense_output=True)
        t_next = sol.t_events[0][0] if sol.status == 1 else end
        inside = (t_out >= t) & (t_out <= t_next)
        out[inside, :2] = sol.sol(t_out[inside]).T
        out[inside, 2] = s
        x = sol.sol(t_next)
        if sol.status == 1:
            switches.append(t_next)
            s = -s
        t = t_next
    return out, np.array(switches)


@pytest.mark.parametrize("tolerance, atol", [(1e-6, 5e-5), (1e-8, 5e-6)])
def test_stiff_relay_switches_samples_and_time_event_match_radau(fmu, tolerance, atol):
    h, n = 0.001, 800
    t, y = _run(fmu, "Relay", ["v", "y", "s", "n"], h, n, tolerance)
    ref, switches = _relay_reference(t)
    assert len(switches) >= 6
    away = np.all(np.abs(t[:, None] - switches[None, :]) > 2 * h, axis=1)  # s differs in the step of a switch
    np.testing.assert_allclose(y[:, :2], ref[:, :2], atol=atol)
    np.testing.assert_array_equal(y[away, 2], ref[away, 2])
    # the FMU's switching instants, from the relay output: the same events, in the same steps
    fmu_switches = t[1:][np.diff(y[:, 2]) != 0]
    np.testing.assert_allclose(fmu_switches, np.ceil(switches / h - 1e-9) * h, atol=1e-12)
    # sample(0, 0.05): instants 0, 0.05, ..., 0.8 each counted once
    assert y[-1, 3] == pytest.approx(17)


def test_stiff_bouncing_ball_reinit_matches_the_closed_form(fmu):
    g, e = 9.81, 0.8
    h, n = 0.002, 2000
    t, y = _run(fmu, "Ball", ["h", "v", "y"], h, n)
    # closed form: flight k starts at t_k with speed u_k upwards (u_0 = 0 from h = 1)
    height, speed = np.empty_like(t), np.empty_like(t)
    t1 = np.sqrt(2 / g)
    starts, ups = [0.0, t1], [0.0, e * g * t1]
    while starts[-1] < t[-1]:
        starts.append(starts[-1] + 2 * ups[-1] / g)
        ups.append(e * ups[-1])
    for i, ti in enumerate(t):
        k = np.searchsorted(starts, ti, side="right") - 1
        t_k, u_k = starts[k], ups[k]
        h0 = 1.0 if k == 0 else 0.0
        height[i] = h0 + u_k * (ti - t_k) - g / 2 * (ti - t_k) ** 2
        speed[i] = u_k - g * (ti - t_k)
    away = np.all(np.abs(t[:, None] - np.array(starts)[None, 1:]) > h, axis=1)
    assert np.sum(np.array(starts) < t[-1]) >= 8                   # several bounces inside the run
    np.testing.assert_allclose(y[away, 0], height[away], atol=1e-5)
    np.testing.assert_allclose(y[away, 1], speed[away], atol=1e-4)
    assert np.all(y[:, 0] > -1e-6)                                  # never falls through the floor


def test_a_relation_flipped_by_an_input_is_an_event_at_the_step_start(fmu):
    d = Driven(fmu("CsEvents.InputWhen", 2), "cs", tolerance=1e-8)
    u = [0, 0, 1, 1, 0, 1, 0.7, 0.2, 0.2, 0.9]    # rising across 0.5 at steps 2, 5 and 9
    counts = []
    for k, uk in enumerate(u):
        d.set("u", uk)
        d.fmu.doStep(k * 0.1, 0.1)
        counts.append(d.get(["n"])[0])
    x = d.get(["x"])[0]
    d.free()
    assert counts == [0, 0, 1, 1, 1, 2, 2, 2, 2, 3]
    assert x == pytest.approx(1.0, abs=1e-12)       # the event left the continuous state alone


@pytest.mark.parametrize("h", [0.05, 0.03])
@pytest.mark.parametrize("tolerance", [1e-6, 1e-10])
def test_a_time_switch_at_a_communication_point_is_crossed_at_a_tight_tolerance(fmu, h, tolerance):
    """Derivatives that jump at t = 0.1. When relations were read as written between events, the
    Dormand-Prince steps ending at 0.1 saw the jump in their last stage and were rejected ever smaller
    (at 1e-10 the step never ended: 10^6 steps, fmi2Error); held at their values since the last event,
    the step reaches 0.1 and the event follows there."""
    def rhs(r):
        return lambda t, s: [(4 * (r - s[0] + s[1]) - s[0]) / 0.2, (r - s[0]) / 0.5]
    before = solve_ivp(rhs(0.0), (0, 0.1), [0, 0], rtol=1e-12, atol=1e-14)
    after = solve_ivp(rhs(1.0), (0.1, 1), before.y[:, -1], rtol=1e-12, atol=1e-14, dense_output=True)
    d = Driven(fmu("CsEvents.StepAtPoint", 2), "cs", tolerance=tolerance)
    n = round(1 / h)
    y = [d.get(["y"])[0]]
    for k in range(n):
        d.fmu.doStep(k * h, h)
        y.append(d.get(["y"])[0])
    d.free()
    t = np.arange(n + 1) * h
    want = np.where(t <= 0.1, 0.0, after.sol(np.maximum(t, 0.1))[0])
    assert np.max(np.abs(np.array(y) - want)) < 1e3 * tolerance
