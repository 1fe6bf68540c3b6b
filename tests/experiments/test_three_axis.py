"""The three-axis levelling study: accelerometer angles, designed gains per axis, a calm run that levels."""

from __future__ import annotations

import math

import pytest

from experiments import three_axis
from experiments.blocks import LevellingAngles

pytestmark = pytest.mark.skipif(not three_axis.THREE_AXIS.exists(), reason="run `make fmus`")


@pytest.mark.parametrize("roll, pitch", [(0.0, 0.0), (0.1, -0.05), (-0.3, 0.2)])
def test_levelling_angles_invert_the_specific_force_of_a_still_tilted_frame(roll, pitch):
    # still frame, Z-Y-X attitude (roll, pitch): f = -g * down, down = (-sin θ, sin φ cos θ, cos φ cos θ)
    g = 9.80665
    block = LevellingAngles()
    block["f1"], block["f2"], block["f3"] = (g * math.sin(pitch), -g * math.sin(roll) * math.cos(pitch),
                                             -g * math.cos(roll) * math.cos(pitch))
    block.step(0.0, 1e-3)
    assert block["roll"] == pytest.approx(roll, abs=1e-12)
    assert block["pitch"] == pytest.approx(pitch, abs=1e-12)


def test_each_axis_gets_the_designed_margins():
    for axis in ("roll", "pitch"):
        g = three_axis.axis_gains(axis)
        assert g["crossover_hz"] == pytest.approx(0.4, rel=1e-3)
        assert g["phase_margin_deg"] == pytest.approx(60.0, abs=0.1)
        assert g["gain_margin_db"] > 6.0


def test_calm_run_levels_roll_and_pitch():
    # no turbulence (vibration only): from 3° in roll and pitch to level within the first 10 s
    m = three_axis.turbulence_case({"W20": 0.0, "duration": 16.0}, 1)
    assert m["roll_max"] < 0.3 and m["pitch_max"] < 0.3
    assert m["base_roll_sigma"] < 0.01
