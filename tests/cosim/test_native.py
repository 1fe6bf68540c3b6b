"""The compiled inner loop gives the Python path's results bit for bit."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim import native
from cosim.algorithm import FixedStepAlgorithm
from cosim.blocks.pid import PID

ROOT = Path(__file__).resolve().parents[2]
needs_kernel = pytest.mark.skipif(native.load() is None, reason="the compiled inner loop cannot be built here (no gcc)")


def run(scenario, use_native, monkeypatch, algorithms=None, **kw):
    """Simulate with or without the compiled loop; the algorithm objects go to ``algorithms``."""
    def make(system):
        alg = FixedStepAlgorithm(system, use_native=use_native)
        if algorithms is not None:
            algorithms.append(alg)
        return alg

    monkeypatch.setattr("cosim.execution.FixedStepAlgorithm", make)
    return cosim.simulate(scenario, progress=False, **kw)


def compiled(alg) -> set[str]:
    """Names of the slaves the kernel stepped."""
    return {e.slave.name for e in alg.entries if e.native is not None}


@needs_kernel
def test_native_loop_is_bit_identical_to_python(monkeypatch):
    sc = cosim.load_scenario(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml")
    # record the noise blocks too, and change a noise level mid-run (an event on a native slave)
    sc.outputs = [*sc.outputs, "sensor_noise.n_ax", "turbulence.n_w"]
    sc.events.append(cosim.Event(1_500_000_000, "turbulence.sigma", 2.5))
    # 1.1 s: past the first 1024-sample noise batch, so the refill is exercised
    algs: list = []
    fast = run(sc, True, monkeypatch, algs, stop_time=1.6)
    slow = run(sc, False, monkeypatch, stop_time=1.6)
    assert fast.names == slow.names and len(fast) == len(slow) == 161
    assert fast.data.tobytes() == slow.data.tobytes()
    assert compiled(algs[0]) == {"aircraft", "platform", "controller", "sensor_noise", "turbulence"}
    assert fast.statistics.per_slave["aircraft"]["steps"] == 1600  # stepped (and timed) in C
    n_w, t = fast["turbulence.n_w"], fast.time
    assert n_w[t > 1.5].std() > 1.8 * n_w[(t > 0) & (t <= 1.5)].std()  # the event reached the kernel


@needs_kernel
def test_dopri5_model_exchange_in_the_loop_equals_its_own_stepping(monkeypatch):
    # both FMUs as Model Exchange with DOPRI5: inside the kernel's group (events handed back to
    # Python in the middle of a group's step), or each stepped on its own; the platform's bearing
    # sticks and slips (events) as the loop levels it
    sc = cosim.load_scenario(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml")
    for name in ("aircraft", "platform"):
        sc.slaves[name].interface = "me"
        sc.slaves[name].solver = {"method": "DOPRI5"}
    algs: list = []
    fast = run(sc, True, monkeypatch, algs, stop_time=0.5)
    slow = run(sc, False, monkeypatch, stop_time=0.5)
    assert fast.data.tobytes() == slow.data.tobytes()
    assert {"aircraft", "platform"} <= compiled(algs[0])
    assert next(e.slave for e in algs[0].entries if e.slave.name == "platform").events > 0
    cs = cosim.simulate(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml", stop_time=0.5, progress=False)
    # a different integrator of the same model: the base motion it drives the frame with, within
    # its tolerance (rtol 1e-6), moves the frame's angle by as little
    assert abs(fast["platform.theta"] - cs["platform.theta"]).max() < 1e-5


@needs_kernel
def test_cvode_with_c_callbacks_equals_python_callbacks(cfmus, monkeypatch):
    # state events and resets of the bouncing ball, and the interpolated inputs of the platform
    ball = {"experiment": {"stop_time": 3.0, "step_size": 0.01},
            "slaves": {"b": {"fmu": str(cfmus["BouncingBall3"]), "interface": "me"}}}
    loop = cosim.load_scenario(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml")
    loop.slaves["platform"].interface = "me"
    for sc, stop in ((ball, 3.0), (loop, 0.2)):
        c = cosim.simulate(sc, stop_time=stop, progress=False)
        monkeypatch.setenv("COSIM_NATIVE", "0")
        py = cosim.simulate(sc, stop_time=stop, progress=False)
        monkeypatch.delenv("COSIM_NATIVE")
        assert c.data.tobytes() == py.data.tobytes()


@needs_kernel
def test_compiled_pid_follows_events_bit_for_bit(monkeypatch):
    # parameters and an unconnected input changed mid-run reach the compiled step: derivative on
    # the measurement, a setpoint input, tight limits (saturation both ways), the mode off and on
    sc = cosim.load_scenario(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml")
    sc.outputs = [*sc.outputs, "controller.setpoint"]
    sc.events += [cosim.Event(t * 1_000_000, v, x) for t, v, x in (
        (200, "controller.use_rate_input", False), (300, "controller.u_max", 3.0), (350, "controller.u_min", -2.0),
        (400, "controller.setpoint", 0.05), (450, "controller.use_setpoint_input", True),
        (600, "controller.mode", "off"), (700, "controller.mode", "levelling"), (800, "controller.kp", 80.0))]
    algs: list = []
    fast = run(sc, True, monkeypatch, algs, stop_time=1.0)
    slow = run(sc, False, monkeypatch, stop_time=1.0)
    assert "controller" in compiled(algs[0])
    assert fast.data.tobytes() == slow.data.tobytes()
    u, t = fast["controller.u"], fast.time
    assert u[(t > 0.3) & (t < 0.6)].max() == 3.0 and (u[(t > 0.61) & (t <= 0.7)] == 0.0).all()
    assert fast["controller.setpoint"][-1] == 0.05


def test_pid_c_step_equals_python_step():
    # the compiled step on its own against PID.step, over random inputs and every branch
    fn = native.load_step(PID.c_step.source, PID.c_step.function)
    if fn is None:
        pytest.skip("the compiled inner loop cannot be built here (no gcc)")
    step = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_double, *[ctypes.c_void_p] * 4)(fn)
    rng = np.random.default_rng(3)
    settings = [dict(kp=240.0, ki=100.0, kd=53.0, use_rate_input=True, u_min=-24.0, u_max=24.0),
                dict(kp=30.0, ki=-400.0, kd=2.0, u_min=-0.5, u_max=0.7, use_setpoint_input=True, sign=-1.0),
                dict(kp=1.0, ki=7.0, mode="off")]
    for params in settings:
        pid = PID(**params)
        pid.initialize(0.0)
        u, y = np.zeros(3), np.zeros(2)
        s, p = np.array(pid.c_state()), np.array(pid.c_parameters())
        for k in range(2000):
            u[:] = rng.normal(scale=0.05, size=3)
            pid.values.update(measurement=u[0], setpoint=u[1], rate=u[2])
            pid.step(k * 1e-3, 1e-3)
            assert step(k * 1e-3, 1e-3, *(a.ctypes.data for a in (u, y, s, p))) == 0
            assert (y[0], y[1]) == (pid["u"], pid["error"])
            assert s.tolist() == pid.c_state()


@needs_kernel
def test_batches_of_kernel_steps_around_slower_python_slaves(monkeypatch):
    # noise at 3 ms (no feedthrough: due at the start of its interval, published at the end) and
    # 4 ms, stepped in Python between batches of kernel steps; records every 7 ms, a stop at 0.5 s
    # and an event off all three grids
    sc = cosim.load_scenario(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml")
    sc.slaves["turbulence"].step_size, sc.slaves["sensor_noise"].step_size = 0.003, 0.004
    sc.outputs = [*sc.outputs, "sensor_noise.n_ax", "turbulence.n_w"]
    sc.events.append(cosim.Event(251_000_000, "controller.kp", 200.0))
    algs: list = []
    fast = run(sc, True, monkeypatch, algs, stop_time=0.5, output_interval=0.007)
    slow = run(sc, False, monkeypatch, stop_time=0.5, output_interval=0.007)
    assert compiled(algs[0]) == {"aircraft", "platform", "controller"}
    assert len(fast) == len(slow) == 73 and fast.data.tobytes() == slow.data.tobytes()
    assert fast.statistics.per_slave["turbulence"]["steps"] == 167 and fast.statistics.per_slave["platform"]["steps"] == 500
