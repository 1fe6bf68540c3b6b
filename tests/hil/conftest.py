"""Fixtures: the PitchAxis FMU, the emulator on a pty, a scripted device on a pty."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.hil.fake_device import FakeDevice

ROOT = Path(__file__).resolve().parents[2]
PITCH_AXIS = ROOT / "fmus" / "build" / "PitchAxis.fmu"
LEVELLING = ROOT / "experiments" / "scenarios" / "pitch_levelling.toml"


@pytest.fixture(scope="session")
def pitch_axis() -> Path:
    if not PITCH_AXIS.is_file():
        pytest.fail(f"{PITCH_AXIS} missing: run `make fmus`")
    return PITCH_AXIS


@pytest.fixture
def emulator(pitch_axis):
    """Factory: ``emulator(*args)`` starts ``python -m cosim.hil.emulator --pty`` and stops it after the test."""
    from cosim.hil.emulated import EmulatorProcess

    procs = []

    def start(*args: str) -> EmulatorProcess:
        procs.append(EmulatorProcess(pitch_axis, *args))
        return procs[-1]

    yield start
    for p in procs:
        p.stop()


@pytest.fixture
def fake_device():
    """Factory: ``fake_device(**options)`` starts a scripted device thread on a pty."""
    devices = []

    def start(**kw) -> FakeDevice:
        devices.append(FakeDevice(**kw))
        devices[-1].start()
        return devices[-1]

    yield start
    for d in devices:
        d.close()
