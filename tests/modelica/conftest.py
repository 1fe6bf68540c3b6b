"""Fixtures for the StabilizedPlatform tests: the library through the front end, and FMUs."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import sp_frontend as frontend  # noqa: E402

SYSTEMS = ("PitchAxis", "ThreeAxisPlatform", "AircraftDisturbance")


@pytest.fixture(scope="session")
def library_path() -> Path:
    return frontend.LIBRARY


@pytest.fixture(scope="session")
def fmus(tmp_path_factory, library_path):
    """Every system built once per session by the project's compiler (``fmus.build``)."""
    from fmus import build  # the compiler: if it cannot be imported, these tests fail, not skip

    out = tmp_path_factory.mktemp("sp_fmus")
    return {name: build([library_path], f"StabilizedPlatform.Systems.{name}", out) for name in SYSTEMS}


@pytest.fixture(scope="session")
def fmus3(tmp_path_factory, library_path):
    """The same systems as FMI 3.0 FMUs."""
    from fmus import build

    out = tmp_path_factory.mktemp("sp_fmus3")
    return {name: build([library_path], f"StabilizedPlatform.Systems.{name}", out, fmi_version=3) for name in SYSTEMS}
