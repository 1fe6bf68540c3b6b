"""Events in the compiled Dormand–Prince Model Exchange path (method ``DOPRI5``): state events
located on the dense output, step events, termination, a chattering model; and PitchAxis as
Model Exchange against its own Co-Simulation across stick–slip transitions and end-stop contacts.

References: the analytic event times of the ``RootCases`` test FMU, the scipy path (DOP853 with
the same bisection in Python), ``fmpy.simulate_fmu`` (CVode), and PitchAxis's Co-Simulation
(the FMU's own integrator with its own event location).
"""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest

import cosim
from cosim import native
from cosim.cli import main
from cosim.slaves.factory import open_fmu

from .test_events import run

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(native.load() is None, reason="DOPRI5 runs in the compiled inner loop (no gcc)")
TIGHT = {"rtol": 1e-10, "atol": 1e-12}
# RootCases: x = e^t; z0 crosses at ln a, z1 and z2 at ln b (together), z3 touches zero at ln c,
# z4 is negative only at t = 1.5 (two events there: entering and leaving the glitch)
EVENT_TIMES = np.log([1.35, 2.0, 2.0, 3.3]).tolist() + [1.5]


def _events(r) -> tuple[list[int], np.ndarray]:
    """Per indicator of the RootCases FMU: how many events changed it, and the time of the last."""
    return [int(r[f"s.n{i}"][-1]) for i in range(5)], np.array([r[f"s.t{i}"][-1] for i in range(5)])


@pytest.mark.parametrize("fmi", ["", "3"])
def test_indicator_events_are_located_as_the_analytic_times_and_the_scipy_path(cfmus, fmi):
    fmu = cfmus["RootCases" + fmi]
    r = run(fmu, "me", stop=2.0, step=0.01, solver={"method": "DOPRI5", **TIGHT})
    counts, times = _events(r)
    assert counts == [1, 1, 1, 1, 2]
    # rtol 1e-10 on x = e^t moves a crossing of a - x by ~1e-10 s; the bisection's bracket is 1e-12 s
    np.testing.assert_allclose(times, EVENT_TIMES, rtol=0, atol=1e-9)
    assert times[1] == times[2]                        # both indicators in one event
    np.testing.assert_allclose(r["s.x"], np.exp(r.time), rtol=1e-9)
    # the scipy path locates with the same bisection (in Python) on its own interpolant
    ref = run(fmu, "me", stop=2.0, step=0.01, solver={"method": "DOP853", **TIGHT})
    ref_counts, ref_times = _events(ref)
    assert ref_counts == counts
    np.testing.assert_allclose(times, ref_times, rtol=0, atol=1e-11)
    # fmpy (CVode's root finding) agrees on the crossings; it sees the touch (z3) only at the
    # end of its step, so that event can be late there but never early
    f = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", relative_tolerance=1e-10, output_interval=0.01,
                          validate=False)
    assert [int(f[f"n{i}"][-1]) for i in range(5)] == counts
    np.testing.assert_allclose([f[f"t{i}"][-1] for i in range(3)], times[:3], rtol=0, atol=1e-8)
    assert f["t3"][-1] >= times[3] - 1e-9


@pytest.mark.parametrize("fmi", ["", "3"])
def test_step_events_after_every_accepted_step_and_termination(cfmus, fmi):
    # StepTally counts completedIntegratorStep calls, asks for event mode at every 7th, and to
    # terminate at the first step ending at or after t_stop = 1.55
    s = open_fmu("s", cfmus["StepTally" + fmi], "me", solver={"method": "DOPRI5"})
    ex = cosim.Execution(cosim.System([s], [], 100_000_000), 0, 2_000_000_000, outputs=["s.steps", "s.step_events", "s.x"])
    r = ex.run()
    steps = int(r["s.steps"][-1])
    assert steps == s._dopri.accepted > 16            # once per accepted step, more than the 16 communication steps
    assert r["s.step_events"][-1] == steps // 7 == s.events
    assert r.status == "terminated" and 1.55 <= s.stopped_at <= 1.6 + 1e-12
    assert r["s.x"][-1] == pytest.approx(s.stopped_at, abs=1e-12)  # x = t, integrated exactly
    # CVode (in one-step mode) calls it after each of its own accepted steps: the same rules
    c = run(cfmus["StepTally" + fmi], "me", stop=2.0, step=0.1)
    assert c["s.steps"][-1] > 16 and c["s.step_events"][-1] == c["s.steps"][-1] // 7
    assert c.status == "terminated" and 1.55 <= c.info["termination_time"] <= 1.6 + 1e-12


@pytest.mark.parametrize("fmi", ["", "3"])
def test_no_completed_integrator_step_when_the_fmu_needs_none(cfmus, fmi):
    r = run(cfmus["StepTallyQuiet" + fmi], "me", stop=2.0, step=0.1, solver={"method": "DOPRI5"})
    assert r.status == "completed" and r["s.steps"][-1] == 0
    np.testing.assert_allclose(r["s.x"], r.time, rtol=0, atol=1e-12)


def test_a_chattering_model_is_a_clear_error(cfmus, tmp_path, capsys):
    # the ball without a resting speed bounces ever faster (Zeno, accumulating at 2.56 s): the
    # slave gives up with a message (the scipy methods and CVode let the ball fall through the floor)
    sc = tmp_path / "zeno.toml"
    sc.write_text(f'[experiment]\nstop_time = 3.0\nstep_size = 0.01\n[slaves.s]\nfmu = "{cfmus["BouncingBall"]}"\n'
                  'interface = "me"\nsolver = { method = "DOPRI5" }\nparameters = { v_min = 0.0 }\n')
    assert main(["run", str(sc), "--out", str(tmp_path), "--no-progress"]) != 0
    err = capsys.readouterr().err
    assert "more than 10000 events in one step" in err and "Traceback" not in err


# --- PitchAxis: Model Exchange (DOPRI5) against its own Co-Simulation -----------------------
PITCH = ROOT / "fmus" / "build" / "PitchAxis.fmu"
PITCH_OUT = ["s.frame.phi", "s.frame.w_rel", "s.bearing.mode", "s.stop.tau"]
# a staircase of disturbance torques that sticks, breaks away, slides and re-sticks the bearing
# (as tests/modelica/test_sp_contact.py) without stops; the motor pushing the frame into the
# +5 deg stop, then the -5 deg one, then letting go
STICK_SLIP = ({"stop.c": 0.0, "stop.d": 0.0},
              [(0.5 * k, "tau_d", v) for k, v in enumerate([0.35, 0.42, 0.0, -0.2, -0.45, 0.1])], 3.0)
END_STOPS = ({}, [(0.0, "u", 12.0), (0.4, "u", -12.0), (1.0, "u", 0.0)], 2.0)


def _pitch(interface: str, case) -> cosim.Result:
    """PitchAxis alone at 1 ms steps, tolerance 1e-10, its inputs set by the case's scheduled events."""
    params, events, stop = case
    slave = {"fmu": str(PITCH), "interface": interface, "parameters": params}
    if interface == "me":
        slave["solver"] = {"method": "DOPRI5", **TIGHT}
    else:
        slave["tolerance"] = TIGHT["rtol"]
    sc = {"experiment": {"stop_time": stop, "step_size": 1e-3}, "slaves": {"s": slave},
          "events": [{"time": t, "variable": f"s.{v}", "value": x} for t, v, x in events],
          "outputs": {"variables": PITCH_OUT}}
    return cosim.simulate(sc, progress=False)


@pytest.mark.skipif(not PITCH.is_file(), reason="platform FMUs not built: run `make fmus`")
@pytest.mark.parametrize("case", [STICK_SLIP, END_STOPS], ids=["stick-slip", "end-stops"])
def test_pitch_axis_model_exchange_equals_its_co_simulation(case):
    cs, me = _pitch("cs", case), _pitch("me", case)
    mode = cs["s.bearing.mode"]
    assert np.count_nonzero(np.diff(mode)) >= 4          # the case switches the bearing's mode
    if case is END_STOPS:
        assert (cs["s.stop.tau"] > 0).any() and (cs["s.stop.tau"] < 0).any()   # both stops pushed
    # the same modes and contacts at the same communication points
    np.testing.assert_array_equal(me["s.bearing.mode"], mode)
    np.testing.assert_array_equal(me["s.stop.tau"] != 0, cs["s.stop.tau"] != 0)
    # two integrators at rtol 1e-10 (both Dormand–Prince, different step control and event
    # location): 3e-10 rad apart at the stops' stiff contacts, 1e-14 without them
    np.testing.assert_allclose(me["s.frame.phi"], cs["s.frame.phi"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(me["s.frame.w_rel"], cs["s.frame.w_rel"], rtol=0, atol=2e-6)
