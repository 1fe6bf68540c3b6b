"""Integer and Boolean inputs (FMI discrete inputs): set at events (Model Exchange) and before each
doStep (Co-Simulation), where a change is an event that ``edge``, ``change`` and ``pre`` see."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import cosim
from fmus import ModelError, build

from .drive import Driven

MODELS = Path(__file__).parent / "models" / "DiscreteInputs.mo"
# (from time, b, k) of DiscreteInputs.Switch's inputs: der(x) = if b then k else -k
SCHEDULE = [(0.0, False, 2), (0.25, True, 2), (0.5, True, 3), (0.75, False, 1), (0.9, True, 1)]


def expected(t: float, left: bool = False) -> dict[str, float]:
    """x, y, n (rising edges of b), changes (of k) and last (k before its last change) at t, by hand;
    ``left``: before a switch at t (a Co-Simulation FMU takes it at the step that starts there)."""
    x, n, changes, last, b, k = 0.0, 0, 0, 0, False, 2
    for (t0, b0, k0), (t1, _, _) in zip(SCHEDULE, SCHEDULE[1:] + [(np.inf, None, None)]):
        if t0 > t + 1e-12 or (left and t0 > t - 1e-12):
            break
        n += b0 and not b
        if k0 != k:
            changes, last = changes + 1, k
        b, k = b0, k0
        x += (k if b else -k) * (min(t, t1) - t0)
    return {"x": x, "y": 2 * x if b else x, "n": n, "changes": changes, "last": last}


def inputs_at(t: float) -> tuple[bool, int]:
    return next((b, k) for t0, b, k in reversed(SCHEDULE) if t0 <= t + 1e-12)


@pytest.fixture(scope="module", params=[2, 3])
def fmu(request, tmp_path_factory):
    return build([MODELS], "DiscreteInputs.Switch", tmp_path_factory.mktemp(f"din{request.param}"),
                 fmi_version=request.param)


def test_declared_as_discrete_inputs_with_their_start_values(fmu):
    md = read_model_description(str(fmu))
    by_name = {v.name: v for v in md.modelVariables}
    for name, start in (("b", "false"), ("k", "2")):
        v = by_name[name]
        assert (v.causality, v.variability) == ("input", "discrete")
        assert v.type in (("Boolean",) if name == "b" else ("Integer", "Int32"))
        assert str(v.start).lower() == start
    y = next(u for u in md.outputs if u.variable.name == "y")  # y reads b: it depends on it
    assert by_name["b"] in y.dependencies
    assert validate_fmu(str(fmu)) == []


def test_co_simulation_sees_each_change_at_the_step_start(fmu):
    d = Driven(fmu, "cs")
    h, names = 0.05, ["x", "y", "n", "changes", "last"]
    for step in range(20):
        t = step * h
        b, k = inputs_at(t)
        d.set("b", b)
        d.set("k", k)
        d.fmu.doStep(t, h)
        want = expected(t + h, left=True)
        np.testing.assert_allclose(d.get(names), [want[n] for n in names], atol=1e-12, err_msg=f"t={t + h}")
    d.free()


@pytest.mark.parametrize("solver", ["Euler", "CVode"])
def test_model_exchange_through_fmpy_events(fmu, solver):
    rows = []
    for i, (t0, b, k) in enumerate(SCHEDULE):  # a jump: the old and the new value at the same time
        if i:
            rows.append((t0, *SCHEDULE[i - 1][1:]))
        rows.append((t0, b, k))
    rows.append((1.0, *SCHEDULE[-1][1:]))
    signals = np.array(rows, dtype=[("time", float), ("b", bool), ("k", np.int32)])
    result = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver=solver, step_size=0.01, stop_time=1.0,
                          output_interval=0.05, input=signals, output=["x", "y", "n", "changes", "last"])
    for row in result[1:]:  # the record right at a switching time may be the left limit's: skip those
        if any(abs(row["time"] - t0) < 1e-9 for t0, _, _ in SCHEDULE):
            continue
        want = expected(row["time"])
        np.testing.assert_allclose([row[n] for n in want], list(want.values()), atol=1e-9, err_msg=str(row["time"]))


def test_model_exchange_refuses_a_change_in_continuous_time_mode(fmu):
    log = []
    d = Driven(fmu, "me", log=log)
    with pytest.raises(FMICallException):
        d.set("b", True)
    assert "cannot be set in continuous-time mode" in log[-1][1]


def test_model_exchange_event_mode_needs_the_event_iteration(fmu):
    log = []
    d = Driven(fmu, "me", log=log)
    d.fmu.enterEventMode()
    d.set("b", True)
    with pytest.raises(FMICallException):
        d.fmu.enterContinuousTimeMode()
    assert "call fmi" in log[-1][1] and "DiscreteStates first" in log[-1][1]
    d = Driven(fmu, "me")
    d.fmu.enterEventMode()
    d.set("b", True)
    info = d.fmu.newDiscreteStates() if not d.fmi3 else d.fmu.updateDiscreteStates()
    assert not info[0]  # converged in one call
    d.fmu.enterContinuousTimeMode()
    assert d.get(["n"])[0] == 1


def test_a_setter_of_another_type_is_an_error(fmu):
    log = []
    d = Driven(fmu, "cs", log=log)
    real = d.fmu.setFloat64 if d.fmi3 else d.fmu.setReal
    with pytest.raises(FMICallException):
        real([d.vr["b"]], [1.0])
    assert "b is a Boolean: it cannot be set as a Real" in log[-1][1]
    d = Driven(fmu, "cs", log=log)
    with pytest.raises(FMICallException):
        d.fmu.setBoolean([d.vr["k"]], [True])
    assert "k is a Integer: it cannot be set as a Boolean" in log[-1][1]


def test_der_of_an_integer_input_is_refused(tmp_path):
    with pytest.raises(ModelError, match=r"DiscreteInputs.mo:\d+: .*der\(\) of the Integer 'k'"):
        build([MODELS], "DiscreteInputs.DerOfInteger", tmp_path)


@pytest.mark.parametrize("plant", [{}, {"interface": "me"}, {"interface": "me", "solver": {"method": "DOPRI5"}}],
                         ids=["cs", "me-cvode", "me-dopri5"])
def test_a_boolean_connection_from_another_fmu_through_the_master(tmp_path, plant):
    fmu = build([MODELS], "DiscreteInputs.Switch", tmp_path)
    source = build([MODELS], "DiscreteInputs.Toggle", tmp_path)
    sc = {"experiment": {"stop_time": 1.0, "step_size": 0.05},
          "slaves": {"src": {"fmu": str(source)}, "plant": {"fmu": str(fmu), **plant}},
          "connections": [{"from": "src.on", "to": "plant.b"}],
          "outputs": {"variables": ["src.on", "plant.x", "plant.n"]}}
    r = cosim.simulate(sc, progress=False)
    on = np.asarray(r["src.on"], bool)
    # the master steps the source first (Gauss-Seidel): over the step ending at a record the plant holds
    # the source's output recorded there, and integrates +2 (k's start) where it is true, else -2
    x = np.concatenate([[0.0], np.cumsum(np.where(on[1:], 2.0, -2.0) * 0.05)])
    np.testing.assert_allclose(r["plant.x"], x, atol=1e-12)
    assert on.any() and r["plant.n"][-1] == 1
