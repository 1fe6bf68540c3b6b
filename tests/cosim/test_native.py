"""The compiled inner loop gives the Python path's results bit for bit."""

from __future__ import annotations

from pathlib import Path

import pytest

import cosim
from cosim import native
from cosim.algorithm import FixedStepAlgorithm

ROOT = Path(__file__).resolve().parents[2]


def run(scenario, use_native, monkeypatch, **kw):
    monkeypatch.setattr("cosim.execution.FixedStepAlgorithm",
                        lambda system: FixedStepAlgorithm(system, use_native=use_native))
    return cosim.simulate(scenario, progress=False, **kw)


@pytest.mark.skipif(native.load() is None, reason="the compiled inner loop cannot be built here (no gcc)")
def test_native_loop_is_bit_identical_to_python(monkeypatch):
    sc = cosim.load_scenario(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml")
    # record the noise blocks too, and change a noise level mid-run (an event on a native slave)
    sc.outputs = [*sc.outputs, "sensor_noise.n_ax", "turbulence.n_w"]
    sc.events.append(cosim.Event(1_500_000_000, "turbulence.sigma", 2.5))
    # 1.1 s: past the first 1024-sample noise batch, so the refill is exercised
    fast = run(sc, True, monkeypatch, stop_time=1.6)
    slow = run(sc, False, monkeypatch, stop_time=1.6)
    assert fast.names == slow.names and len(fast) == len(slow) == 161
    assert fast.data.tobytes() == slow.data.tobytes()
    assert fast.statistics.per_slave["aircraft"]["steps"] == 1600  # stepped (and timed) in C
    n_w, t = fast["turbulence.n_w"], fast.time
    assert n_w[t > 1.5].std() > 1.8 * n_w[(t > 0) & (t <= 1.5)].std()  # the event reached the kernel


@pytest.mark.skipif(native.load() is None, reason="the compiled inner loop cannot be built here (no gcc)")
def test_dopri5_model_exchange_in_the_loop_equals_its_own_stepping(monkeypatch):
    # the aircraft as Model Exchange with DOPRI5: inside the kernel's group, or stepped on its own
    # (not the platform: its end stops and bearing stiction have events, which DOPRI5 refuses)
    sc = cosim.load_scenario(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml")
    sc.slaves["aircraft"].interface = "me"
    sc.slaves["aircraft"].solver = {"method": "DOPRI5"}
    fast = run(sc, True, monkeypatch, stop_time=0.5)
    slow = run(sc, False, monkeypatch, stop_time=0.5)
    assert fast.data.tobytes() == slow.data.tobytes()
    cs = cosim.simulate(ROOT / "experiments" / "scenarios" / "pitch_levelling.toml", stop_time=0.5, progress=False)
    # a different integrator of the same model: the base motion it drives the frame with, within
    # its tolerance (rtol 1e-6), moves the frame's angle by as little
    assert abs(fast["platform.theta"] - cs["platform.theta"]).max() < 1e-5


@pytest.mark.skipif(native.load() is None, reason="the compiled inner loop cannot be built here (no gcc)")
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
