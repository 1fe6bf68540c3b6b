"""FMUs ship their C sources: an importer can rebuild the binary (fmpy + CMake) and get the same result."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.build import build_platform_binary


@pytest.mark.parametrize("fmi", [2, 3])
def test_binary_rebuilt_from_sources_gives_identical_results(fmu, fmi, tmp_path):
    unzipped = extract(str(fmu("PitchTest.Axis", fmi)), unzipdir=tmp_path / "fmu")
    run = dict(fmi_type="CoSimulation", stop_time=0.5, start_values={"V": 2.0, "frame.m": 30.0}, output=["angle", "f"])
    shipped = simulate_fmu(unzipped, **run)
    shutil.rmtree(tmp_path / "fmu" / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipped, build_dir=tmp_path / "build")
    rebuilt = simulate_fmu(unzipped, **run)
    assert np.max(np.abs(shipped["angle"])) > 0.01  # something happened
    np.testing.assert_array_equal(rebuilt["angle"], shipped["angle"])
    np.testing.assert_array_equal(rebuilt["f"], shipped["f"])
