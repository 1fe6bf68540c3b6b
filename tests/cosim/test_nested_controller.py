"""The nested-loop controller block on its own: loops, limits, anti-windup, modes, bumpless switch."""

from __future__ import annotations

import pytest

from cosim.blocks.nested import NestedLoopController

H = 1e-3


def make(**p):
    c = NestedLoopController(**{"kp_pos": 2.0, "ki_pos": 1.0, "kp_rate": 80.0, "ki_rate": 200.0, "rate_limit": 0.3, **p})
    c.initialize(0.0)
    return c


def run(c, steps, t0=0.0, **inputs):
    for k, v in inputs.items():
        c[k] = v
    for i in range(steps):
        c.step(t0 + i * H, H)
    return c


def test_one_step_is_the_two_pi_laws():
    c = make()
    run(c, 1, levelling=0.01, rate=0.02)
    e = -0.01
    w_cmd = 2.0 * e + 1.0 * e * H
    eps = w_cmd - 0.02
    assert c["rate_command"] == pytest.approx(w_cmd)
    assert c["u"] == pytest.approx(80.0 * eps + 200.0 * eps * H)
    assert c["measurement"] == 0.01 and c["error"] == pytest.approx(e)


def test_rate_command_and_voltage_saturate_without_windup():
    c = make()
    run(c, 2000, levelling=-1.0, rate=0.0)  # far from level, frame not moving: both loops saturate
    assert c["rate_command"] == pytest.approx(0.3)
    assert c["u"] == pytest.approx(24.0)
    # integrators frozen while saturated outward: at level again the command leaves the limits at once
    run(c, 1, t0=2.0, levelling=0.0, rate=0.3)
    assert abs(c["rate_command"]) < 0.05
    assert c["u"] < 24.0


def test_manual_mode_drives_the_rate_loop_and_off_holds_zero():
    c = make(mode="manual")
    run(c, 1, manual_rate=1.0, rate=0.0)
    assert c["rate_command"] == pytest.approx(0.3)  # limited
    c.set("mode", "off")
    run(c, 1, t0=H)
    assert c["u"] == 0.0 and c["rate_command"] == 0.0


@pytest.mark.parametrize("bumpless", [True, False])
def test_switch_from_pos_to_levelling(bumpless):
    # POS says level, the accelerometer says 0.5 deg: the switch steps the error by 8.7 mrad
    c = make(mode="pos", bumpless=bumpless)
    run(c, 500, pos=0.0, levelling=0.0087, rate=0.0)
    before = c["rate_command"]
    c.set("mode", "levelling")
    run(c, 1, t0=0.5)
    jump = abs(c["rate_command"] - before)
    if bumpless:
        assert jump < 1e-4  # only this step's integral increment
    else:
        assert jump == pytest.approx(2.0 * 0.0087, rel=1e-2)


def test_unknown_mode_names_the_valid_ones():
    c = make()
    c.set("mode", "gps")
    with pytest.raises(ValueError, match="pos, levelling, manual, off"):
        c.step(0.0, H)
