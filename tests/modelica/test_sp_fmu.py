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


def _exact_base_lag(fmu, rate_slope):
    """Max |theta| error of the PitchAxis FMU under base motion alone (2 deg at 1.3 rad/s), 10 s in 1 ms
    Co-Simulation steps, against a solve_ivp run of the same equations under the exact base motion, and
    the frame's swing (rad). ``theta_b`` and ``der(theta_b)`` are set at each communication point; with
    ``rate_slope`` the base acceleration too, as the slope of ``der(theta_b)``
    (``fmi2SetRealInputDerivatives``, order 1), so the FMU extrapolates the rate inside the step as well."""
    A, W, h = np.radians(2.0), 1.3, 1e-3
    zero = dict.fromkeys(refm.pitch_scenario(0.0), 0.0)

    def base(t):
        return {**zero, "theta_b": A * np.sin(W * t), "der(theta_b)": A * W * np.cos(W * t)}

    t = np.arange(10001) * h
    want = refm.simulate_pitch(t, inputs=base)["theta"]
    # the base inputs before initialization: the frame starts at rest relative to the moving base
    d = Driven(fmu, "cs", {**SMOOTH_NO_STOPS, "theta_b": base(0.0)["theta_b"], "der(theta_b)": base(0.0)["der(theta_b)"]},
               tolerance=1e-10)
    got = [d.get(["theta"])[0]]
    for tk in t[:-1]:
        for name in ("theta_b", "der(theta_b)"):
            d.set(name, base(tk)[name])
        if rate_slope:
            d.fmu.setRealInputDerivatives([d.vr["der(theta_b)"]], [1], [-A * W**2 * np.sin(W * tk)])
        d.fmu.doStep(tk, h)
        got.append(d.get(["theta"])[0])
    d.free()
    return np.max(np.abs(np.array(got) - want)), np.ptp(want)


def test_pitch_axis_follows_the_exact_base_motion_when_given_its_derivatives(fmus):
    """The absolute states see the base only through the relative motion: friction and back EMF take
    the base rate der(theta_b). Given its slope (the base acceleration) the FMU extrapolates it inside
    each step and the frame stays within 3e-8 rad of the exact base motion's (9.8e-9 measured; the
    relative states, extrapolated with der(theta_b,2), gave 2.7e-7). With der(theta_b) only set, as
    the scenarios do, the rate is held over each step, as bad as holding theta_b: 4.5e-5 (bound 6e-5)."""
    err, swing = _exact_base_lag(fmus["PitchAxis"], rate_slope=True)
    assert swing > 0.06                            # the frame really moves with the base
    assert err < 3e-8
    held, _ = _exact_base_lag(fmus["PitchAxis"], rate_slope=False)
    assert err * 1000 < held < 6e-5
