"""FMI events with the C test FMUs: the master against the analytic solutions and against
``fmpy.simulate_fmu`` on the same FMU, FMI 2 and 3, Model Exchange and Co-Simulation."""

from __future__ import annotations

import json

import fmpy
import numpy as np
import pytest

import cosim
from cosim.cli import main
from cosim.slaves.factory import open_fmu
from cosim.slaves.integrators import locate_event

G, E, V_MIN = 9.81, 0.7, 0.1


def ball_exact(t: np.ndarray, h0: float = 1.0) -> tuple[np.ndarray, int]:
    """Height of the bouncing ball (flights of 2 v / g, v -> e v at each bounce) and the bounce count."""
    h = np.zeros_like(t)
    t_hit = np.sqrt(2 * h0 / G)
    early = t < t_hit
    h[early] = h0 - 0.5 * G * t[early] ** 2
    v, t0, bounces = E * G * t_hit, t_hit, 1
    while v >= V_MIN:
        t1 = t0 + 2 * v / G
        m = (t >= t0) & (t < t1)
        h[m] = v * (t[m] - t0) - 0.5 * G * (t[m] - t0) ** 2
        v, t0, bounces = E * v, t1, bounces + 1
    return h, bounces


def run(fmu, interface, stop=3.0, step=0.01, **slave):
    sc = {"experiment": {"stop_time": stop, "step_size": step},
          "slaves": {"s": {"fmu": str(fmu), "interface": interface, **slave}}}
    return cosim.simulate(sc, progress=False)


def fmpy_rows(ref, times):
    """fmpy records events twice (before and after); take the last row at each grid time."""
    return np.array([np.flatnonzero(np.isclose(ref["time"], t, rtol=0, atol=1e-9))[-1] for t in times])


@pytest.mark.parametrize("fmi", ["", "3"])
@pytest.mark.parametrize("method, tol", [("CVode", 1e-7), ("DOP853", 1e-9), ("DOPRI5", 1e-9)])
def test_bouncing_ball_me_matches_the_analytic_solution_and_fmpy(cfmus, fmi, method, tol):
    fmu = cfmus["BouncingBall" + fmi]
    r = run(fmu, "me", solver={"method": method, "rtol": 1e-8, "atol": 1e-10})
    h, bounces = ball_exact(r.time)
    np.testing.assert_allclose(r["s.h"], h, rtol=0, atol=tol)
    assert r["s.bounces"][-1] == bounces and r["s.resting"][-1] == 1
    ref = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", relative_tolerance=1e-8, output_interval=0.01,
                            validate=False)
    rows = fmpy_rows(ref, r.time)
    np.testing.assert_allclose(r["s.h"], ref["h"][rows], rtol=0, atol=1e-6)  # fmpy's own CVode error
    np.testing.assert_array_equal(r["s.bounces"], ref["bounces"][rows])


@pytest.mark.parametrize("fmi", ["", "3"])
def test_bouncing_ball_cs_equals_fmpy(cfmus, fmi):
    fmu = cfmus["BouncingBall" + fmi]
    r = run(fmu, "cs")
    ref = fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", output_interval=0.01, validate=False)
    np.testing.assert_allclose(r["s.h"], ref["h"], rtol=0, atol=1e-12)  # the same FMU steps the same way
    h, bounces = ball_exact(r.time)
    np.testing.assert_allclose(r["s.h"], h, rtol=0, atol=1e-9)  # RK4 is exact between bisected bounces
    assert r["s.bounces"][-1] == bounces


@pytest.mark.parametrize("fmi", ["", "3"])
@pytest.mark.parametrize("interface, solver", [("me", None), ("me", {"method": "DOPRI5"}), ("cs", None)])
def test_stair_time_events_and_self_termination(cfmus, fmi, interface, solver):
    # counter = 1 + floor(t); x = integral of counter; the FMU terminates when the counter reaches 10 (t = 9)
    r = run(cfmus["Stair" + fmi], interface, stop=12.0, step=0.1, **({"solver": solver} if solver else {}))
    assert r.status == "terminated" and r.info["terminated_by"] == "s"
    assert r.info["termination_time"] == pytest.approx(9.0, abs=1e-12)
    assert r.time[-1] == pytest.approx(9.0)
    t = r.time[:-1]
    np.testing.assert_array_equal(r["s.counter"][:-1], 1 + np.floor(t + 1e-9))
    k = np.floor(t + 1e-9)
    np.testing.assert_allclose(r["s.x"][:-1], k * (k + 1) / 2 + (k + 1) * (t - k), rtol=0, atol=1e-8)
    # the second event iteration sets `even`
    np.testing.assert_array_equal(r["s.even"][:-1], (1 + k) % 2 == 0)


@pytest.mark.parametrize("fmu, interface, solver", [("Stair3", "cs", None), ("Stair", "me", {"method": "DOPRI5"}),
                                                    ("Stair3", "me", {"method": "DOPRI5"})])
def test_time_events_inside_communication_steps(cfmus, fmu, interface, solver):
    # period 0.37: the events fall inside the 0.1 s steps; a CS FMU returns early at each of them
    # (FMI 3), DOPRI5 stops its integration there
    r = run(cfmus[fmu], interface, stop=2.0, step=0.1, parameters={"period": 0.37}, **({"solver": solver} if solver else {}))
    t = r.time
    k = np.floor(t / 0.37 + 1e-9)
    x = 0.37 * k * (k + 1) / 2 + (k + 1) * (t - 0.37 * k)
    np.testing.assert_allclose(r["s.x"], x, rtol=0, atol=1e-9)
    assert r.status == "completed"


@pytest.mark.parametrize("fmi", ["", "3"])
def test_fmu_that_cannot_handle_a_variable_step_gets_constant_steps_and_no_early_return(cfmus, fmi):
    # StairFixedStep says canHandleVariableCommunicationStepSize = false (FMI 3: no early return
    # either); its fmiDoStep fails on a step unlike the first, its instantiation on earlyReturnAllowed
    r = run(cfmus["StairFixedStep" + fmi], "cs", stop=2.0, step=0.1, parameters={"period": 0.37})
    assert r.status == "completed"
    t = r.time
    k = np.floor(t / 0.37 + 1e-9)
    np.testing.assert_allclose(r["s.x"], 0.37 * k * (k + 1) / 2 + (k + 1) * (t - 0.37 * k), rtol=0, atol=1e-9)


@pytest.mark.parametrize("fmi", ["", "3"])
@pytest.mark.parametrize("method, step", [("CVode", 0.1), ("CVode", 0.5), ("RK45", 0.1)])
@pytest.mark.parametrize("a, b, events", [(0.45, 0.45, 2), (0.3, 0.6, 3)])
def test_several_indicators_at_once_and_one_that_reaches_zero_and_stays(cfmus, fmi, method, step, a, b, events):
    # z_a = a - t and z_b = b - t cross zero (together when a = b); z_c = max(0, 0.8 - t) reaches
    # zero at 0.8 and stays: no sign change, but z > 0 changes, which FMI counts as an event
    fmu = cfmus["Indicators" + fmi]
    params = {"a": a, "b": b, "c": 0.8}
    r = run(fmu, "me", stop=1.0, step=step, solver={"method": method}, parameters=params)
    assert r.statistics.per_slave["s"]["events"] == events
    for name, at in (("a", a), ("b", b), ("c", 0.8)):
        assert r[f"s.n_{name}"][-1] == 1, name
        assert r[f"s.t_{name}"][-1] == pytest.approx(at, abs=1e-9), name
    if a == b:   # one event for both
        assert r["s.t_a"][-1] == r["s.t_b"][-1]
    # fmpy finds the same events; the sign changes at the same times (z_c it places at the end of a
    # CVode step: 0.81 with a 0.5 s output interval, where the master's refinement gives 0.8)
    ref = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", start_values=params, output_interval=step, validate=False)
    for name in ("n_a", "n_b", "n_c", "t_a", "t_b"):
        assert r[f"s.{name}"][-1] == pytest.approx(ref[name][-1], abs=1e-9), name


def test_terminated_run_exits_0_with_a_note_and_keeps_results(cfmus, tmp_path, capsys):
    sc = tmp_path / "stair.toml"
    sc.write_text(f'[experiment]\nstop_time = 12.0\nstep_size = 0.1\n[slaves.s]\nfmu = "{cfmus["Stair"]}"\n')
    assert main(["run", str(sc), "--out", str(tmp_path), "--no-progress"]) == 0
    assert "asked to terminate at t = 9 s" in capsys.readouterr().out
    info = json.loads((tmp_path / "stair.json").read_text())["info"]
    assert info["status"] == "terminated" and info["termination_time"] == 9.0
    assert cosim.load_result(tmp_path / "stair.csv").time[-1] == pytest.approx(9.0)


def test_cvode_keeps_its_history_across_communication_steps(fmu_dir):
    # a smooth linear ODE: a persistent BDF takes a few right-hand sides per 1 ms step, a restart dozens
    costs = {}
    for method in ("CVode", "LSODA"):
        s = open_fmu("m", fmu_dir["TwoMasses"], "me", solver={"method": method, "rtol": 1e-6})
        cosim.Execution(cosim.System([s], [], 1_000_000), 0, 1_000_000_000, outputs=["m.x1"]).run()
        costs[method] = s.function_evaluations / 1000
    assert costs["CVode"] < 5 < costs["LSODA"], costs


def test_event_locator_never_fails():
    z0 = np.array([1.0, 2.0])
    # a crossing at 0.3 and one at 0.6: the first is found
    assert locate_event(lambda t: np.array([0.3 - t, 0.6 - t]), 0.0, 1.0, z0) == pytest.approx(0.3, abs=1e-11)
    # the sign change the step end showed is not on the interpolant: the step end is the event
    assert locate_event(lambda t: np.array([1.0, 1.0]), 0.0, 1.0, z0) == 1.0
    # an indicator that touches zero (z <= 0 is the other side of z > 0)
    assert locate_event(lambda t: np.array([max(0.0, 0.5 - t), 1.0]), 0.0, 1.0, z0) == pytest.approx(0.5, abs=1e-11)
    # leaving zero upwards is an event too
    assert locate_event(lambda t: np.array([t - 0.25, 1.0]), 0.0, 1.0, np.array([0.0, 1.0])) == pytest.approx(0.25, abs=1e-11)
