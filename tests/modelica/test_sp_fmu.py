"""The FMUs built by `fmus` from the library: validation, and results against the reference files.

The reference results (modelica/StabilizedPlatform/Resources/Reference) come from independent
implementations (see make_references.py).  Inputs are held over each communication step, as in
the references, so the remaining difference is the FMU's own integration error.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_csv, simulate_fmu
from fmpy.validation import validate_fmu

import sp_frontend as fe
from reference_models import SMOOTH_NO_STOPS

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
    ref, res = _run(fmus, "ThreeAxisPlatform", {**{k: float(opt[k]) for k in ("roll0", "pitch0", "azimuth0")}, **smooth})
    _compare(ref, res, 1e-5)


def test_disturbance_fmu_gusts_against_exact_discretization(fmus):
    inputs = read_csv(str(REF / "AircraftDisturbance_in.csv"))
    ref, res = _run(fmus, "AircraftDisturbance", {"h_noise": 0.01}, inputs)
    _compare(ref, res, 1e-4)
