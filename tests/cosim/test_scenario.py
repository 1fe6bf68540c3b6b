"""Scenario files: running one, and every bad input reported before any slave starts."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

import cosim
from cosim import ScenarioError
from cosim.slaves import FunctionSlave
from cosim.variables import Variable


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


SPLIT = """\
    title = "two masses"
    seed = 3

    [experiment]
    stop_time = 1.0
    step_size = 0.004
    output_interval = 0.02

    [slaves.a]
    fmu = "{a}"
    direct_feedthrough = false

    [slaves.b]
    fmu = "{b}"
    interface = "me"
    solver = {{ method = "DOP853", rtol = 1e-9 }}

    [slaves.b.parameters]
    k = 20.0

    [[connections]]
    from = "a.x1"
    to = "b.x1"

    [[connections]]
    from = "a.v1"
    to = "b.v1"

    [[connections]]
    from = "b.F"
    to = "{target}"

    [outputs]
    variables = ["a.*", "b.F"]
    """


def split_toml(tmp_path, fmu_dir, target="a.F", **extra):
    text = SPLIT.format(a=fmu_dir["Mass1"].as_posix(), b=fmu_dir["Mass2Coupling"].as_posix(), target=target)
    for k, v in extra.items():
        text = text.replace(k, v)
    return write(tmp_path, text)


def line_of(path, needle):
    return next(i + 1 for i, line in enumerate(path.read_text().splitlines()) if needle in line)


def test_scenario_runs_and_matches_python_api(tmp_path, fmu_dir):
    p = split_toml(tmp_path, fmu_dir)
    r = cosim.simulate(p, progress=False)
    assert r.time[-1] == 1.0 and len(r) == 51
    assert {"a.x1", "a.v1", "a.F", "b.F"} <= set(r.names)
    assert r.info["order"] == ["a", "b"] and r.info["title"] == "two masses"
    # consistent at t = 0 (initial sweeps), then a.F lags b.F by one step (a steps first)
    assert r["a.F"][0] == r["b.F"][0] == pytest.approx(20.0 * (0.0 - 0.1))
    r2 = cosim.simulate(p, stop_time=0.5, start_values={"b.k": 0.0}, output=["a.v1", "b.F", "b.v2"], progress=False)
    assert r2.time[-1] == 0.5
    # only the damper is left; b interpolates a.v1, so at communication points it sees a.v1 exactly
    np.testing.assert_allclose(r2["b.F"], 0.1 * (r2["b.v2"] - r2["a.v1"]), atol=1e-12)
    assert r2.parameters["b.k"] == 0.0


def test_unknown_variable_names_line_and_nearest(tmp_path, fmu_dir):
    p = split_toml(tmp_path, fmu_dir, target="a.Fx")
    with pytest.raises(ScenarioError) as e:
        cosim.prepare(p)
    msg = str(e.value)
    assert f"s.toml:{line_of(p, 'to = \"a.Fx\"') - 1}" in msg or f"s.toml:{line_of(p, 'to = \"a.Fx\"')}" in msg
    assert "'Fx'" in msg and "did you mean 'F'" in msg


def test_unknown_slave_and_unknown_key(tmp_path, fmu_dir):
    p = split_toml(tmp_path, fmu_dir, target="aa.F")
    with pytest.raises(ScenarioError, match=r"unknown slave 'aa'.*did you mean 'a'"):
        cosim.prepare(p)
    p = split_toml(tmp_path, fmu_dir, **{"stop_time = 1.0": "stop_tme = 1.0"})
    with pytest.raises(ScenarioError, match=rf"s.toml:{line_of(p, 'stop_tme')}: unknown key 'stop_tme'.*'stop_time'"):
        cosim.prepare(p)


def test_unknown_parameter_names_line(tmp_path, fmu_dir):
    p = split_toml(tmp_path, fmu_dir, **{"k = 20.0": "kk = 20.0"})
    with pytest.raises(ScenarioError, match=rf"s.toml:{line_of(p, 'kk = 20.0')}: .*no variable 'kk'.*did you mean 'k'"):
        cosim.prepare(p)


def test_missing_fmu_says_how_to_build_it(tmp_path, fmu_dir):
    p = split_toml(tmp_path, fmu_dir, **{fmu_dir["Mass1"].as_posix(): "../fmus/build/PitchAxis.fmu"})
    with pytest.raises(ScenarioError) as e:
        cosim.prepare(p)
    msg = str(e.value)
    assert f"s.toml:{line_of(p, 'PitchAxis.fmu')}" in msg and "not found" in msg
    assert "make fmus" in msg and "python -m fmus build" in msg


def test_causality_mismatch_and_duplicate_connection(tmp_path, fmu_dir):
    p = split_toml(tmp_path, fmu_dir, target="a.x1")  # an output as a target
    with pytest.raises(ScenarioError, match=r"causality mismatch: 'a.x1' is 'output'"):
        cosim.prepare(p)
    p = split_toml(tmp_path, fmu_dir, target="b.x1")  # b.x1 already driven by a.x1
    with pytest.raises(ScenarioError) as e:
        cosim.prepare(p)
    assert "connected twice" in str(e.value) and f"s.toml:{line_of(p, 'from = \"a.x1\"')}" in str(e.value)


def test_step_not_dividing_a_rate(tmp_path, fmu_dir):
    p = split_toml(tmp_path, fmu_dir, **{"direct_feedthrough = false": "direct_feedthrough = false\nstep_size = 0.006"})
    with pytest.raises(ScenarioError, match=rf"s.toml:{line_of(p, 'step_size = 0.006')}: step 0.006 s of slave 'a' is not a whole multiple"):
        cosim.prepare(p)


def test_feedthrough_comes_from_the_fmus_dependencies(tmp_path, fmu_dir):
    # a.x1 is a state: the FMU declares it independent of a.F, so the pair orders without a loop
    p = split_toml(tmp_path, fmu_dir, **{"direct_feedthrough = false": ""})
    assert cosim.prepare(p) is not None


def test_algebraic_loop_between_fmus_is_solved_and_named(tmp_path, fmu_dir):
    # FMUs compute outputs from inputs without a step, so the master solves the loop (test_loops.py)
    p = split_toml(tmp_path, fmu_dir, **{"direct_feedthrough = false": "direct_feedthrough = true"})
    loops = cosim.prepare(p).system.loops
    assert loops == [(["a", "b"], [f"a.x1 -> b.x1 ({p}:{line_of(p, 'from = "a.x1"')})",
                                   f"a.v1 -> b.v1 ({p}:{line_of(p, 'from = "a.v1"')})",
                                   f"b.F -> a.F ({p}:{line_of(p, 'from = "b.F"')})"])]


def test_type_mismatch_is_rejected():
    # Integer into Real converts without loss (tests/cosim/test_types.py); a String cannot
    class IntSource(FunctionSlave):
        @property
        def variables(self):
            return {"n": Variable("n", "String", "output", "discrete", "")}

    src = IntSource("src", outputs={"n": lambda t, dt, v: 1})
    dst = FunctionSlave("dst", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: v["u"]})
    sc = {"experiment": {"stop_time": 0.1, "step_size": 0.01},
          "slaves": {"src": {"instance": src}, "dst": {"instance": dst}},
          "connections": [{"from": "src.n", "to": "dst.u"}]}
    with pytest.raises(ScenarioError, match="type mismatch: 'src.n' is String, 'dst.u' is Real"):
        cosim.prepare(sc)


def test_python_block_scenario_with_event_and_noise(tmp_path):
    p = write(tmp_path, """\
        seed = 11
        [experiment]
        stop_time = 0.2
        step_size = 0.001

        [slaves.noise]
        block = "cosim.blocks.noise.WhiteNoise"
        parameters = { sigma = 0.0, names = ["n"] }

        [slaves.pid]
        block = "cosim.blocks.pid.PID"
        parameters = { kp = 2.0, mode = "off" }

        [[connections]]
        from = "noise.n"
        to = "pid.measurement"
        offset = -1.0

        [[events]]
        time = 0.1
        variable = "pid.mode"
        value = "on"

        [[events]]
        time = 0.15
        variable = "noise.sigma"
        value = 0.5
        """)
    r = cosim.simulate(p, progress=False)
    u = dict(zip(np.round(r.time * 1e3).astype(int), r["pid.u"]))
    assert u[100] == 0.0 and u[101] == 2.0 and u[150] == 2.0  # e = 0 - (-1) = 1, u = kp e
    assert np.std(r["pid.u"][r.time > 0.151]) > 0.5  # noise switched on: std 2 * 0.5
    with pytest.raises(ScenarioError, match=r"no parameter or input 'kpp'.*did you mean 'kp'"):
        cosim.prepare(write(tmp_path, p.read_text().replace("kp = 2.0", "kpp = 2.0"), "t.toml"))
    with pytest.raises(ScenarioError, match=r"no class 'PIDD'.*did you mean PID"):
        cosim.prepare(write(tmp_path, p.read_text().replace("pid.PID", "pid.PIDD"), "u.toml"))
