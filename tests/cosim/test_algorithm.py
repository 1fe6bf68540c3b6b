"""The master with mock slaves made of lambdas: ordering, multi-rate, events, loops, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from cosim import Connection, Event, Execution, ScenarioError, System
from cosim.ordering import AlgebraicLoopError
from cosim.slaves import FunctionSlave

MS = 1_000_000  # ns


def run(slaves, conns, step_ns, stop_ns, **kw):
    return Execution(System(slaves, conns, step_ns, **{k: kw.pop(k) for k in ("slave_steps_ns", "feedthrough") if k in kw}),
                     0, stop_ns, **kw).run()


def test_controller_sees_this_steps_sensor_value_whatever_the_declaration_order():
    calls = []
    rec = lambda n, t, dt, v: calls.append((n, round(t, 9)))  # noqa: E731
    # declared controller first: the master must still step the plant first
    ctl = FunctionSlave("ctl", inputs={"y": 0.0}, outputs={"u": lambda t, dt, v: -v["y"]}, on_step=rec)
    plant = FunctionSlave("plant", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: t + dt}, direct_feedthrough=False, on_step=rec)
    r = run([ctl, plant], [Connection("plant.y", "ctl.y"), Connection("ctl.u", "plant.u")], 10 * MS, 50 * MS)
    assert calls[:4] == [("plant", 0.0), ("ctl", 0.0), ("plant", 0.01), ("ctl", 0.01)]
    # Gauss-Seidel: u(t_k+1) = -y(t_k+1), not the previous step's value (Jacobi would lag)
    np.testing.assert_allclose(r["ctl.u"], -r["plant.y"])
    np.testing.assert_allclose(r["plant.y"], r.time)


def test_chain_order_and_gain_offset():
    a = FunctionSlave("a", outputs={"y": lambda t, dt, v: t + dt}, direct_feedthrough=False)
    b = FunctionSlave("b", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]})
    c = FunctionSlave("c", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]})
    sysm = System([c, b, a], [Connection("b.y", "c.u", gain=2.0), Connection("a.y", "b.u", offset=1.0)], 10 * MS)
    assert sysm.order == ["a", "b", "c"]
    r = Execution(sysm, 0, 30 * MS).run()
    np.testing.assert_allclose(r["c.y"][1:], 2 * (r.time[1:] + 1.0))


def test_algebraic_loop_names_the_connections():
    a = FunctionSlave("a", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]})
    b = FunctionSlave("b", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]})
    with pytest.raises(AlgebraicLoopError) as e:
        System([a, b], [Connection("a.y", "b.u"), Connection("b.y", "a.u")], MS)
    assert "a.y -> b.u" in str(e.value) and "b.y -> a.u" in str(e.value)
    # the same loop is fine once one side has no direct feedthrough
    assert System([a, b], [Connection("a.y", "b.u"), Connection("b.y", "a.u")], MS, feedthrough={"a": False}).order == ["a", "b"]


def test_multi_rate_steps_and_publication_times():
    steps = []
    rec = lambda n, t, dt, v: steps.append((n, round(t * 1e3), round(dt * 1e3), v.get("u")))  # noqa: E731
    fast = FunctionSlave("fast", outputs={"y": lambda t, dt, v: (t + dt) * 1e3}, direct_feedthrough=False, on_step=rec)
    slow_plant = FunctionSlave("slow", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: (t + dt) * 1e3},
                               direct_feedthrough=False, on_step=rec)
    sampler = FunctionSlave("ctl", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]}, on_step=rec)
    obs = FunctionSlave("obs", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]})
    conns = [Connection("fast.y", "slow.u"), Connection("fast.y", "ctl.u"), Connection("slow.y", "obs.u")]
    r = run([fast, slow_plant, sampler, obs], conns, MS, 8 * MS, slave_steps_ns={"slow": 4 * MS, "ctl": 4 * MS})
    slow = [s for s in steps if s[0] == "slow"]
    ctl = [s for s in steps if s[0] == "ctl"]
    # a plant at 4x steps at the start of its interval with the input it has then (1 ms, GS)
    assert slow == [("slow", 0, 4, 1.0), ("slow", 4, 4, 5.0)]
    # a sampled controller steps at the end of its interval and reads the value at that time
    assert ctl == [("ctl", 0, 4, 4.0), ("ctl", 4, 4, 8.0)]
    # the slow plant's output (4 ms after its first step) becomes visible only at 4 ms
    seen = dict(zip(np.round(r.time * 1e3).astype(int), r["obs.y"]))
    assert seen[3] == 0.0 and seen[4] == 4.0 and seen[7] == 4.0 and seen[8] == 8.0
    assert r.statistics.per_slave["slow"]["steps"] == 2 and r.statistics.per_slave["fast"]["steps"] == 8


def test_step_that_does_not_divide_a_rate_is_rejected():
    a = FunctionSlave("a", outputs={"y": lambda t, dt, v: 0.0})
    with pytest.raises(ScenarioError, match="not a whole multiple"):
        System([a], [], 2 * MS, slave_steps_ns={"a": 3 * MS})
    with pytest.raises(ScenarioError, match="whole number of communication steps"):
        Execution(System([a], [], 2 * MS), 0, 5 * MS)
    with pytest.raises(ScenarioError, match="output interval"):
        Execution(System([a], [], 2 * MS), 0, 10 * MS, output_interval_ns=3 * MS)


def test_events_set_parameters_and_inputs_at_their_time():
    s = FunctionSlave("s", inputs={"u": 0.0}, parameters={"bias": 0.0},
                      outputs={"y": lambda t, dt, v: v["u"] + v["bias"]})
    evs = [Event(30 * MS, "s.bias", 0.5), Event(50 * MS, "s.u", 2.0)]
    r = run([s], [], 10 * MS, 80 * MS, events=evs)
    y = dict(zip(np.round(r.time * 1e3).astype(int), r["s.y"]))
    # an event at 30 ms acts on the step from 30 to 40 ms, so y(30 ms) is still the old value
    assert (y[30], y[40], y[50], y[60]) == (0.0, 0.5, 0.5, 2.5)
    assert r.info["events_applied"] == [(0.03, "s.bias", 0.5), (0.05, "s.u", 2.0)]


def test_event_errors_before_start():
    a = FunctionSlave("a", outputs={"y": lambda t, dt, v: 0.0}, direct_feedthrough=False)
    b = FunctionSlave("b", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]})
    sysm = System([a, b], [Connection("a.y", "b.u")], MS)
    with pytest.raises(ScenarioError, match="driven by the connection"):
        Execution(sysm, 0, 10 * MS, events=[Event(MS, "b.u", 1.0)])
    with pytest.raises(ScenarioError, match="only inputs and tunable"):
        Execution(sysm, 0, 10 * MS, events=[Event(MS, "b.y", 1.0)])
    with pytest.raises(ScenarioError, match="not on the communication grid"):
        Execution(System([b], [], 2 * MS), 0, 10 * MS, events=[Event(MS, "b.u", 1.0)])


def test_integer_time_ends_exactly_and_runs_are_bit_identical():
    from cosim.blocks import WhiteNoise
    from cosim.slaves import BlockSlave

    def make():
        n = BlockSlave("noise", WhiteNoise, {"names": ["a", "b"]})
        f = FunctionSlave("f", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: 0.9 * v["y"] + v["u"]})
        return Execution(System([n, f], [Connection("noise.a", "f.u")], MS), 0, 1000 * MS, seed=7).run()

    r1, r2 = make(), make()
    assert r1.time_ns[-1] == 1_000_000_000 and len(r1) == 1001
    assert r1.data.tobytes() == r2.data.tobytes()
    r3 = Execution(System([BlockSlave("noise", WhiteNoise, {"names": ["a", "b"]})], [], MS), 0, 1000 * MS, seed=8).run()
    assert not np.array_equal(r1["noise.a"], r3["noise.a"])


def test_slave_error_keeps_recorded_results():
    from cosim import SlaveError

    boom = FunctionSlave("boom", outputs={"y": lambda t, dt, v: 1.0 / (0.05 - round(t, 9)) if t < 0.05 else 1 / 0})
    with pytest.raises(SlaveError) as e:
        run([boom], [], 10 * MS, 100 * MS)
    err = e.value
    assert err.slave == "boom" and err.time == pytest.approx(0.05) and "ZeroDivisionError" in str(err)
    assert err.result.status == "failed" and err.result.time[-1] == pytest.approx(0.05)
    assert len(err.result) == 6


def test_real_time_pacing_measures_factor():
    s = FunctionSlave("s", outputs={"y": lambda t, dt, v: t})
    r = run([s], [], 2 * MS, 200 * MS, real_time=2.0)
    st = r.statistics
    assert 0.07 < st.wall_time < 0.3  # 0.2 s simulated at 2x real time = 0.1 s
    assert 1.4 < st.real_time_factor < 2.1
    assert st.target_real_time_factor == 2.0 and st.deadline_misses < 50  # shared CPU: loose
