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


#: A filter model like seed 0's of the full bench run (ARIMA(3,1,1) + white noise, degrees).
_MODEL = {"order": [3, 1, 1], "ar": [-0.47, -0.38, -0.24], "ma": [-0.60], "sigma2": 1.1e-8, "r": 3.6e-4,
          "mean": 0.0, "rate": 50.0, "bse": {"r": 5e-6}}


def test_filtered_arm_design_has_the_designed_margins_with_the_steady_filter(designed):
    from experiments import cases

    raw, _ = designed
    arms = design.arm_designs(_MODEL)
    assert arms["sage_husa"] is arms["adaptive"] and arms["raw"].gains() == raw.gains()
    d, t = arms["sage_husa"], design.Targets()
    ss = cases.filter_model(_MODEL)
    # independent realization: Padé converter, control's own frequency response of the discrete filter
    w = np.logspace(-4, math.log10(math.pi / design.ADC_PERIOD), 6000)
    num, den = control.pade(design.ADC_PERIOD, 6)
    continuous = control.tf([d.kp_pos, d.ki_pos], [1, 0]) * design.design()[1]["to_acc"] * control.tf(num, den)
    kf = design.steady_filter(ss)
    assert kf.isdtime() and kf.dt == pytest.approx(1.0 / 50.0)
    filt = kf.frequency_response(w[w < math.pi / kf.dt])
    w = w[w < math.pi / kf.dt]
    L = np.squeeze(continuous.frequency_response(w).complex) * np.squeeze(filt.complex)
    gm, pm, _, _, wgc, _ = control.stability_margins(control.frd(L, w))
    assert wgc / (2 * math.pi) == pytest.approx(d.crossover_hz, rel=0.02)
    assert pm == pytest.approx(t.phase_margin_deg, abs=2.0)
    assert 20 * math.log10(gm) > 6.0
    # the highest such crossover: the PI zero sits at the least lag allowed (a fifth of the crossover) ...
    assert d.ki_pos / d.kp_pos == pytest.approx(2 * math.pi * d.crossover_hz / 5, rel=0.02)
    # ... and the raw design with this filter has no phase margin left (why the filtered arms need their own)
    _, pm_raw, _ = design._margins(design.position_loop(raw, design.design()[1]["to_acc"], w, filt.complex.squeeze()), w)
    assert pm_raw < 0 < pm and d.crossover_hz < raw.crossover_hz / 10
    # the sampled closed loop is stable, and far slower than the raw one
    closed = design.closed_position_loop(d, None, None, kf)
    assert np.max(np.abs(control.poles(closed))) < 1.0
    assert d.settling_time_s > 10 * raw.settling_time_s
