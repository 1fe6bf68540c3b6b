"""Derivative connections: an input's slope set with fmi2SetRealInputDerivatives, in the compiled
loop and in Python, against the exact discretization of a ramped input; and their refusals."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import cosim
from cosim import Connection, Execution, PythonBlock, ScenarioError, SlaveError, System
from cosim.algorithm import FixedStepAlgorithm
from cosim.slaves.factory import open_fmu
from cosim.slaves.python_block import BlockSlave

MS = 1_000_000
H, N = 1e-3, 500
W = 2 * np.pi


class Force(PythonBlock):
    """F = 5 sin(2 pi t) and its rate, sampled at each step's start."""

    outputs = {"F": 0.0, "dF": 0.0}
    direct_feedthrough = False

    def step(self, t, dt):
        self["F"], self["dF"] = _force(t)


class EndForce(Force):
    """The same signals at each step's end, as samples of a continuous signal (as an FMU's outputs)."""

    continuous_outputs = ("F", "dF")
    outputs = {"F": 0.0, "dF": 5.0 * W}   # at t = 0, before the first step

    def step(self, t, dt):
        super().step(t + dt, dt)


def _force(t):
    return 5.0 * np.sin(W * t), 5.0 * W * np.cos(W * t)


def exact(mode: str) -> np.ndarray:
    """x, v of Mass1 (m1 x'' = -k1 x - d1 x' + F) with F on each step [t_k, t_k + h] a polynomial in
    s = t - t_k: ``"held"`` F_k, ``"slope"`` F_k + F'_k s, ``"hermite"`` the cubic through F_k, F'_k,
    F_k+1, F'_k+1. Exact: the matrix exponential of the states with F and its derivatives appended."""
    a = np.zeros((6, 6))
    a[0, 1], a[1, :3], a[2, 3], a[3, 4], a[4, 5] = 1.0, (-10.0, -0.2, 1.0), 1.0, 1.0, 1.0
    ad = scipy.linalg.expm(a * H)
    x, out = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]), [np.array([0.1, 0.0])]
    for k in range(N):
        (f0, m0), (f1, m1) = _force(k * H), _force((k + 1) * H)
        c2 = c3 = 0.0
        if mode == "hermite":
            du = (f1 - f0) / H
            c2, c3 = (3.0 * du - 2.0 * m0 - m1) / H, (m0 + m1 - 2.0 * du) / H**2
        x[2:] = f0, (m0 if mode != "held" else 0.0), 2.0 * c2, 6.0 * c3
        x = ad @ x
        out.append(x[:2].copy())
    return np.array(out)


def run(fmu, conns, monkeypatch, use_native, interface="cs", solver=None, source=Force):
    mass = open_fmu("m", fmu, interface, tolerance=1e-10, **({"solver": solver} if solver else {}))
    algs = []

    def make(system):
        algs.append(FixedStepAlgorithm(system, use_native=use_native))
        return algs[-1]

    monkeypatch.setattr("cosim.execution.FixedStepAlgorithm", make)
    sysm = System([BlockSlave("f", source()), mass], conns, MS, feedthrough={"m": False})
    r = Execution(sysm, 0, N * MS, outputs=["m.x1", "m.v1"]).run()
    return np.column_stack([r["m.x1"], r["m.v1"]]), algs[0]


RATE = [Connection("f.F", "m.F"), Connection("f.dF", "m.F", derivative=1)]


def test_the_slope_reaches_the_fmu_in_the_compiled_loop_and_in_python(fmu_dir, monkeypatch):
    """With the rate connected as F's derivative the Co-Simulation FMU ramps F inside each step: it
    matches the ramped discretization to its integrator's tolerance (5e-16 measured), and not the
    held one, 5.8e-4 away in x. The compiled loop gives the Python path's numbers bit for bit."""
    fast, alg = run(fmu_dir["Mass1"], RATE, monkeypatch, use_native=True)
    slow, _ = run(fmu_dir["Mass1"], RATE, monkeypatch, use_native=False)
    assert fast.tobytes() == slow.tobytes()
    if cosim.native.load() is not None:
        assert [e.native is not None for e in alg.entries] == [False, True]   # the FMU stepped in C
    ramped, held = exact("slope"), exact("held")
    assert np.max(np.abs(fast - ramped)) < 1e-9
    assert np.max(np.abs(ramped - held)[:, 0]) > 1e-4
    plain, _ = run(fmu_dir["Mass1"], RATE[:1], monkeypatch, use_native=True)
    assert np.max(np.abs(plain - held)) < 1e-9       # without it, F is held over each step


# measured: CVode 8.8e-8 (it steps across the rate's jumps at the communication points), DOPRI5 3.4e-15
@pytest.mark.parametrize("solver, tol", [({"method": "CVode", "rtol": 1e-10, "atol": 1e-13}, 3e-7),
                                         ({"method": "DOPRI5", "rtol": 1e-10, "atol": 1e-13}, 1e-12)])
def test_model_exchange_ramps_the_input_with_the_given_rate(fmu_dir, monkeypatch, solver, tol):
    """Model Exchange: the rate replaces the values' difference as the slope of the input inside
    the step. DOPRI5 steps in the kernel's group and on its own (Python path) alike."""
    fast, alg = run(fmu_dir["Mass1"], RATE, monkeypatch, True, "me", solver)
    slow, _ = run(fmu_dir["Mass1"], RATE, monkeypatch, False, "me", solver)
    ramped = exact("slope")
    err = max(np.max(np.abs(fast - ramped)), np.max(np.abs(slow - ramped)))
    assert err < tol, err   # the held force is 2.2e-3 away in v
    if solver["method"] == "DOPRI5":
        assert fast.tobytes() == slow.tobytes()
        if cosim.native.load() is not None:
            assert [e.native is not None for e in alg.entries] == [False, True]
    # values at the step's end (the source steps first, as an FMU's outputs): the Hermite cubic, and
    # closer to the continuous force's solution than interpolating the values alone (DOPRI5, measured:
    # 2.9e-12 against 3.8e-6 in v)
    end, _ = run(fmu_dir["Mass1"], RATE, monkeypatch, True, "me", solver, EndForce)
    assert np.max(np.abs(end - exact("hermite"))) < tol
    if solver["method"] == "DOPRI5":
        t = np.arange(N + 1) * H
        true = scipy.integrate.solve_ivp(lambda t, y: [y[1], -10.0 * y[0] - 0.2 * y[1] + _force(t)[0]], (0.0, t[-1]),
                                         [0.1, 0.0], method="DOP853", t_eval=t, rtol=1e-12, atol=1e-14).y.T
        interpolated, _ = run(fmu_dir["Mass1"], RATE[:1], monkeypatch, True, "me", solver, EndForce)
        assert np.max(np.abs(end - true)) < 1e-3 * np.max(np.abs(interpolated - true))


@pytest.mark.parametrize("method, tol", [("CVode", 1e-8), ("DOPRI5", 1e-13)])
def test_an_input_and_its_companion_der_input_agree_inside_the_step(fmu_dir, method, tol):
    """Follower's der(x) = der(u) keeps x - u at 0 only if der(u) is the derivative of u inside every
    step: u is the Hermite cubic through the values and companion values, der(u) its derivative.
    Measured: CVode 1.2e-9 (its tolerance), DOPRI5 5e-16; each interpolated linearly (as before)
    1.6e-5 with either."""
    solver = {"method": method, "rtol": 1e-10, "atol": 1e-13}

    def drift(conns):
        follower = open_fmu("m", fmu_dir["Follower"], "me", solver=solver)
        sysm = System([BlockSlave("f", EndForce()), follower], conns, MS, feedthrough={"m": False})
        return np.max(np.abs(Execution(sysm, 0, N * MS, outputs=["m.e"]).run()["m.e"]))

    assert drift([Connection("f.F", "m.u"), Connection("f.dF", "m.der(u)")]) < tol
    # der(u) left unconnected: u is interpolated from its values, and der(u) = 0 is no rate of it
    assert drift([Connection("f.F", "m.u")]) > 1.0


def test_an_order_the_fmu_cannot_use_fails_with_its_message(fmu_dir, monkeypatch):
    with pytest.raises(SlaveError, match="only order 1 is supported"):
        run(fmu_dir["Mass1"], [RATE[0], Connection("f.dF", "m.F", derivative=2)], monkeypatch, use_native=True)


@pytest.mark.parametrize("target, interface, order, why", [
    ("Mass13", "cs", 1, "FMI 3 has no function to set input derivatives"),
    ("Mass1", "me", 2, "it takes derivatives up to order 1"),
])
def test_slaves_that_cannot_take_derivatives_are_refused(fmu_dir, monkeypatch, target, interface, order, why):
    with pytest.raises(ScenarioError, match=f"derivative connection f.dF -> d{order} m.F: slave 'm' cannot take "
                                            f"derivative {order} of its inputs: .*{why}"):
        run(fmu_dir[target], [RATE[0], Connection("f.dF", "m.F", derivative=order)], monkeypatch, True, interface)


class Gain(PythonBlock):
    inputs = {"u": 0.0}
    outputs = {"y": 0.0}

    def step(self, t, dt):
        self["y"] = 2.0 * self["u"]


def test_a_python_block_target_is_refused():
    with pytest.raises(ScenarioError, match="slave 'g' cannot take derivative 1 .* holds its inputs"):
        System([BlockSlave("f", Force()), BlockSlave("g", Gain())], [Connection("f.dF", "g.u", derivative=1)], MS)


def test_scenario_files_name_a_bad_derivative(tmp_path, fmu_dir):
    mass = fmu_dir["Mass1"]
    for bad, message in (("-1", "derivative must be a whole number >= 0"), ("1.5", "derivative must be a whole number"),
                         ('1\ninterpolation = "hold"', "'interpolation' applies to values only")):
        path = tmp_path / "s.toml"
        path.write_text(f'[experiment]\nstop_time = 0.01\nstep_size = 0.001\n\n[slaves.a]\nfmu = "{mass}"\n\n'
                        f'[slaves.b]\nfmu = "{mass}"\n\n[[connections]]\nfrom = "a.x1"\nto = "b.F"\n'
                        f"derivative = {bad}\n")
        with pytest.raises(ScenarioError, match=message) as info:
            cosim.simulate(cosim.load_scenario(path), progress=False)
        assert "s.toml:" in str(info.value)
    twice = [Connection("f.dF", "m.F", derivative=1), Connection("f.F", "m.F", derivative=1)]
    with pytest.raises(ScenarioError, match="derivative 1 of input 'm.F' is connected twice"):
        System([BlockSlave("f", Force()), open_fmu("m", mass, "cs")], twice, MS)
