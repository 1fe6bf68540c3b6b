"""Each system's Modelica equations (run through the front end) against an independent implementation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

import reference_models as ref
import sp_frontend as fe

PITCH = "StabilizedPlatform.Systems.PitchAxis"
DIST = "StabilizedPlatform.Systems.AircraftDisturbance"


def test_pitch_axis_matches_hand_derived_equations():
    # 5 s of a scenario driving every input, frame started at the paper's -5 deg limit.
    # Both sides integrate at rtol 1e-10; the agreement is limited by that, not by the model.
    phi0 = np.radians(-5.0)
    # the scenario turns the frame to +52 deg, through the end stops: they are disabled (see SMOOTH_NO_STOPS)
    ev = fe.Evaluator(PITCH, parameters={"phi0": phi0, **ref.SMOOTH_NO_STOPS})
    tt = np.linspace(0.0, 5.0, 51)
    names = ["theta", "w", "i_m", "f_x", "f_z", "theta_acc", "w_gyro", "phi_enc", "theta_pos"]
    _, _, got = ev.simulate(5.0, u=ref.pitch_scenario, t_eval=tt, outputs=names)
    want = ref.simulate_pitch(tt, phi0=phi0)
    for name in names:
        scale = max(1.0, np.max(np.abs(want[name])))
        np.testing.assert_allclose(got[name], want[name], atol=1e-7 * scale, err_msg=name)
    assert np.ptp(want["theta"]) > 0.05          # the scenario really moves the frame


def _dryden_model(h):
    ev = fe.Evaluator(DIST, parameters={"h_noise": h})
    outs, ins = ["u_g", "v_g", "w_g", "p_g"], ["n_u", "n_v", "n_w", "n_p"]
    A, B, C, D = ev.linearize(outs, ins)            # the shaping filters are linear: exact
    return ev, signal.cont2discrete((A, B, C, D), h, method="zoh")


def test_dryden_filters_variance_and_spectrum():
    h, n = 0.01, 2**21                               # 21 000 s of held unit white noise
    V, alt, W20, b = 65.0, 300.0, 7.7, 15.88
    sc = ref.dryden_scales(alt, W20, V)
    ev, (Ad, Bd, Cd, Dd, _) = _dryden_model(h)
    rng = np.random.default_rng(20240611)
    cases = {
        "u_g": ("u", sc["sigma_u"], sc["L_u"]), "v_g": ("v", sc["sigma_v"], sc["L_v"]),
        "w_g": ("w", sc["sigma_w"], sc["L_w"]), "p_g": ("p", None, None),
    }
    for k, (name, (kind, sigma, L)) in enumerate(cases.items()):
        # states the output depends on (closure under A): the filter of this gust component only
        keep = set(np.flatnonzero(Cd[k]))
        while True:
            more = {j for i in keep for j in np.flatnonzero(Ad[i] - np.eye(len(Ad))[i])} | keep
            if more == keep:
                break
            keep = more
        keep = sorted(keep)
        assert len(keep) <= 3
        num, den = signal.ss2tf(Ad[np.ix_(keep, keep)], Bd[keep, k:k + 1], Cd[k:k + 1, keep], Dd[k:k + 1, k:k + 1])
        y = signal.lfilter(num[0], den, rng.standard_normal(n))
        y = y[int(200 / h):]                          # drop the start-up transient (> 40 L/V)
        f, G = signal.welch(y, fs=1 / h, nperseg=2**14)
        Phi = ref.dryden_phi(2 * np.pi * f, kind, sigma, L, V, b=b, L_w=sc["L_w"], sigma_w=sc["sigma_w"])
        # one-sided in Hz = 2 pi * one-sided in rad/s; the held input adds sinc^2(f h) (< 0.3 % here)
        G_th = 2 * np.pi * Phi * np.sinc(f * h) ** 2
        var_th = np.trapezoid(G_th, f) if kind != "p" else None
        if kind == "p":
            K2 = Phi[0]; T = 4 * b / (np.pi * V)
            var_th = np.pi * K2 / (2 * T)
        else:
            assert var_th == pytest.approx(sigma**2, rel=0.01)  # the formula integrates to sigma^2
        # variance: record / correlation time ~ 4000 -> std of the estimate ~ 2.5 %; allow 4 std
        assert np.var(y) == pytest.approx(var_th, rel=0.10), name
        band = (f > 0.01) & (f < 3.0)
        ratio = G[band] / G_th[band]
        # Welch with ~250 segments: per-bin std ~ 6 %; the median over the band is much tighter
        assert np.median(ratio) == pytest.approx(1.0, abs=0.05), name
        assert np.mean(np.abs(ratio - 1) < 0.25) > 0.9, name


@pytest.mark.parametrize("rpm", [1900.0, 2200.0])
def test_vibration_peaks_at_blade_passage_frequency(rpm):
    h, T = 0.001, 8.0
    ev = fe.Evaluator(DIST, parameters={"h_noise": h, "rpm": rpm})
    blades = 3
    f1 = blades * rpm / 60.0
    t = np.arange(0, T, h)
    # deterministic part (harmonics) read from the model at zero state and zero noise
    s = np.array([ev.values(ti, np.zeros(len(ev.states)), {})["az_b"] for ti in t])
    # random part: the model is linear in its states and noise inputs -> exact ZOH discretization
    A, B, C, D = ev.linearize(["az_b"], ["n_vz", "n_w"])
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), h, method="zoh")
    rng = np.random.default_rng(7)
    _, y, _ = signal.dlsim((Ad, Bd, Cd, Dd, h), rng.standard_normal((len(t), 2)))
    az = s + y[:, 0]
    f, P = signal.welch(az, fs=1 / h, nperseg=2048)
    above = f > 5.0
    f_peak = f[above][np.argmax(P[above])]
    assert abs(f_peak - f1) <= f[1] - f[0], (f_peak, f1)
    # harmonics 2 f1 and 3 f1 stand out of the broadband floor too
    for k in (2, 3):
        i = np.argmin(np.abs(f - k * f1))
        assert P[i] > 20 * np.median(P[above])
