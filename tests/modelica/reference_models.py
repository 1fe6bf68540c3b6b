"""Independent implementations of the StabilizedPlatform systems' equations (hand-derived, numpy).

Written from the physics in docs/modelica/*.md, not from the Modelica source: used to check the
Modelica models (through the front end and through the FMUs) and to make the reference results.
"""

from __future__ import annotations

import numpy as np

G = 9.80665

PITCH_DEFAULTS = dict(
    R=4.0, L=0.004, kt=1.2, ke=1.2, J=2.0, m=50.0, x_cg=0.0, z_cg=0.001, d=0.5, tau_c=0.3,
    tau_s=0.4, w_s=0.01, w_eps=0.002, r1=0.05, r3=-0.10, N_acc=9.80665e-4, K_b=5.6e-5,
    N_gyro=5.8e-5, q_enc=2.26893e-5, sigma_pos=1.3963e-4, h=0.001,
)

# PitchAxis parameters under which its equations are the ones implemented here: the smooth friction
# law (the stuck state needs events) and the end stops out of the way (c = 0: no contact torque).
SMOOTH_NO_STOPS = {"bearing.stickSlip": False, "stop.c": 0.0, "stop.d": 0.0}
# The ThreeAxisPlatform reference starts the roll gimbal at 0.1 rad, past its 5 deg stop: disabled the same way.
ROLL_NO_STOP = {"stopRoll.c": 0.0, "stopRoll.d": 0.0}


def pitch_scenario(t):
    """Deterministic inputs exercising every PitchAxis input (base motion consistent in angle and rate)."""
    A, W = np.radians(2.0), 1.3
    return {
        "u": 3.0 * np.sin(1.1 * t) + 0.5, "tau_d": 0.2 * np.sin(0.7 * t),
        "theta_b": A * np.sin(W * t), "der(theta_b)": A * W * np.cos(W * t),
        "ax_b": 0.4 * np.sin(2.3 * t), "az_b": 0.3 * np.cos(1.7 * t),
        "n_ax": np.sin(5.0 * t), "n_az": np.cos(4.0 * t), "n_bx": 0.5, "n_bz": -0.5,
        "n_gyro": np.sin(3.0 * t), "n_enc": np.cos(2.0 * t), "n_pos": np.sin(6.0 * t),
    }


def pitch_start(u0, phi0=0.0, w0=0.0):
    """Initial states [i, theta, w, b_x, b_z] of a frame at gimbal angle ``phi0`` and rate ``w0`` on the base ``u0``."""
    return np.array([0.0, u0["theta_b"] + phi0, u0["der(theta_b)"] + w0, 0.0, 0.0])


def pitch_rhs(t, x, u, p=PITCH_DEFAULTS):
    """States x = [i, theta, w, b_x, b_z] (absolute angle and rate of the frame); returns (dx, outputs)."""
    i, theta, w, bx, bz = x
    phi = theta - u["theta_b"]                  # motor, bearing and encoder see the motion relative to the base
    w_rel = w - u["der(theta_b)"]
    tau_m = p["kt"] * i
    di = (u["u"] - p["R"] * i - p["ke"] * w_rel) / p["L"]
    stribeck = p["tau_c"] + (p["tau_s"] - p["tau_c"]) * np.exp(-(w_rel / p["w_s"]) ** 2)
    tau_f = p["d"] * w_rel + stribeck * np.tanh(w_rel / p["w_eps"])
    ax = np.cos(phi) * u["ax_b"] - np.sin(phi) * u["az_b"]      # base acceleration in frame axes
    az = np.sin(phi) * u["ax_b"] + np.cos(phi) * u["az_b"]
    tau_g = -p["m"] * G * (p["z_cg"] * np.sin(theta) + p["x_cg"] * np.cos(theta))
    tau_a = -p["m"] * (p["z_cg"] * ax - p["x_cg"] * az)
    dw = (tau_m - tau_f + tau_g + tau_a + u["tau_d"]) / p["J"]    # J * absolute angular acceleration
    s = 1.0 / np.sqrt(p["h"])
    fx = ax + G * np.sin(theta) + dw * p["r3"] - w**2 * p["r1"]
    fz = az - G * np.cos(theta) - dw * p["r1"] - w**2 * p["r3"]
    f_x = fx + bx + p["N_acc"] * s * u["n_ax"]
    f_z = fz + bz + p["N_acc"] * s * u["n_az"]
    out = {
        "theta": theta, "w": w, "i_m": i, "f_x": f_x, "f_z": f_z,
        "theta_acc": np.arctan2(f_x, -f_z),
        "w_gyro": w + p["N_gyro"] * s * u["n_gyro"],
        "phi_enc": phi + p["q_enc"] / np.sqrt(12) * u["n_enc"],
        "theta_pos": theta + p["sigma_pos"] * u["n_pos"],
    }
    dx = np.array([di, w, dw, p["K_b"] * s * u["n_bx"], p["K_b"] * s * u["n_bz"]])
    return dx, out


def simulate_pitch(t_eval, phi0=0.0, inputs=pitch_scenario, rtol=1e-10, atol=1e-12):
    """Outputs of :func:`pitch_rhs` at ``t_eval``, started at rest relative to the base at gimbal angle ``phi0``."""
    from scipy.integrate import solve_ivp

    x0 = pitch_start(inputs(t_eval[0]), phi0)
    sol = solve_ivp(lambda t, x: pitch_rhs(t, x, inputs(t))[0], (t_eval[0], t_eval[-1]), x0,
                    method="LSODA", t_eval=t_eval, rtol=rtol, atol=atol)
    assert sol.success, sol.message
    outs = [pitch_rhs(t, x, inputs(t))[1] for t, x in zip(sol.t, sol.y.T)]
    return {k: np.array([o[k] for o in outs]) for k in outs[0]}


# ---- Dryden (MIL-F-8785C, low altitude) ------------------------------------------------------

def dryden_scales(h_m, W20, V):
    """sigma and L for h < 1000 ft; formulas in feet (lengths scale linearly, so metres in/out)."""
    h_ft = h_m / 0.3048
    a = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * W20
    return dict(L_w=h_m, L_u=h_m / a**1.2, L_v=h_m / a**1.2, sigma_w=sigma_w,
                sigma_u=sigma_w / a**0.4, sigma_v=sigma_w / a**0.4)


def dryden_phi(omega, kind, sigma, L, V, b=None, L_w=None, sigma_w=None):
    """One-sided PSD in rad/s: integral over omega in [0, inf) = variance."""
    x = L * omega / V if L is not None else None
    if kind == "u":
        return sigma**2 * 2 * L / (np.pi * V) / (1 + x**2)
    if kind in ("v", "w"):
        return sigma**2 * L / (np.pi * V) * (1 + 3 * x**2) / (1 + x**2) ** 2
    if kind == "p":
        return sigma_w**2 * 0.8 / V * (np.pi / (4 * b)) ** (1 / 3) / L_w ** (2 / 3) / (1 + (4 * b * omega / (np.pi * V)) ** 2)
    raise ValueError(kind)
