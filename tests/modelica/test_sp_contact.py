"""Event-driven physics of the PitchAxis FMU (the bearing's stuck state and the end stops) and of the
ThreeAxisPlatform's roll end stops.

The front-end interpreter has no events, so these run the FMU built by `fmus` (Co-Simulation,
1 ms steps, inputs held constant or as a staircase that the master holds exactly) against
independent references: a piecewise scipy integration of the hand-written 1-DOF equations with
its own event functions (rtol 1e-11), and the closed-form Kelvin-Voigt contact.  Frame: J = 2 kg.m2,
m = 50 kg, z_cg = 1 mm; motor R = 4 Ohm, L = 4 mH, k_t = k_e = 1.2; bearing d = 0.5, tau_c = 0.3,
tau_s = 0.4, w_s = 0.01, presliding c_st = 1e5, d_st = 2000; stops at +-5 deg, c = 1e5, d = 200.
ThreeAxisPlatform roll axis: the three bodies' Jxx 1.2 + 0.8 + 1.6 kg.m2 about it (pitch and
azimuth gimbals at zero, where their principal axes line up), motor R = 3 Ohm, k_t = 1.5, the
same bumpers at +-5 deg.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tests.fmus.drive import Driven

G, J, M, Z_CG = 9.80665, 2.0, 50.0, 0.001
R, L, KT = 4.0, 0.004, 1.2
D, TAU_C, TAU_S, W_S, C_ST, D_ST = 0.5, 0.3, 0.4, 0.01, 1e5, 2000.0
LIMIT, C_STOP, D_STOP = np.radians(5.0), 1e5, 200.0
H = 1e-3
NO_STOPS = {"stop.c": 0.0, "stop.d": 0.0}
OUT = ["frame.phi", "frame.w_rel", "bearing.mode", "bearing.tau", "stop.tau"]


def _run(fmu, seconds, start=None, inputs=lambda t: {}, out=OUT):
    """The FMU over ``seconds`` in 1 ms steps; inputs(t) is set before the step from t."""
    d = Driven(fmu, "cs", start, tolerance=1e-8)
    n = int(round(seconds / H))
    rows = [d.get(out)]
    for k in range(n):
        for name, value in inputs(k * H).items():
            d.set(name, value)
        d.fmu.doStep(k * H, H)
        rows.append(d.get(out))
    d.free()
    return np.arange(n + 1) * H, {name: col for name, col in zip(out, np.array(rows).T)}


def _stick_slip_reference(levels, dwell, t_out):
    """[i, phi, w] of the level frame with the motor short-circuited (u = 0) and tau_d a staircase
    (``levels``, each held ``dwell`` s), the bearing stuck/sliding as its law says; stops not hit.
    Returns phi at t_out and the instants the mode changed, with the new mode."""
    def rhs(t, x, mode, phi_st, tau_d):
        i, phi, w = x
        tau_f = (C_ST * (phi - phi_st) + D_ST * w if mode == 0
                 else D * w + mode * (TAU_C + (TAU_S - TAU_C) * np.exp(-(w / W_S) ** 2)))
        return [(-R * i - KT * w) / L, w, (KT * i - tau_f - M * G * Z_CG * np.sin(phi) + tau_d) / J]

    x, mode, phi_st, t = np.zeros(3), 0, 0.0, 0.0
    phi_out, switches = np.full(len(t_out), np.nan), []
    for k, tau_d in enumerate(levels):
        t_end = (k + 1) * dwell
        while t < t_end - 1e-12:
            if mode == 0:
                events = [lambda tt, xx, *a: C_ST * (xx[1] - a[1]) + D_ST * xx[2] - TAU_S,
                          lambda tt, xx, *a: C_ST * (xx[1] - a[1]) + D_ST * xx[2] + TAU_S]
                events[0].direction, events[1].direction = 1, -1
            else:
                events = [lambda tt, xx, *a: xx[2]]
                events[0].direction = -mode
            for e in events:
                e.terminal = True
            sol = solve_ivp(rhs, (t, t_end), x, method="Radau", args=(mode, phi_st, tau_d), events=events,
                            rtol=1e-11, atol=1e-14, dense_output=True)
            t_next = sol.t[-1]
            inside = (t_out >= t) & (t_out <= t_next)
            phi_out[inside] = sol.sol(t_out[inside])[1]
            x, t = sol.y[:, -1], t_next
            if sol.status == 1:
                if mode == 0:
                    mode = 1 if sol.t_events[0].size else -1
                else:
                    mode, phi_st = 0, x[1]
                switches.append((t, mode))
    return phi_out, switches


@pytest.fixture(scope="module")
def pitch(fmus):
    return fmus["PitchAxis"]


def test_frame_below_breakaway_stays_stuck_and_the_smooth_model_creeps(pitch):
    """0.3 N.m (< tau_s) on a frame at rest: it deflects the stuck bearing by tau/(c_st + m g z_cg)
    and stays there; the smooth tanh model, at the same torque, creeps at ~ w_eps * 0.3/0.4."""
    tau_d = 0.3
    t, y = _run(pitch, 3.0, NO_STOPS, lambda t: {"tau_d": tau_d})
    assert np.all(y["bearing.mode"] == 0)
    settled = t > 1.0                                    # d_st/c_st = 20 ms: long settled
    phi_static = tau_d / (C_ST + M * G * Z_CG)           # 3.0e-6 rad
    np.testing.assert_allclose(y["frame.phi"][settled], phi_static, rtol=1e-9)
    assert np.ptp(y["frame.phi"][settled]) < 1e-14       # no creep at all
    assert np.max(np.abs(y["frame.w_rel"][settled])) < 1e-12
    _, smooth = _run(pitch, 3.0, {**NO_STOPS, "bearing.stickSlip": False}, lambda t: {"tau_d": tau_d})
    assert smooth["frame.phi"][-1] > 1e-3                # > 300 times the stuck deflection


def test_breakaway_slide_and_restick_match_the_piecewise_reference(pitch):
    """A staircase of disturbance torques: stuck at 0.35 N.m, breakaway at 0.42, sliding, stuck
    again after the speed reverses, backwards breakaway at -0.45, stuck again: the same modes at
    the same instants (to one 1 ms step) and the same angle (1e-8 rad) as the reference."""
    levels, dwell = [0.35, 0.42, 0.0, -0.2, -0.45, 0.1, 0.1], 0.5
    t, y = _run(pitch, len(levels) * dwell, NO_STOPS, lambda t: {"tau_d": levels[min(int(t / dwell + 1e-9), len(levels) - 1)]})
    phi_ref, switches = _stick_slip_reference(levels, dwell, t)
    assert [m for _, m in switches] == [1, 0, -1, 0]     # the scenario exercises every transition
    assert np.max(np.abs(phi_ref)) < LIMIT               # and stays clear of the stops
    changed = np.flatnonzero(np.diff(y["bearing.mode"])) + 1
    assert [int(m) for m in y["bearing.mode"][changed]] == [m for _, m in switches]
    np.testing.assert_allclose(t[changed], [np.ceil(ts / H - 1e-9) * H for ts, _ in switches], atol=1.01 * H)
    np.testing.assert_allclose(y["frame.phi"], phi_ref, atol=1e-8)
    # stuck, the bearing never held tau_s; just after breakaway it slides at the Stribeck peak tau_s
    assert np.max(np.abs(y["bearing.tau"][y["bearing.mode"] == 0])) < TAU_S
    np.testing.assert_allclose(np.abs(y["bearing.tau"][changed[[0, 2]]]), TAU_S, rtol=0.01)


def _kelvin_voigt(x0, v0, d=D_STOP, J=J):
    """Closed-form contact of the free frame with a bumper (x: penetration >= 0, moving in at v0 >= 0):
    J x'' + d x' + c x = 0 until the bumper's push c x + d x' falls to zero.

    Returns (t_release, x, v) at the release and the deepest penetration."""
    wn, zeta = np.sqrt(C_STOP / J), d / (2 * np.sqrt(C_STOP * J))
    wd = wn * np.sqrt(1 - zeta**2)
    a, b = x0, (v0 + zeta * wn * x0) / wd

    def state(t):
        e, c, s = np.exp(-zeta * wn * t), np.cos(wd * t), np.sin(wd * t)
        x = e * (a * c + b * s)
        v = e * ((b * wd - a * zeta * wn) * c - (a * wd + b * zeta * wn) * s)
        return x, v

    push = lambda t: C_STOP * state(t)[0] + d * state(t)[1]
    grid = np.linspace(1e-9 / wn, 2 * np.pi / wd, 2001)  # push > 0 from the start: its first sign change
    k = np.argmax(np.array([push(g) for g in grid]) <= 0)
    t_rel = brentq(push, grid[k - 1], grid[k])
    t_deep = np.arctan2(b * wd - a * zeta * wn, a * wd + b * zeta * wn) / wd  # where v = 0
    return (t_rel, *state(t_rel), state(t_deep)[0] if 0 <= t_deep <= t_rel else x0)


FREE = {"motor.k_t": 0.0, "bearing.d": 0.0, "bearing.tau_c": 0.0, "bearing.tau_s": 0.0, "frame.z_cg": 0.0}


@pytest.mark.parametrize("d_stop", [D_STOP, 0.0])
def test_impact_rebound_matches_kelvin_voigt_and_creates_no_energy(pitch, d_stop):
    """A free frame (no motor, friction or imbalance) at 0.5 rad/s between the stops: each impact
    returns it at e times its speed, e from the closed-form contact (e = 1 without damping), so the
    kinetic energy falls by e^2 per impact and never rises."""
    w0 = 0.5
    t_rel, _, v_rel, _ = _kelvin_voigt(0.0, w0, d_stop)
    e = -v_rel / w0                                      # 0.54 with the default damping
    t, y = _run(pitch, 1.5, {**FREE, "frame.w0": w0, "stop.d": d_stop})
    w = y["frame.w_rel"]
    free = np.abs(y["stop.tau"]) == 0
    # speeds on the free flights between impacts: w0, -e w0, e^2 w0, ...
    flights = np.split(w[free], np.flatnonzero(np.diff(np.flatnonzero(free)) > 1) + 1)
    assert len(flights) >= 3
    for k, flight in enumerate(flights):
        np.testing.assert_allclose(flight, w0 * (-e) ** k, rtol=1e-6)
    # mechanical energy: kinetic + the bumper spring's while it pushes (released, the massless
    # bumper's rest is lost); the integration at tolerance 1e-8 may move it by ~1e-8 of E0
    pen = np.maximum(np.abs(y["frame.phi"]) - LIMIT, 0) * ~free
    energy = 0.5 * J * w**2 + 0.5 * C_STOP * pen**2
    assert np.all(np.diff(energy) <= 1e-7 * energy[0])
    # contact duration of the first impact: steps with the bumper pushing = t_rel (to a step)
    contact = np.flatnonzero(~free)
    first = contact[: np.argmax(np.diff(contact) > 1) + 1]
    assert abs(len(first) * H - t_rel) <= 1.01 * H
    # the upper bumper pushes (negative torque on the frame = positive element torque), never pulls
    assert np.all(y["stop.tau"][y["frame.phi"] > 0] >= 0) and np.all(y["stop.tau"][y["frame.phi"] < 0] <= 0)


def test_frame_starting_beyond_the_limit_is_pushed_out_as_the_closed_form_says(pitch):
    """Initial contact: released 0.01 deg past the -5 deg stop, the free frame starts in contact and
    leaves at the closed-form speed."""
    x0 = np.radians(0.01)
    t_rel, _, v_rel, _ = _kelvin_voigt(x0, 0.0)
    t, y = _run(pitch, 0.1, {**FREE, "phi0": -LIMIT - x0})
    assert y["stop.tau"][0] == pytest.approx(-C_STOP * x0, rel=1e-9)     # in contact from t = 0
    after = t > t_rel + H
    np.testing.assert_allclose(y["frame.w_rel"][after], -v_rel, rtol=1e-6)


@pytest.mark.parametrize("stick_slip", [False, True])
def test_stop_holds_the_frame_at_the_limit_under_a_constant_motor_torque(pitch, stick_slip):
    """Levelling starts at the -5 deg limit: there, -6 V on the motor (stall torque 1.8 N.m) presses
    the frame into the bumper. At rest the smooth friction holds nothing, so the static deflection
    is (tau_m + m g z_cg sin 5 deg)/c; a stuck bearing may hold up to tau_s of it."""
    u = -6.0
    t, y = _run(pitch, 2.0, {"phi0": -LIMIT, "bearing.stickSlip": stick_slip}, lambda t: {"u": u})
    tau_m = KT * u / R
    phi_eq = brentq(lambda p: C_STOP * (p + LIMIT) - tau_m + M * G * Z_CG * np.sin(p), -2 * LIMIT, 0)
    settled = t > 1.5
    if stick_slip:
        assert np.all(np.abs(y["frame.phi"][settled] - phi_eq) <= TAU_S / C_STOP)
        assert np.ptp(y["frame.phi"][settled]) < 1e-12
    else:
        np.testing.assert_allclose(y["frame.phi"][settled], phi_eq, rtol=1e-9)
    assert y["frame.phi"][-1] < -LIMIT                    # held past the limit, by the bumper


# ---- ThreeAxisPlatform: roll end stops ---------------------------------------------------------

J_ROLL = 1.2 + 0.8 + 1.6
ROLL_OUT = ["rollGimbal.gamma", "rollGimbal.gd", "stopRoll.tau", "pitchGimbal.gamma", "azimuthGimbal.gamma"]
# roll free: no motor, friction or imbalance on any body (the inner gimbals then stay at zero)
ROLL_FREE = {"motorRoll.k_t": 0.0, "bearingRoll.d": 0.0, "bearingRoll.tau_c": 0.0, "bearingRoll.tau_s": 0.0,
             "rollGimbal.rz": 0.0, "pitchGimbal.rz": 0.0, "azimuthGimbal.rz": 0.0}


@pytest.fixture(scope="module")
def three_axis(fmus):
    return fmus["ThreeAxisPlatform"]


def test_roll_impact_rebound_and_penetration_match_kelvin_voigt(three_axis):
    """The free roll gimbal (carrying the others) at 0.5 rad/s between its stops: each impact returns
    it at e times its speed, lasts the closed-form contact time and goes no deeper than the
    closed-form penetration; the inner gimbals do not move."""
    w0 = 0.5
    t_rel, _, v_rel, x_max = _kelvin_voigt(0.0, w0, J=J_ROLL)
    e = -v_rel / w0
    t, y = _run(three_axis, 1.5, {**ROLL_FREE, "rollGimbal.gd0": w0}, out=ROLL_OUT)
    w, gamma = y["rollGimbal.gd"], y["rollGimbal.gamma"]
    free = y["stopRoll.tau"] == 0
    flights = np.split(w[free], np.flatnonzero(np.diff(np.flatnonzero(free)) > 1) + 1)
    assert len(flights) >= 3
    for k, flight in enumerate(flights):
        np.testing.assert_allclose(flight, w0 * (-e) ** k, rtol=1e-6)
    # the first impact, at w0: never past the limit by more than the closed form's deepest point
    # (1e-9 rad of integration error); the 1 ms samples come within 1 % of it
    first = np.flatnonzero(~free)[: np.argmax(np.diff(np.flatnonzero(~free)) > 1) + 1]
    assert abs(len(first) * H - t_rel) <= 1.01 * H
    assert np.max(gamma) - LIMIT <= x_max + 1e-9
    assert np.max(gamma[first]) - LIMIT > 0.99 * x_max
    assert np.max(np.abs(gamma)) - LIMIT <= x_max + 1e-9      # later impacts are slower
    np.testing.assert_array_equal(y["pitchGimbal.gamma"], 0.0)
    np.testing.assert_array_equal(y["azimuthGimbal.gamma"], 0.0)


def test_roll_motor_drives_the_gimbal_into_its_stop_and_the_stop_holds_it(three_axis):
    """+6 V on the roll motor from rest at 0 (stall torque k_t V/R = 3 N.m, smooth friction): the gimbal
    runs into the +5 deg stop and comes to rest at the static deflection, where the bumper balances
    the motor and the bodies' imbalance. On the way it overshoots the limit by no more than a
    bumper spring stopping the impact speed under the motor's full torque allows."""
    u, kt, r = 6.0, 1.5, 3.0
    imbalance = 15 * 0.005 + 12 * 0.001 + 45 * 0.002          # sum of m rz of the three bodies, kg.m
    t, y = _run(three_axis, 3.0, {"bearingRoll.stickSlip": False}, lambda t: {"u_roll": u}, out=ROLL_OUT)
    tau_m = kt * u / r
    gamma_eq = brentq(lambda g: C_STOP * (g - LIMIT) - tau_m + imbalance * G * np.sin(g), LIMIT, 2 * LIMIT)
    np.testing.assert_allclose(y["rollGimbal.gamma"][t > 2.5], gamma_eq, rtol=1e-9)  # first impact at 0.5 s
    v_impact = np.max(y["rollGimbal.gd"][y["rollGimbal.gamma"] <= LIMIT])
    bound = tau_m / C_STOP + np.sqrt((tau_m / C_STOP) ** 2 + J_ROLL * v_impact**2 / C_STOP)
    assert v_impact > 0.1                                     # a real impact, not a creep into contact
    assert np.max(y["rollGimbal.gamma"]) - LIMIT <= bound
    assert np.max(y["rollGimbal.gamma"]) - LIMIT > tau_m / C_STOP  # the impact does dig in deeper
