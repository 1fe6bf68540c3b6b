"""Smoke test of the example scenario on the platform FMUs that `make fmus` builds (`make test` does)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cosim

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "experiments" / "scenarios" / "pitch_levelling.toml"


def test_pitch_levelling_levels_the_frame_from_5_degrees():
    for name in ("PitchAxis", "AircraftDisturbance"):
        assert (ROOT / f"fmus/build/{name}.fmu").is_file(), "platform FMUs not built: run `make fmus`"
    r = cosim.simulate(SCENARIO, stop_time=2.0, progress=False)
    theta = r["platform.theta"]
    assert theta[0] == pytest.approx(np.deg2rad(5.0), abs=1e-3)  # base starts level, gimbal at 5 deg
    assert np.max(np.abs(theta[r.time > 1.0])) < np.deg2rad(1.0)
    assert r.info["order"].index("platform") < r.info["order"].index("controller")
    again = cosim.simulate(SCENARIO, stop_time=2.0, progress=False)
    assert again.data.tobytes() == r.data.tobytes()  # same scenario and seed: bit-identical
