"""The FMUs built by `fmus` from the library: validation, and results against the reference files.

The reference results (modelica/StabilizedPlatform/Resources/Reference) come from independent
implementations (see make_references.py).  Inputs are held over each communication step, or
extrapolated with their derivative inputs (``theta_b`` with ``der(theta_b)``), as in the references,
so the remaining difference is the FMU's own integration error.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import reference_models as refm
import sp_frontend as fe
from cosim import Connection, Execution, PythonBlock, System
from cosim.slaves.factory import open_fmu
from cosim.slaves.python_block import BlockSlave
from reference_models import ROLL_NO_STOP, SMOOTH_NO_STOPS
from tests.fmus.drive import Driven

REF = fe.LIBRARY / "Resources" / "Reference"


@pytest.mark.parametrize("name", ["PitchAxis", "ThreeAxisPlatform", "AircraftDisturbance"])
def test_fmu_validates(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


@pytest.mark.parametrize("name", ["PitchAxis", "ThreeAxisPlatform", "AircraftDisturbance"])
def test_fmi3_fmu_validates_and_reproduces_fmi2(fmus, fmus3, name):
    assert validate_fmu(str(fmus3[name])) == []
    opt = _opt(name)
    starts = {k: float(v) for k, v in opt.items() if k in ("phi0", "roll0", "pitch0", "azimuth0")}
    inputs = read_csv(str(REF / f"{name}_in.csv")) if (REF / f"{name}_in.csv").exists() else None
    _, res2 = _run(fmus, name, starts, inputs)
    _, res3 = _run(fmus3, name, starts, inputs)
    for n in res2.dtype.names:  # one runtime, one generated model: the versions differ only in API
        np.testing.assert_array_equal(res3[n], res2[n])


def read_csv(path):
    """A reference CSV as a structured array; its names may hold commas (``der(u,2)``), quoted."""
    with open(path, newline="") as f:
        names = next(csv.reader(f))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return np.rec.fromarrays(data.T, names=names)


def _opt(name):
    return dict(line.split(",") for line in (REF / f"{name}_ref.opt").read_text().split())


def _run(fmus, name, start_values, inputs=None):
    opt = _opt(name)
    ref = read_csv(str(REF / f"{name}_ref.csv"))
    res = simulate_fmu(str(fmus[name]), fmi_type="CoSimulation", start_time=0.0,
                       stop_time=float(opt["StopTime"]), step_size=float(opt["StepSize"]),
                       output_interval=float(opt["StepSize"]), start_values=start_values,
                       input=inputs, output=[n for n in ref.dtype.names if n != "time"])
    return ref, res


def _compare(ref, res, rtol):
    for n in ref.dtype.names[1:]:
        got = np.interp(ref["time"], res["time"], res[n])
        scale = max(np.max(np.abs(ref[n])), 1e-3)
        err = np.max(np.abs(got - ref[n])) / scale
        assert err < rtol, f"{n}: max error {err:.2e} of its range"


def test_pitch_axis_fmu_against_independent_reference(fmus):
    inputs = read_csv(str(REF / "PitchAxis_in.csv"))
    # the reference's equations: smooth friction, end stops disabled (its scenario turns the frame to +52 deg)
    ref, res = _run(fmus, "PitchAxis", {"phi0": float(_opt("PitchAxis")["phi0"]), **SMOOTH_NO_STOPS}, inputs)
    # 1e-5 of each signal's range: the FMU integrates at Tolerance 1e-6 (experiment annotation)
    _compare(ref, res, 1e-5)


def test_three_axis_fmu_against_frontend_reference(fmus):
    opt = _opt("ThreeAxisPlatform")
    smooth = {f"bearing{axis}.stickSlip": False for axis in ("Roll", "Pitch", "Azimuth")}  # as the front end runs it
    ref, res = _run(fmus, "ThreeAxisPlatform", {**{k: float(opt[k]) for k in ("roll0", "pitch0", "azimuth0")},
                                                **smooth, **ROLL_NO_STOP})
    _compare(ref, res, 1e-5)


def test_disturbance_fmu_gusts_against_exact_discretization(fmus):
    inputs = read_csv(str(REF / "AircraftDisturbance_in.csv"))
    ref, res = _run(fmus, "AircraftDisturbance", {"h_noise": 0.01}, inputs)
    _compare(ref, res, 1e-4)


BASE_A, BASE_W, BASE_H = np.radians(2.0), 1.3, 1e-3   # base motion alone: 2 deg at 1.3 rad/s, 1 ms steps
BASE_T = np.arange(10001) * BASE_H                    # 10 s


def _base(t):
    """The PitchAxis inputs under the base motion alone (all others 0)."""
    zero = dict.fromkeys(refm.pitch_scenario(0.0), 0.0)
    return {**zero, "theta_b": BASE_A * np.sin(BASE_W * t), "der(theta_b)": BASE_A * BASE_W * np.cos(BASE_W * t)}


def _base_acceleration(t):
    return -BASE_A * BASE_W**2 * np.sin(BASE_W * t)


#: the frame starts at rest relative to the moving base: the base inputs before initialization
_START = {**SMOOTH_NO_STOPS, "theta_b": _base(0.0)["theta_b"], "der(theta_b)": _base(0.0)["der(theta_b)"]}


def _lag(theta):
    """Max |theta| error against a solve_ivp run of the same equations under the exact base motion, and
    the frame's swing (rad)."""
    want = refm.simulate_pitch(BASE_T, inputs=_base)["theta"]
    return np.max(np.abs(np.asarray(theta) - want)), np.ptp(want)


def _exact_base_lag(fmu, rate_slope):
    """The PitchAxis FMU in Co-Simulation driven by hand: ``theta_b`` and ``der(theta_b)`` set at each
    communication point; with ``rate_slope`` the base acceleration too, as the slope of
    ``der(theta_b)`` (``fmi2SetRealInputDerivatives``, order 1), so the FMU extrapolates the rate
    inside the step as well. Returns :func:`_lag`."""
    d = Driven(fmu, "cs", _START, tolerance=1e-10)
    got = [d.get(["theta"])[0]]
    for tk in BASE_T[:-1]:
        for name in ("theta_b", "der(theta_b)"):
            d.set(name, _base(tk)[name])
        if rate_slope:
            d.fmu.setRealInputDerivatives([d.vr["der(theta_b)"]], [1], [_base_acceleration(tk)])
        d.fmu.doStep(tk, BASE_H)
        got.append(d.get(["theta"])[0])
    d.free()
    return _lag(got)


def test_pitch_axis_follows_the_exact_base_motion_when_given_its_derivatives(fmus):
    """The absolute states see the base only through the relative motion: friction and back EMF take
    the base rate der(theta_b). Given its slope (the base acceleration) the FMU extrapolates it inside
    each step and the frame stays within 3e-8 rad of the exact base motion's (9.8e-9 measured; the
    relative states, extrapolated with der(theta_b,2), gave 2.7e-7). With der(theta_b) only set the
    rate is held over each step, as bad as holding theta_b: 4.5e-5 (bound 6e-5)."""
    err, swing = _exact_base_lag(fmus["PitchAxis"], rate_slope=True)
    assert swing > 0.06                            # the frame really moves with the base
    assert err < 3e-8
    held, _ = _exact_base_lag(fmus["PitchAxis"], rate_slope=False)
    assert err * 1000 < held < 6e-5


class _BaseMotion(PythonBlock):
    """The aircraft's base signals, sampled at each step's start (the values of the hand-driven run)."""

    outputs = {"theta_b": 0.0, "q_b": 0.0, "dq_b": 0.0}
    direct_feedthrough = False

    def step(self, t, dt):
        b = _base(t)
        self["theta_b"], self["q_b"], self["dq_b"] = b["theta_b"], b["der(theta_b)"], _base_acceleration(t)


def test_the_master_gives_the_platform_the_base_acceleration_as_the_rate_slope(fmus):
    """The scenarios' connections (q_b into der(theta_b), dq_b as its derivative) in the master give
    the hand-driven run's lag, 9.8e-9 rad (4.5e-5 without the derivative connection)."""
    platform = open_fmu("platform", fmus["PitchAxis"], "cs", tolerance=1e-10, start_values=_START)
    conns = [Connection("base.theta_b", "platform.theta_b"), Connection("base.q_b", "platform.der(theta_b)"),
             Connection("base.dq_b", "platform.der(theta_b)", derivative=1)]
    sysm = System([BlockSlave("base", _BaseMotion()), platform], conns, round(BASE_H * 1e9), feedthrough={"platform": False})
    r = Execution(sysm, 0, round(BASE_T[-1] * 1e9), outputs=["platform.theta"]).run()
    err, _ = _lag(r["platform.theta"])
    assert err < 3e-8
