"""Events seen by an independent importer: fmpy's own Model Exchange loop (CVode with event
indicators, newDiscreteStates, nextEventTime) and Co-Simulation, against analytic solutions."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from fmus import build
from tests.fmus.language.cases import EXPECTED, all_cases

CASES = {c.model: c for c in all_cases()}
EVENTS = ["Ch08.BouncingBall", "Ch08.WhenCounter", "Ch08.Sampled", "Ch04.BooleanVariable", "Ch08.IfTime",
          "Ch03.SteppingBuiltins", "Ch08.IfStateDerivative", "Ch08.IfElseifResidual",
          "Ch08.IfBooleanCondition"]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    root = tmp_path_factory.mktemp("events")
    cache = {}

    def get(model, fmi):
        if (model, fmi) not in cache:
            case = CASES[model]
            cache[model, fmi] = build([case.path], model, root / f"fmi{fmi}", fmi_version=fmi)
        return cache[model, fmi]
    return get


def _compare(result, model, tol):
    t = result["time"]
    for name, f in EXPECTED[model].outputs.items():
        want = np.broadcast_to(f(t), t.shape)
        # right after an event an importer reports both sides at the same instant; compare away from them
        away = np.ones_like(t, bool)
        for te in _event_times(model):
            away &= np.abs(t - te) > 1e-6
        err = np.abs(np.asarray(result[name], float) - want)[away]
        assert err.max() <= tol, f"{model} {name}: max error {err.max():.3g}"


def _event_times(model):
    return {"Ch08.BouncingBall": [np.sqrt(2 / 9.81)], "Ch08.WhenCounter": [np.log(2)],
            "Ch08.Sampled": list(np.arange(0, 1.01, 0.1)), "Ch04.BooleanVariable": [0.5],
            "Ch08.IfTime": [0.5, 0.8], "Ch03.SteppingBuiltins": _stepping_jumps(),
            "Ch08.IfStateDerivative": [0.5], "Ch08.IfElseifResidual": [0.3, 0.6],
            "Ch08.IfBooleanCondition": [0.5]}[model]


def _stepping_jumps():
    """Where Ch03.SteppingBuiltins jumps on [0, 1]: its arguments' integer crossings, sign()'s switch."""
    n = np.arange(-40, 41)
    arguments = [(4, 0), (3, -0.5), (2.5, 0), (-2.2, 0), (3.5, -1.75), (5 / 1.3, 0), (4 / 0.7, -2 / 0.7)]
    times = [(n - b) / a for a, b in arguments] + [np.array([0.4])]
    times = np.concatenate(times)
    return list(times[(times >= 0) & (times <= 1)])


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", EVENTS)
def test_model_exchange_events_through_fmpy(fmus, model, fmi):
    path = fmus(model, fmi)
    md = read_model_description(str(path))
    if model != "Ch08.Sampled":
        assert md.numberOfEventIndicators >= 1
    result = simulate_fmu(path, fmi_type="ModelExchange", stop_time=1.0, output_interval=1 / 37,
                          relative_tolerance=1e-8, output=list(EXPECTED[model].outputs))
    _compare(result, model, 1e-5)


@pytest.mark.parametrize("model", EVENTS)
def test_co_simulation_events_through_fmpy(fmus, model):
    result = simulate_fmu(fmus(model, 2), fmi_type="CoSimulation", stop_time=1.0, output_interval=1 / 37,
                          relative_tolerance=1e-10, output=list(EXPECTED[model].outputs))
    _compare(result, model, 1e-7)


def test_bouncing_ball_bounces_where_the_analytic_solution_does(fmus):
    """The CS integrator locates the bounce to round-off: v jumps inside one communication step."""
    result = simulate_fmu(fmus("Ch08.BouncingBall", 2), fmi_type="CoSimulation", stop_time=1.0,
                          output_interval=1e-3, relative_tolerance=1e-10, output=["h", "v"])
    outputs = EXPECTED["Ch08.BouncingBall"].outputs
    assert np.max(np.abs(result["h"] - outputs["h"](result["time"]))) < 1e-8
    assert np.max(np.abs(result["v"] - outputs["v"](result["time"]))) < 1e-7


@pytest.mark.parametrize("fmi", [2, 3])
def test_terminal_fires_when_the_importer_terminates(fmus, fmi):
    from tests.fmus.drive import Driven
    d = Driven(fmus("Ch08.WhenTerminal", fmi), "cs", tolerance=1e-10)
    for k in range(37):
        d.fmu.doStep(k / 37, 1 / 37)
    assert d.get(["last"])[0] == 0.0
    d.fmu.terminate()
    assert d.get(["last"])[0] == pytest.approx(np.exp(-1.0), rel=1e-9)
    d.fmu.freeInstance()


@pytest.mark.parametrize("wrapped, indicators", [(False, 2), (True, 0)])
def test_floor_generates_events_unless_in_no_event(tmp_path, wrapped, indicators):
    """floor() of time: two indicators (the bounds of its interval); noEvent(floor()): none."""
    expr = "noEvent(floor(4 * time))" if wrapped else "floor(4 * time)"
    (tmp_path / "F.mo").write_text(f"model F\n  Real y;\nequation\n  y = {expr};\nend F;\n")
    md = read_model_description(str(build([tmp_path / "F.mo"], "F", tmp_path / "out")))
    assert md.numberOfEventIndicators == indicators


_TERMINATIONS = {"Ch08.Terminate": (0.5, "ch08_equations.mo:"), "Ch11.WhenStatement": (1.0, "five samples")}


def _co_simulation_until_terminated(d, fmi, h=0.1):
    """doStep until the FMU asks to stop: (step status, the time it stopped at)."""
    import ctypes
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated
    for k in range(20):
        if fmi == 3:
            _, terminate, early, last = d.fmu.doStep(k * h, h)
            if terminate:
                assert not early
                return "terminated", last
            continue
        status = d.fmu.dll.fmi2DoStep(d.fmu.component, ctypes.c_double(k * h), ctypes.c_double(h), 1)
        if status:
            terminated, last = ctypes.c_int(), ctypes.c_double()
            assert d.fmu.dll.fmi2GetBooleanStatus(d.fmu.component, fmi2Terminated, ctypes.byref(terminated)) == 0
            assert d.fmu.dll.fmi2GetRealStatus(d.fmu.component, fmi2LastSuccessfulTime, ctypes.byref(last)) == 0
            return ("terminated" if status == 2 and terminated.value else f"status {status}"), last.value
    return "ran through", None


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", list(_TERMINATIONS))
def test_terminate_stops_co_simulation_at_its_event(fmus, model, fmi):
    """doStep stops at the event: FMI 2 fmi2Discard + fmi2Terminated, FMI 3 terminateSimulation;
    the last successful time is the event's, and the message is logged."""
    from tests.fmus.drive import Driven
    at, words = _TERMINATIONS[model]
    log = []
    d = Driven(fmus(model, fmi), "cs", tolerance=1e-10, log=log)
    outcome, last = _co_simulation_until_terminated(d, fmi)
    assert outcome == "terminated" and last == pytest.approx(at, abs=1e-9)
    if model == "Ch08.Terminate":
        assert d.get(["x"])[0] == pytest.approx(at, abs=1e-9)
    assert any("terminate() at t=" in text and words in text for _, text in log), log
    d.fmu.terminate()
    d.fmu.freeInstance()


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", list(_TERMINATIONS))
def test_terminate_ends_model_exchange_through_fmpy(fmus, model, fmi):
    """fmpy's own loop stops where newDiscreteStates/updateDiscreteStates says terminateSimulation."""
    result = simulate_fmu(fmus(model, fmi), fmi_type="ModelExchange", stop_time=2.0, output_interval=1 / 37,
                          relative_tolerance=1e-8, output=list(EXPECTED[model].outputs))
    assert result["time"][-1] == pytest.approx(_TERMINATIONS[model][0], abs=1e-9)


@pytest.mark.parametrize("interface", ["cs", "me"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_terminate_ends_a_run_of_the_master_there(fmus, fmi, interface):
    import cosim
    scenario = {"experiment": {"stop_time": 0.96, "step_size": 0.03},
                "slaves": {"m": {"fmu": str(fmus("Ch08.Terminate", fmi)), "interface": interface}},
                "outputs": {"variables": ["m.x"]}}
    r = cosim.simulate(scenario, progress=False)
    assert r.status == "terminated" and r.info["terminated_by"] == "m"
    assert r.info["termination_time"] == pytest.approx(0.5, abs=1e-6)


@pytest.mark.parametrize("fmi, h", [(2, 0.5), (3, 0.5), (2, 0.01)])
def test_delay_is_exact_whatever_the_communication_step(fmus, fmi, h):
    """Steps shorter than the delay keep the delayed time in the recorded past; Model Exchange is not offered."""
    from tests.fmus.drive import simulate_cs
    path = fmus("Ch03.Delay", fmi)
    assert read_model_description(str(path)).modelExchange is None
    t, y = simulate_cs(path, 2.0, h, ["y", "x", "z"])
    for k, (name, f) in enumerate(EXPECTED["Ch03.Delay"].outputs.items()):
        assert np.max(np.abs(y[:, k] - f(t))) < 1e-6, name


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("h", [0.03, 0.35])
def test_delay_of_an_input_reads_the_inputs_as_set(fmus, fmi, h):
    """u set at each communication point and held over the step: delay(u, 0.1) is the value set at the
    last point before t - 0.1 (exact, h = 0.03 puts no t - 0.1 on a point), and x = integral of
    delay(3 u, 0.25) is the integral of that staircase, shifted. The first values are the start value, 2."""
    from tests.fmus.drive import simulate_cs

    def u(t):
        return np.sin(3 * t) + 0.5
    t, y = simulate_cs(fmus("Ch03.DelayOfInput", fmi), 2.1, h, ["y", "x"], inputs=lambda t: {"u": u(t)})

    def held(s):  # the input at s: the value set at the last point at or before s (2 before any)
        k = np.floor(np.asarray(s) / h + 1e-9)
        return np.where(np.asarray(s) < 0, 2.0, u(k * h))
    assert np.max(np.abs(y[:, 0] - held(t - 0.1))) < 1e-12

    def integral(T):  # exact: the staircase's value on each piece between its jumps at 0.25 + k h
        edges = np.unique(np.concatenate([[0.0, T], 0.25 + h * np.arange(round(T / h) + 1)]))
        edges = edges[edges <= T]
        return float(np.sum(3 * held((edges[:-1] + edges[1:]) / 2 - 0.25) * np.diff(edges)))
    # the delayed staircase's jumps are no events: the steps over them are only error-controlled (7e-7 seen)
    assert np.max(np.abs(y[:, 1] - [integral(T) for T in t])) < 1e-5
