"""Write the reference results of the StabilizedPlatform systems (run: python tests/modelica/make_references.py).

PitchAxis: the independent implementation (reference_models.py), inputs as a Co-Simulation FMU
sees them over a 1 ms step: held, except an input ``u`` with a derivative input ``der(u)``, which
is extrapolated with it (``theta_b`` and ``der(theta_b)``).  ThreeAxisPlatform: the front-end interpretation of the
Modelica equations (validated by the energy / invariant tests).  AircraftDisturbance: gust
outputs for seeded held noise, computed by exact ZOH discretization of the (linear) filters.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy import signal

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference_models as ref  # noqa: E402
from fmus.input_derivatives import companion_name  # noqa: E402
import sp_frontend as fe  # noqa: E402

OUT = fe.LIBRARY / "Resources" / "Reference"


def extrapolated(u_k, t_k):
    """The inputs inside the step from ``t_k``: ``u_k`` held, each ``u`` with a ``der(u)`` moving with it."""
    def at(t):
        return {n: x + u_k[companion_name(n)] * (t - t_k) if companion_name(n) in u_k else x for n, x in u_k.items()}
    return at


def write(name, t, cols, kind):
    OUT.mkdir(parents=True, exist_ok=True)
    header = ",".join(['"time"'] + [f'"{c}"' for c in cols])
    data = np.column_stack([t] + [cols[c] for c in cols])
    np.savetxt(OUT / f"{name}_{kind}.csv", data, delimiter=",", header=header, comments="", fmt="%.12g")


def pitch(h=0.001, T=5.0):
    t = np.round(np.arange(0, T + h / 2, h), 9)
    u = [ref.pitch_scenario(ti) for ti in t]
    write("PitchAxis", t, {k: np.array([ui[k] for ui in u]) for k in u[0]}, "in")
    from scipy.integrate import solve_ivp

    phi0 = np.radians(-5.0)
    x = ref.pitch_start(u[0], phi0)
    outs = [ref.pitch_rhs(t[0], x, u[0])[1]]
    for k in range(len(t) - 1):                   # exact per step
        inputs = extrapolated(u[k], t[k])
        sol = solve_ivp(lambda tt, xx: ref.pitch_rhs(tt, xx, inputs(tt))[0], (t[k], t[k + 1]), x,
                        method="LSODA", rtol=1e-10, atol=1e-12)
        x = sol.y[:, -1]
        # outputs at the end of a step still see the inputs of that step (what a master reads
        # after doStep, before it sets the next inputs)
        outs.append(ref.pitch_rhs(t[k + 1], x, inputs(t[k + 1]))[1])
    names = ["theta", "w", "i_m", "f_x", "f_z", "w_gyro", "phi_enc"]
    write("PitchAxis", t, {n: np.array([o[n] for o in outs]) for n in names}, "ref")
    (OUT / "PitchAxis_ref.opt").write_text("StartTime,0\nStopTime,5\nStepSize,0.001\nRelTol,1e-6\nphi0,-0.0872664626\n")


def three_axis(T=2.0):
    par = {"roll0": 0.1, "pitch0": -0.05, "azimuth0": 0.3}
    ev = fe.Evaluator("StabilizedPlatform.Systems.ThreeAxisPlatform", parameters={**par, **ref.ROLL_NO_STOP})
    t = np.linspace(0, T, 41)
    names = ["rollGimbal.gamma", "pitchGimbal.gamma", "azimuthGimbal.gamma", "roll", "pitch", "f[1]", "f[3]"]
    _, _, y = ev.simulate(T, t_eval=t, outputs=names, rtol=1e-10, atol=1e-12)
    write("ThreeAxisPlatform", t, y, "ref")
    (OUT / "ThreeAxisPlatform_ref.opt").write_text(
        "StartTime,0\nStopTime,2\nStepSize,0.001\nRelTol,1e-6\n" + "".join(f"{k},{v}\n" for k, v in par.items()))


def disturbance(h=0.01, T=60.0):
    ev = fe.Evaluator("StabilizedPlatform.Systems.AircraftDisturbance", parameters={"h_noise": h})
    ins = ["n_u", "n_v", "n_w", "n_p"]
    outs = ["u_g", "v_g", "w_g", "p_g", "q_g", "r_g"]
    A, B, C, D = ev.linearize(outs, ins)
    t = np.round(np.arange(0, T + h / 2, h), 9)
    n = np.random.default_rng(12345).standard_normal((len(t), 4))
    write("AircraftDisturbance", t, {k: n[:, i] for i, k in enumerate(ins)}, "in")
    _, y, _ = signal.dlsim(signal.cont2discrete((A, B, C, D), h, method="zoh")[:4] + (h,), n)
    write("AircraftDisturbance", t, {k: y[:, i] for i, k in enumerate(outs)}, "ref")
    (OUT / "AircraftDisturbance_ref.opt").write_text("StartTime,0\nStopTime,60\nStepSize,0.01\nRelTol,1e-6\nh_noise,0.01\n")


if __name__ == "__main__":
    pitch(); three_axis(); disturbance()
