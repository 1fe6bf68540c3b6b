"""FMU trajectories against scipy on hand-derived equations (1e-6 relative), ME and CS, FMI 2 and 3."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tests.fmus.drive import simulate_cs, simulate_me

G = 9.80665
PITCH = dict(R=2.0, L=0.004, k=1.2, J=0.8, d=0.05, tc=0.3, ws=0.01, m=40.0, l=0.002, r=0.15, phi0=0.0873)
REL = 1e-6  # the bound; both sides integrate at rtol <= 1e-10


def V(t):
    return 3.0 * np.sin(2 * np.pi * t)


def TAU(t):
    return 0.2 * np.cos(3 * t)


def pitch_rhs(p):
    def rhs(t, s, v, tau):
        i, phi, w = s
        di = (v - p["R"] * i - p["k"] * w) / p["L"]
        dw = (p["k"] * i - p["d"] * w - p["tc"] * np.tanh(w / p["ws"]) - p["m"] * G * p["l"] * np.sin(phi) + tau) / p["J"]
        return [di, w, dw]
    return rhs


def pitch_outputs(p, t, s, v, tau):
    rhs = pitch_rhs(p)
    dw = rhs(t, s, v, tau)[2]
    return [s[1], G * np.sin(s[1]) + p["r"] * dw, s[0]]


def relerr(y, ref):
    return np.max(np.abs(y - ref), axis=0) / np.maximum(np.max(np.abs(ref), axis=0), 1e-12)


OUT = ["angle", "f", "motor.i"]


def reference_continuous(p, t_eval, x0):
    rhs = pitch_rhs(p)
    sol = solve_ivp(lambda t, s: rhs(t, s, V(t), TAU(t)), (0, t_eval[-1]), x0, method="Radau", rtol=1e-12,
                    atol=1e-14, t_eval=t_eval, dense_output=False)
    return np.array([pitch_outputs(p, t, s, V(t), TAU(t)) for t, s in zip(sol.t, sol.y.T)])


def reference_zoh(p, h, n, x0):
    rhs = pitch_rhs(p)
    s, rows = np.array(x0, float), []
    rows.append(pitch_outputs(p, 0.0, s, V(0.0), TAU(0.0)))
    for k in range(n):
        t = k * h
        v, tau = V(t), TAU(t)
        s = solve_ivp(lambda tt, ss: rhs(tt, ss, v, tau), (t, t + h), s, method="Radau", rtol=1e-12, atol=1e-14).y[:, -1]
        rows.append(pitch_outputs(p, t + h, s, v, tau))  # outputs use the inputs held over the step
    return np.array(rows)


@pytest.mark.parametrize("fmi", [2, 3])
def test_pitch_axis_model_exchange_matches_scipy(fmu, fmi):
    path = fmu("PitchTest.Axis", fmi)
    t_eval = np.linspace(0, 1.0, 101)
    t, y = simulate_me(path, 1.0, OUT, lambda t: {"V": V(t), "tau_d": TAU(t)}, t_eval=t_eval)
    ref = reference_continuous(PITCH, t_eval, [0.0, PITCH["phi0"], 0.0])
    assert np.all(relerr(y, ref) < REL), relerr(y, ref)


@pytest.mark.parametrize("fmi", [2, 3])
def test_pitch_axis_co_simulation_matches_scipy(fmu, fmi):
    path = fmu("PitchTest.Axis", fmi)
    h, n = 1e-3, 300
    # FMU outputs after a step are computed with the inputs of that step (still set), like the reference.
    t, y = simulate_cs(path, n * h, h, OUT, lambda t: {"V": V(t), "tau_d": TAU(t)}, tolerance=1e-10)
    ref = reference_zoh(PITCH, h, n, [0.0, PITCH["phi0"], 0.0])
    assert np.all(relerr(y[1:], ref[1:]) < REL), relerr(y[1:], ref[1:])


def test_parameters_and_state_starts_change_the_result_as_the_reference_says(fmu):
    path = fmu("PitchTest.Axis", 2)
    changed = {**PITCH, "J": 1.6, "R": 3.0, "phi0": -0.05}
    starts = {"frame.J": 1.6, "motor.R": 3.0, "frame.phi0": -0.05, "frame.w": 0.3}
    t_eval = np.linspace(0, 1.0, 51)
    _, y = simulate_me(path, 1.0, OUT, lambda t: {"V": V(t), "tau_d": TAU(t)}, start_values=starts, t_eval=t_eval)
    ref = reference_continuous(changed, t_eval, [0.0, -0.05, 0.3])  # phi start follows phi0 (parameter-bound)
    assert np.all(relerr(y, ref) < REL), relerr(y, ref)
    default = reference_continuous(PITCH, t_eval, [0.0, PITCH["phi0"], 0.0])
    assert np.max(np.abs(y[:, 0] - default[:, 0])) > 0.05  # the change is visible, not a no-op


def test_state_start_set_explicitly_wins_over_its_parameter_binding(fmu):
    path = fmu("PitchTest.Axis", 2)
    _, y = simulate_me(path, 0.1, ["angle"], lambda t: {"V": 0.0, "tau_d": 0.0},
                       start_values={"frame.phi0": 0.3, "frame.phi": 0.01}, t_eval=np.array([0.0]))
    assert y[0, 0] == pytest.approx(0.01, abs=1e-15)


@pytest.mark.parametrize("kind", ["me", "cs"])
def test_gear_index_reduction_matches_the_reduced_inertia(fmu, kind):
    J1, J2, ratio, d = 0.2, 1.5, 4.0, 0.8
    Jeq, deq = J1 + J2 / ratio**2, d / ratio**2

    def tau(t):
        return np.sin(t)

    def w2(t_eval):
        sol = solve_ivp(lambda t, s: [(tau(t) - deq * s[0]) / Jeq], (0, t_eval[-1]), [0.0], method="Radau",
                        rtol=1e-12, atol=1e-14, t_eval=t_eval)
        return sol.y[0] / ratio

    path = fmu("Loops.Gear", 2)
    if kind == "me":
        t, y = simulate_me(path, 2.0, ["w2"], lambda t: {"tau": tau(t)}, t_eval=np.linspace(0, 2, 41))
        ref = w2(t)
    else:
        h, n = 1e-3, 1000
        t, y = simulate_cs(path, n * h, h, ["w2"], lambda t: {"tau": tau(t)})
        s, ref = 0.0, [0.0]
        for k in range(n):
            u = tau(k * h)
            s = solve_ivp(lambda tt, ss: [(u - deq * ss[0]) / Jeq], (k * h, (k + 1) * h), [s], rtol=1e-12, atol=1e-14).y[0, -1]
            ref.append(s / ratio)
        ref = np.array(ref)
    assert relerr(y[:, 0:1], ref[:, None])[0] < REL


def test_linear_loop_is_solved_exactly(fmu):
    t, y = simulate_me(fmu("Loops.LinearLoop", 2), 2.0, ["x", "a", "b"], t_eval=np.linspace(0, 2, 41))
    sol = solve_ivp(lambda t, s: [-2 * (2 * s[0] + np.sin(t)) / 3], (0, 2), [1.0], rtol=1e-12, atol=1e-14, t_eval=t)
    a = (2 * sol.y[0] + np.sin(t)) / 3
    ref = np.column_stack([sol.y[0], a, sol.y[0] - a])
    assert np.all(relerr(y, ref) < REL)


@pytest.mark.parametrize("fmi", [2, 3])
def test_nonlinear_loop_matches_a_bracketing_root_finder(fmu, fmi):
    def z_of(x):
        return brentq(lambda z: z**3 + z - x, -10, 10, xtol=1e-15)

    u = lambda t: 0.5 * np.sin(2 * t)  # noqa: E731
    t, y = simulate_me(fmu("Loops.NonlinearLoop", fmi), 2.0, ["x", "z"], lambda t: {"u": u(t)}, t_eval=np.linspace(0, 2, 41))
    sol = solve_ivp(lambda t, s: [-z_of(s[0] + u(t))], (0, 2), [1.0], rtol=1e-12, atol=1e-14, t_eval=t)
    ref = np.column_stack([sol.y[0], [z_of(x + u(tt)) for tt, x in zip(t, sol.y[0])]])
    assert np.all(relerr(y, ref) < REL)


def test_arrays_and_sum_match_the_analytic_solution(fmu):
    a, u, x0 = np.array([1.0, 2.0, 3.0]), 0.4, 1.0
    t, y = simulate_cs(fmu("Loops.Arrays", 2), 2.0, 0.01, ["x[1]", "x[2]", "x[3]", "s"], lambda t: {"u": u})
    x = u / a + (x0 - u / a) * np.exp(-np.outer(t, a))
    ref = np.column_stack([x, x.sum(axis=1)])
    assert np.all(relerr(y, ref) < REL)


def test_array_parameter_can_be_set(fmu):
    t, y = simulate_cs(fmu("Loops.Arrays", 2), 1.0, 0.01, ["x[2]"], lambda t: {"u": 0.0},
                       start_values={"a[2]": 5.0, "x0": 2.0})
    assert y[-1, 0] == pytest.approx(2.0 * np.exp(-5.0), rel=1e-7)


def test_initial_equations_are_honoured(fmu):
    from tests.fmus.drive import Driven
    d = Driven(fmu("Loops.InitSteady", 2), "cs", {"u": 1.7}, 1e-10)
    x, v, dv = d.get(["x", "v", "der(v)"])
    assert (x, v) == (pytest.approx(1.7, abs=1e-10), pytest.approx(0.0, abs=1e-12))
    assert dv == pytest.approx(0.0, abs=1e-9)
    d.free()


def test_stiff_motor_switches_to_rosenbrock_and_stays_accurate(fmu):
    """L = 1 µH makes the current 1e5 times faster than the frame: explicit steps would crawl."""
    from tests.fmus.drive import Driven

    stiff = {**PITCH, "L": 1e-6}
    messages = []
    d = Driven(fmu("PitchTest.Axis", 2), "cs", {"motor.L": 1e-6}, tolerance=1e-6, log=messages)
    h, n = 0.01, 50
    rows = []
    for k in range(n):
        d.set("V", V(k * h))
        d.set("tau_d", TAU(k * h))
        d.fmu.doStep(k * h, h)
        rows.append(d.get(OUT))
    d.free()
    ref = reference_zoh(stiff, h, n, [0.0, PITCH["phi0"], 0.0])[1:]
    err = relerr(np.array(rows), ref)
    assert np.all(err < 1e-3), err  # rtol 1e-6 per step, a 2nd-order method: loose but meaningful
    assert any("switching to the Rosenbrock method" in text for _, text in messages), messages
