"""The loop design: margins checked on an independent realization, the FMU against its linearization."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from fmpy import simulate_fmu

from experiments import design

pytestmark = pytest.mark.skipif(not design.PITCH_AXIS.exists(), reason="run `make fmus`")


@pytest.fixture(scope="module")
def designed():
    return design.design()


def test_linearization_has_the_physical_coefficients():
    # the directional derivatives against the equations of docs/modelica/PitchAxis.md with the library's
    # defaults: L di/dt = u - R i - k_e w_rel, J dw_rel/dt = k_t i - d w_rel - m g z_cg phi (level, base still)
    plant = design.linearize()
    A = plant.A
    assert A[0, 0] == pytest.approx(-4.0 / 4e-3)          # -R/L
    assert A[0, 2] == pytest.approx(-1.2 / 4e-3)          # -k_e/L
    assert A[2, 0] == pytest.approx(1.2 / 2.0)            # k_t/J
    assert A[2, 2] == pytest.approx(-0.5 / 2.0)           # -d/J (Coulomb off)
    assert A[2, 1] == pytest.approx(-50 * 9.80665 * 1e-3 / 2.0)  # -m g z_cg / J
    # theta_acc reads the lever arm: r3/g times the angular acceleration (r3 = -0.1 m)
    theta_acc = control.tf(plant[1, 0])
    zeros = np.sort(np.abs(np.real(control.zeros(theta_acc))))
    assert zeros == pytest.approx([math.sqrt(9.80665 / 0.1)] * 2, rel=2e-2)


def test_closed_loops_have_the_designed_margins(designed):
    d, systems = designed
    t = design.Targets()
    # the design's own numbers hit the targets
    assert d.crossover_hz == pytest.approx(t.crossover_hz, rel=1e-3)
    assert d.phase_margin_deg == pytest.approx(t.phase_margin_deg, abs=0.1)
    assert d.rate_crossover_hz == pytest.approx(t.rate_crossover_hz, rel=1e-3)
    # independent realization: the converter as a 6th-order Padé delay of 20 ms, margins by control.margin
    c_pos = control.tf([d.kp_pos, d.ki_pos], [1, 0])
    num, den = control.pade(design.ADC_PERIOD, 6)
    loop = c_pos * systems["to_acc"] * control.tf(num, den)
    w = np.logspace(-2, math.log10(math.pi / design.ADC_PERIOD), 4000)
    gm, pm, _, _, wgc, _ = control.stability_margins(control.frd(loop, w))
    assert wgc / (2 * math.pi) == pytest.approx(t.crossover_hz, rel=0.02)
    assert pm == pytest.approx(t.phase_margin_deg, abs=2.0)
    assert 20 * math.log10(gm) > 6.0
    # the closed position loop is stable (all poles in the left half plane)
    closed = control.feedback(loop, 1)
    assert np.max(np.real(control.poles(closed))) < 0


def test_fmu_step_matches_the_linear_prediction_at_small_amplitude():
    # open loop, friction of the design model: 0.05 V on the motor for 2 s
    plant = design.linearize()
    t = np.linspace(0.0, 2.0, 2001)
    lin = control.forced_response(plant, t, 0.05 * np.ones_like(t))
    signals = np.array([(0.0, 0.05)], dtype=[("time", float), ("u", float)])
    res = simulate_fmu(str(design.PITCH_AXIS), stop_time=2.0, output_interval=1e-3, input=signals,
                       start_values=dict(design.DESIGN_PARAMETERS), output=["w_gyro", "theta"], fmi_type="CoSimulation")
    for row, name in ((0, "w_gyro"), (2, "theta")):
        expected = np.interp(res["time"], lin.time, lin.outputs[row])
        scale = np.max(np.abs(expected))
        assert scale > 0
        assert np.max(np.abs(res[name] - expected)) < 0.01 * scale, name
