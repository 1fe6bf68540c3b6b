"""Fixtures: small FMUs built once per session from tests/cosim/models with our compiler."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

MODELS = Path(__file__).parent / "models"

# parameters of Mass1 + Mass2Coupling = TwoMasses (see the .mo files)
M1, K1, D1, M2, K, D = 1.0, 10.0, 0.2, 0.5, 20.0, 0.1
X0 = np.array([0.1, 0.0, 0.0, 0.0])  # x1, v1, x2, v2


def two_masses_exact(t: np.ndarray) -> np.ndarray:
    """Analytic solution (matrix exponential) of the linear two-mass system: rows x1, v1, x2, v2."""
    a = np.array([
        [0, 1, 0, 0],
        [(-K1 - K) / M1, (-D1 - D) / M1, K / M1, D / M1],
        [0, 0, 0, 1],
        [K / M2, D / M2, -K / M2, -D / M2],
    ])
    return np.column_stack([scipy.linalg.expm(a * ti) @ X0 for ti in np.atleast_1d(t)])


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Build the test FMUs (FMI 2, and Mass1/TwoMasses also as FMI 3)."""
    fmus = pytest.importorskip("fmus")
    out = tmp_path_factory.mktemp("fmus")
    built = {}
    for name in ("Mass1", "Mass2Coupling", "TwoMasses", "Failing", "Follower"):
        built[name] = fmus.build([MODELS / f"{name}.mo"], name, out / "fmi2", fmi_version=2)
    for name in ("Mass1", "Mass2Coupling", "TwoMasses"):
        built[name + "3"] = fmus.build([MODELS / f"{name}.mo"], name, out / "fmi3", fmi_version=3)
    return built


@pytest.fixture(scope="session")
def cfmus(tmp_path_factory):
    """The C test FMUs (bouncing ball, stair, feedthrough), FMI 2 and 3, built once with gcc.

    Keys ``"BouncingBall"`` (FMI 2) and ``"BouncingBall3"`` (FMI 3), and so on.
    """
    from . import cfmu

    out = tmp_path_factory.mktemp("cfmus")
    return {path.stem: path for m in cfmu.MODELS.values() for path in (cfmu.build(m, v, out) for v in (2, 3))}
