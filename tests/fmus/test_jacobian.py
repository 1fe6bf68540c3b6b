"""Directional derivatives (FMI 2 and 3) against the hand-derived Jacobian of the pitch axis."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from tests.fmus.drive import Driven
from tests.fmus.test_trajectories import G, PITCH

STATES = ["motor.i", "frame.phi", "frame.w"]
INPUTS = ["V", "tau_d"]
ROWS = ["der(motor.i)", "der(frame.phi)", "der(frame.w)", "f", "angle"]


def analytic(p, x):
    i, phi, w = x
    sech2 = 1.0 / np.cosh(w / p["ws"]) ** 2
    dwdw = -(p["d"] + p["tc"] / p["ws"] * sech2) / p["J"]
    A = np.array([[-p["R"] / p["L"], 0, -p["k"] / p["L"]],
                  [0, 0, 1],
                  [p["k"] / p["J"], -p["m"] * G * p["l"] * np.cos(phi) / p["J"], dwdw]])
    B = np.array([[1 / p["L"], 0], [0, 0], [0, 1 / p["J"]]])
    C = np.array([p["r"] * A[2] + [0, G * np.cos(phi), 0], [0, 1, 0]])
    D = np.array([p["r"] * B[2], [0, 0]])
    return np.block([[A, B], [C, D]])


def jacobian(d: Driven, rows, knowns) -> np.ndarray:
    unknown = [d.vr[n] for n in rows]
    known = [d.vr[n] for n in knowns]
    out = np.zeros((len(rows), len(knowns)))
    for j in range(len(knowns)):
        seed = [1.0 if k == j else 0.0 for k in range(len(knowns))]
        out[:, j] = d.fmu.getDirectionalDerivative(unknown, known, seed)
    return out


@pytest.mark.parametrize("fmi", [2, 3])
def test_directional_derivatives_match_the_analytic_jacobian(fmu, fmi):
    d = Driven(fmu("PitchTest.Axis", fmi), "me")
    x = [0.7, 0.3, 0.004]  # w comparable to the Coulomb smoothing speed: a non-trivial slope
    d.fmu.setContinuousStates((ctypes.c_double * 3)(*x), 3)
    d.set("V", 1.5)
    d.set("tau_d", -0.2)
    J = jacobian(d, ROWS, STATES + INPUTS)
    np.testing.assert_allclose(J, analytic(PITCH, x), rtol=1e-12, atol=1e-12)
    d.free()


def test_directional_derivative_through_a_nonlinear_loop(fmu):
    d = Driven(fmu("Loops.NonlinearLoop", 2), "me")
    d.set("u", 0.25)
    z = d.get(["z"])[0]
    J = jacobian(d, ["der(x)"], ["x", "u"])
    slope = -1.0 / (3 * z**2 + 1)  # z^3 + z = x + u, der(x) = -z
    np.testing.assert_allclose(J, [[slope, slope]], rtol=1e-12)
    d.free()
