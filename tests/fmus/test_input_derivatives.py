"""der() of inputs: the companion input der(u), against analytic solutions, in Model Exchange
(the importer sets u and der(u) exactly), in Co-Simulation (u extrapolated with its derivative
inside a step), and supplied by the master through a scenario connection."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from cosim import Connection, Execution, System
from cosim.slaves.factory import open_fmu
from cosim.slaves.function import FunctionSlave
from tests.fmus.drive import Driven, simulate_me

MS = 1_000_000


def _lag(t, amplitude, omega, k):
    """z with z(0) = 0 and z' = k (u' - z), u = amplitude sin(omega t): the lag of the input's rate."""
    c = amplitude * omega * k / (k ** 2 + omega ** 2)
    return c * (k * np.cos(omega * t) + omega * np.sin(omega * t)) - c * k * np.exp(-k * t)


@pytest.mark.parametrize("fmi", [2, 3])
def test_companion_input_is_declared_as_the_derivative_of_its_input(fmu, fmi):
    path = fmu("InputDerivatives.Tracking", fmi)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    var = {v.name: v for v in md.modelVariables}
    assert var["der(u)"].causality == "input" and var["der(u)"].derivative is var["u"]
    assert sorted(d.variable.name for d in md.derivatives) == ["der(x)", "der(z)"]  # states only
    if fmi == 2:
        assert md.coSimulation.canInterpolateInputs


@pytest.mark.parametrize("fmi", [2, 3])
def test_model_exchange_tracks_the_input_exactly(fmu, fmi):
    """u = sin t, der(u) = cos t set at every evaluation: x = sin t, z = the analytic lag of cos t."""
    t_eval = np.linspace(0, 3, 31)
    t, y = simulate_me(fmu("InputDerivatives.Tracking", fmi), 3.0, ["x", "z", "e", "w"],
                       inputs=lambda t: {"u": np.sin(t), "der(u)": np.cos(t)}, t_eval=t_eval)
    assert np.max(np.abs(y[:, 0] - np.sin(t))) < 1e-8
    assert np.max(np.abs(y[:, 1] - _lag(t, 1.0, 1.0, 3.0))) < 1e-8
    assert np.max(np.abs(y[:, 2])) < 1e-8
    assert np.max(np.abs(y[:, 3] - np.cos(t))) < 1e-12


def test_frame_rate_follows_the_absolute_base_angle(fmu):
    """J w' = d (der(phiBase) - w) with phiBase = 0.2 sin 2t: w is the lag (d/J = 4) of the base rate."""
    t_eval = np.linspace(0, 2, 21)
    t, y = simulate_me(fmu("InputDerivatives.FrameRate"), 2.0, ["w"],
                       inputs=lambda t: {"phiBase": 0.2 * np.sin(2 * t), "der(phiBase)": 0.4 * np.cos(2 * t)},
                       t_eval=t_eval)
    assert np.max(np.abs(y[:, 0] - _lag(t, 0.2, 2.0, 4.0))) < 1e-8


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_connected_component_differentiates_the_input_through_the_connections(fmu, fmi):
    """The coupling's der(phi_rel), phi_rel = frame angle - theta_b through connect equations: the companion
    input der(theta_b) enters, against J phi'' = -c (phi - theta_b) - d (phi' - der(theta_b)) by scipy."""
    path = fmu("InputDerivatives.MovingBase", fmi)
    var = {v.name: v for v in read_model_description(str(path)).modelVariables}
    assert var["der(theta_b)"].causality == "input" and var["der(theta_b)"].derivative is var["theta_b"]
    c, d, J = 8.0, 2.0, 0.5
    base, rate = (lambda t: 0.2 * np.sin(2 * t)), (lambda t: 0.4 * np.cos(2 * t))
    t_eval = np.linspace(0, 3, 31)
    t, y = simulate_me(path, 3.0, ["frame.phi", "frame.w", "coupling.w_rel", "phi"],
                       inputs=lambda t: {"theta_b": base(t), "der(theta_b)": rate(t)}, t_eval=t_eval)
    ref = solve_ivp(lambda t, x: [x[1], -(c * (x[0] - base(t)) + d * (x[1] - rate(t))) / J], (0, 3), [0, 0],
                    t_eval=t_eval, rtol=1e-12, atol=1e-14).y
    assert np.max(np.abs(y[:, 0] - ref[0])) < 1e-8
    assert np.max(np.abs(y[:, 1] - ref[1])) < 1e-8
    assert np.max(np.abs(y[:, 2] - (ref[1] - rate(t)))) < 1e-8
    assert np.max(np.abs(y[:, 3] - (ref[0] - base(t)))) < 1e-8


@pytest.mark.parametrize("how", ["setRealInputDerivatives", "companion"])
def test_co_simulation_extrapolates_the_input_with_its_derivative(fmu, how):
    """Inside a step u(t) = u_k + du_k (t - t_k) and der(u) = du_k: x' = der(u) keeps e = u - x where it was."""
    d = Driven(fmu("InputDerivatives.Tracking"), "cs", tolerance=1e-10)
    h, e_start = 0.1, 0.0
    for k in range(20):
        t = k * h
        d.set("u", np.sin(t))
        e_start = np.sin(t) - d.get(["x"])[0]
        if how == "companion":
            d.set("der(u)", np.cos(t))
        else:
            d.fmu.setRealInputDerivatives([d.vr["u"]], [1], [np.cos(t)])
        d.fmu.doStep(t, h)
        u, du, e = d.get(["u", "der(u)", "e"])
        assert u == pytest.approx(np.sin(t) + h * np.cos(t), abs=1e-14)
        assert du == np.cos(t)
        assert e == pytest.approx(e_start, abs=1e-12)
    with pytest.raises(FMICallException):
        d.fmu.setRealInputDerivatives([d.vr["u"]], [2], [0.0])
    d.free()


def test_master_supplies_the_derivative_through_a_connection(fmu):
    """A ramp source u = 1 + 2t with its slope connected to der(u): x = 2t exactly, in Co-Simulation."""
    source = FunctionSlave("src", outputs={"y": lambda t, dt, v: 1 + 2 * (t + dt), "dy": lambda t, dt, v: 2.0},
                           initial={"y": 1.0, "dy": 2.0}, direct_feedthrough=False)
    target = open_fmu("f", fmu("InputDerivatives.Tracking"), "cs")
    system = System([source, target], [Connection("src.y", "f.u"), Connection("src.dy", "f.der(u)")], 10 * MS)
    result = Execution(system, 0, 1000 * MS, outputs=["f.x"]).run().to_pandas()
    t = result.index.to_numpy()
    assert np.max(np.abs(result["f.x"].to_numpy() - 2 * t)) < 1e-12
