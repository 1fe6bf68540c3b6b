"""Physics of the StabilizedPlatform components and systems, run through the `modelica` front end.

The Modelica equations are executed by `sp_frontend.Evaluator` (an interpreter of the causalized
system, independent of the `fmus` compiler) and compared with analytic results.  Tolerances:
the ODEs are integrated at rtol 1e-10, so deterministic checks use 1e-6 relative unless a
modelling approximation (stated at the check) is larger.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ellipk

import sp_frontend as fe

G = 9.80665
PITCH = "StabilizedPlatform.Systems.PitchAxis"
THREE = "StabilizedPlatform.Systems.ThreeAxisPlatform"

BENCH = """
model MotorBench "motor -> (gear) -> load inertia with viscous friction"
  parameter Real V(unit="V") = 24 "Supply voltage";
  StabilizedPlatform.Sources.SignalVoltage amp "Amplifier";
  StabilizedPlatform.Components.Ground ground "Ground";
  StabilizedPlatform.Components.TorqueMotor motor "Motor";
  StabilizedPlatform.Components.Fixed fixed "Base";
  StabilizedPlatform.Components.Transmission gear(ratio=10, eta=0.8) "Gear";
  StabilizedPlatform.Components.Inertia load(J=0.5) "Load";
  StabilizedPlatform.Components.BearingFriction damper(d=0.2, tau_c=0, tau_s=0) "Viscous load";
equation
  amp.v_in = V;
  connect(amp.p, motor.p);
  connect(motor.n, amp.n);
  connect(amp.n, ground.p);
  connect(motor.support, fixed.flange);
  connect(motor.flange, gear.flange_a);
  connect(gear.flange_b, load.flange_a);
  connect(damper.flange_a, fixed.flange);
  connect(damper.flange_b, load.flange_b);
end MotorBench;

model DirectBench "motor -> load inertia with viscous friction"
  parameter Real V(unit="V") = 24 "Supply voltage";
  StabilizedPlatform.Sources.SignalVoltage amp "Amplifier";
  StabilizedPlatform.Components.Ground ground "Ground";
  StabilizedPlatform.Components.TorqueMotor motor "Motor";
  StabilizedPlatform.Components.Fixed fixed "Base";
  StabilizedPlatform.Components.Inertia load(J=0.5) "Load";
  StabilizedPlatform.Components.BearingFriction damper(d=0.2, tau_c=0, tau_s=0) "Viscous load";
equation
  amp.v_in = V;
  connect(amp.p, motor.p);
  connect(motor.n, amp.n);
  connect(amp.n, ground.p);
  connect(motor.support, fixed.flange);
  connect(motor.flange, load.flange_a);
  connect(damper.flange_a, fixed.flange);
  connect(damper.flange_b, load.flange_b);
end DirectBench;

model StallBench "motor with its rotor locked"
  parameter Real V(unit="V") = 24 "Supply voltage";
  StabilizedPlatform.Sources.SignalVoltage amp "Amplifier";
  StabilizedPlatform.Components.Ground ground "Ground";
  StabilizedPlatform.Components.TorqueMotor motor "Motor";
  StabilizedPlatform.Components.Fixed fixed "Stator mount";
  StabilizedPlatform.Components.Fixed lock "Rotor lock";
equation
  amp.v_in = V;
  connect(amp.p, motor.p);
  connect(motor.n, amp.n);
  connect(amp.n, ground.p);
  connect(motor.support, fixed.flange);
  connect(motor.flange, lock.flange);
end StallBench;

model CoastBench "inertia coasting down against Coulomb friction"
  StabilizedPlatform.Components.Fixed fixed "Base";
  StabilizedPlatform.Components.Inertia body(J=0.5, w_start=1.0) "Body";
  StabilizedPlatform.Components.BearingFriction bearing(d=0, tau_c=0.3, tau_s=0.3) "Bearing";
equation
  connect(bearing.flange_a, fixed.flange);
  connect(bearing.flange_b, body.flange_a);
end CoastBench;
"""


def test_motor_steady_speed_matches_analytic():
    ev = fe.Evaluator("DirectBench", BENCH)
    R, kt, ke, d, V, J = 4.0, 1.2, 1.2, 0.2, 24.0, 0.5
    w_ss = kt * V / (R * d + kt * ke)
    tau_m = J * R / (R * d + kt * ke)          # mechanical time constant, 0.89 s
    t, X, y = ev.simulate(20 * tau_m, outputs=["load.w", "motor.i"], t_eval=[20 * tau_m])
    assert y["load.w"][-1] == pytest.approx(w_ss, rel=1e-6)   # e^-20 of the transient is left
    assert y["motor.i"][-1] == pytest.approx(d * w_ss / kt, rel=1e-6)


def test_motor_stall_torque_and_electrical_time_constant():
    ev = fe.Evaluator("StallBench", BENCH)
    R, L, kt, V = 4.0, 0.004, 1.2, 24.0
    t, X, y = ev.simulate(30 * L / R, outputs=["motor.i", "lock.flange.tau", "motor.tau"],
                          t_eval=[L / R, 30 * L / R])
    assert y["motor.i"][0] == pytest.approx(V / R * (1 - np.exp(-1)), rel=1e-6)
    assert y["motor.tau"][-1] == pytest.approx(kt * V / R, rel=1e-6)       # 7.2 N.m stall torque
    assert y["lock.flange.tau"][-1] == pytest.approx(kt * V / R, rel=1e-6)  # reaction on the lock


def test_gear_ratio_and_efficiency_in_steady_state():
    ev = fe.Evaluator("MotorBench", BENCH)
    R, kt, ke, d, V, n, eta = 4.0, 1.2, 1.2, 0.2, 24.0, 10.0, 0.8
    w_b = eta * n * kt * V / (R * d + eta * n * n * kt * ke)
    t, X, y = ev.simulate(2.0, outputs=["load.w", "motor.w", "motor.tau"], t_eval=[2.0])
    assert y["load.w"][-1] == pytest.approx(w_b, rel=1e-6)
    assert y["motor.w"][-1] == pytest.approx(n * w_b, rel=1e-9)
    p_load = d * y["load.w"][-1] ** 2
    p_motor = y["motor.tau"][-1] * y["motor.w"][-1]
    # tanh(w_b/w_eps) = tanh(990) = 1 exactly in double precision
    assert p_load / p_motor == pytest.approx(eta, rel=1e-6)


def test_coulomb_friction_coast_down():
    ev = fe.Evaluator("CoastBench", BENCH)
    J, w0, tau_c, w1 = 0.5, 1.0, 0.3, 0.05
    t1 = J * (w0 - w1) / tau_c          # constant deceleration while tanh(w/w_eps) = 1 (w > 25 w_eps)
    t, X, y = ev.simulate(t1, outputs=["body.w"], t_eval=[t1])
    assert y["body.w"][-1] == pytest.approx(w1, abs=1e-8)


def _free_frame(**extra):
    p = {"motor.k_t": 0.0, "bearing.d": 0.0, "bearing.tau_c": 0.0, "bearing.tau_s": 0.0, "stop.c": 0.0, "stop.d": 0.0}
    p.update(extra)
    return fe.Evaluator(PITCH, parameters=p)


@pytest.mark.parametrize("amplitude_deg", [1.0, 5.0])
def test_free_pitch_frame_with_imbalance_oscillates_at_predicted_frequency(amplitude_deg):
    J, m, l = 2.0, 50.0, 0.01
    th0 = np.radians(amplitude_deg)
    ev = _free_frame(**{"frame.z_cg": l, "phi0": th0})
    # exact pendulum period: T = 4 sqrt(J/(m g l)) K(sin^2(th0/2))
    T = 4 * np.sqrt(J / (m * G * l)) * ellipk(np.sin(th0 / 2) ** 2)
    tt = np.arange(0, 4.2 * T, 1e-3)
    t, X, y = ev.simulate(tt[-1], t_eval=tt, outputs=["theta"])
    th = y["theta"]
    idx = np.where((th[:-1] > 0) & (th[1:] <= 0))[0]
    crossings = t[idx] + (t[idx + 1] - t[idx]) * th[idx] / (th[idx] - th[idx + 1])
    periods = np.diff(crossings)
    assert len(periods) >= 3
    # linear interpolation at a zero crossing, where theta'' = 0: error << 1e-6 T
    np.testing.assert_allclose(periods, T, rtol=1e-6)
    assert np.max(np.abs(th)) == pytest.approx(th0, rel=1e-6)


def test_accelerometer_reads_gravity_only_with_still_base_and_level_frame():
    ev = fe.Evaluator(PITCH)
    v = ev.values(0.0, ev.start(), {})
    assert v["f_x"] == pytest.approx(0.0, abs=1e-12)
    assert v["f_z"] == pytest.approx(-G, rel=1e-12)
    assert v["theta_acc"] == pytest.approx(0.0, abs=1e-12)
    ev3 = fe.Evaluator(THREE)
    v3 = ev3.values(0.0, ev3.start(), {})
    np.testing.assert_allclose([v3["f[1]"], v3["f[2]"], v3["f[3]"]], [0, 0, -G], atol=1e-12)


def test_constant_base_tilt_seen_by_accelerometer_not_by_encoder():
    tilt = np.radians(3.0)
    ev = fe.Evaluator(PITCH, parameters={"frame.z_cg": 0.0})  # balanced frame: nothing moves it
    t, X, y = ev.simulate(3.0, u=lambda t: {"theta_b": tilt}, t_eval=np.linspace(0, 3, 7),
                          outputs=["phi_enc", "f_x", "f_z", "theta_acc", "theta"])
    np.testing.assert_allclose(y["phi_enc"], 0.0, atol=1e-12)
    np.testing.assert_allclose(y["f_x"], G * np.sin(tilt), rtol=1e-10)
    np.testing.assert_allclose(y["f_z"], -G * np.cos(tilt), rtol=1e-10)
    np.testing.assert_allclose(y["theta_acc"], tilt, rtol=1e-10)
    np.testing.assert_allclose(y["theta"], tilt, rtol=1e-10)


def test_three_axis_base_tilt_and_lever_arm():
    p = {f"{g}Gimbal.{c}": 0.0 for g in ("roll", "pitch", "azimuth") for c in ("rx", "ry", "rz")}
    ev = fe.Evaluator(THREE, parameters=p)       # balanced gimbals
    rr = np.array([0.05, 0.05, -0.10])          # accelerometer lever arm (ThreeAxisPlatform.acc)
    # (a) base rolled 2 deg and pitched 3 deg, still: accelerometer sees the tilt, encoders do not
    phi, th = np.radians(2.0), np.radians(3.0)
    v = ev.values(0.0, ev.start(), {"phi_b": phi, "theta_b": th})
    dn = np.array([-np.sin(th), np.sin(phi) * np.cos(th), np.cos(phi) * np.cos(th)])
    np.testing.assert_allclose([v["f[1]"], v["f[2]"], v["f[3]"]], -G * dn, atol=1e-12)
    assert v["roll"] == pytest.approx(phi, abs=1e-12)
    assert v["pitch"] == pytest.approx(th, abs=1e-12)
    np.testing.assert_allclose([v["enc[1]"], v["enc[2]"], v["enc[3]"]], 0.0, atol=1e-15)
    # (b) level base turning at 0.5 rad/s about z, a principal axis of every gimbal: no gimbal
    # acceleration, and the accelerometer adds the centripetal term w x (w x r)
    w_b = np.array([0.0, 0.0, 0.5])
    v = ev.values(0.0, ev.start(), {"r_b": w_b[2]})
    for g in ("roll", "pitch", "azimuth"):
        assert v[f"{g}Gimbal.gdd"] == pytest.approx(0.0, abs=1e-12)
    f_expected = np.array([0, 0, -G]) + np.cross(w_b, np.cross(w_b, rr))
    np.testing.assert_allclose([v["f[1]"], v["f[2]"], v["f[3]"]], f_expected, atol=1e-12)


def _three_axis_free(**extra):
    p = {"stopRoll.c": 0.0, "stopRoll.d": 0.0}  # free: the roll stop out of the way too
    for axis in ("Roll", "Pitch", "Azimuth"):
        p[f"motor{axis}.k_t"] = 0.0
        for c in ("d", "tau_c", "tau_s"):
            p[f"bearing{axis}.{c}"] = 0.0
    p.update(extra)
    return fe.Evaluator(THREE, parameters=p)


def _energy(v):
    # kinetic energy of the three bodies and potential of their centres of gravity (z down)
    E = 0.0
    for g in ("roll", "pitch", "azimuth"):
        w = np.array([v[f"{g}Gimbal.w[{i}]"] for i in (1, 2, 3)])
        J = np.diag([v[f"{g}Gimbal.Jxx"], v[f"{g}Gimbal.Jyy"], v[f"{g}Gimbal.Jzz"]])
        dn = np.array([v[f"{g}Gimbal.dn[{i}]"] for i in (1, 2, 3)])
        r = np.array([v[f"{g}Gimbal.{c}"] for c in ("rx", "ry", "rz")])
        E += 0.5 * w @ J @ w - v[f"{g}Gimbal.m"] * G * (dn @ r)
    return E


def test_three_axis_free_gimbals_conserve_energy():
    # still base, no motors, no friction, imbalanced and non-symmetric bodies tumbling together:
    # any error in the kinematic/inertial coupling shows up as an energy drift
    ev = _three_axis_free(**{"rollGimbal.gd0": 0.4, "pitchGimbal.gd0": -0.6, "azimuthGimbal.gd0": 1.0,
                             "roll0": 0.2, "pitch0": -0.3, "azimuth0": 0.5,
                             "rollGimbal.rz": 0.05, "pitchGimbal.rx": 0.03, "azimuthGimbal.ry": 0.04})
    tt = np.linspace(0, 3.0, 7)
    t, X, _ = ev.simulate(3.0, t_eval=tt, rtol=1e-10, atol=1e-12)
    E = np.array([_energy(ev.values(ti, xi, {})) for ti, xi in zip(t, X.T)])
    assert np.ptp(X[ev.states.index("pitchGimbal.gamma")]) > 0.5   # it really moved
    np.testing.assert_allclose(E, E[0], rtol=1e-8)


def test_three_axis_moving_base_keeps_inner_axisymmetric_rate():
    # azimuth body symmetric about its axis, balanced, free: its inertial spin rate is constant
    # whatever the base and outer gimbals do (Euler: Jzz dw3 = (Jxx - Jyy) w1 w2 = 0)
    ev = _three_axis_free(**{"azimuthGimbal.Jxx": 1.6, "azimuthGimbal.Jyy": 1.6, "azimuthGimbal.rz": 0.0,
                             "azimuthGimbal.gd0": 0.3})
    A, W = np.array([0.05, 0.08, 0.03]), np.array([1.3, 2.1, 0.7])

    def u(t):
        ang, rate, acc = A * np.sin(W * t), A * W * np.cos(W * t), -A * W**2 * np.sin(W * t)
        return {"p_b": rate[0], "q_b": rate[1], "r_b": rate[2], "der(p_b)": acc[0], "der(q_b)": acc[1],
                "der(r_b)": acc[2], "phi_b": ang[0], "theta_b": ang[1], "psi_b": ang[2]}

    tt = np.linspace(0, 3.0, 7)
    t, X, y = ev.simulate(3.0, u=u, t_eval=tt, outputs=["azimuthGimbal.w[3]", "rollGimbal.gamma"],
                          rtol=1e-10, atol=1e-12)
    assert np.ptp(y["rollGimbal.gamma"]) > 1e-3      # the outer gimbals are dragged around
    np.testing.assert_allclose(y["azimuthGimbal.w[3]"], y["azimuthGimbal.w[3]"][0], atol=1e-9)
