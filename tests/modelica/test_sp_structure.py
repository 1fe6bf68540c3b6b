"""The library's layout and each system's structure, read through the `modelica` front end."""

from __future__ import annotations

import re

import numpy as np
import pytest

import sp_frontend as fe

SYSTEMS = {
    "PitchAxis": dict(
        inputs={"u", "tau_d", "theta_b", "der(theta_b)", "ax_b", "az_b", "n_ax", "n_az",
                "n_bx", "n_bz", "n_gyro", "n_enc", "n_pos"},
        outputs={"f_x", "f_z", "theta_acc", "w_gyro", "phi_enc", "theta_pos", "theta", "w", "i_m"},
        states={"i_m", "frame.theta", "w", "acc.b_rw[1]", "acc.b_rw[2]", "acc.b_rw[3]"},  # absolute angle and rate
    ),
    "ThreeAxisPlatform": dict(
        inputs={"u_roll", "u_pitch", "u_azimuth", "phi_b", "theta_b", "psi_b", "p_b", "q_b", "r_b",
                "der(p_b)", "der(q_b)", "der(r_b)", "ax_b", "ay_b", "az_b"}
        | {f"{n}[{i}]" for n in ("n_acc", "n_accb", "n_gyro", "n_enc", "n_pos") for i in (1, 2, 3)},
        outputs={"roll", "pitch", "yaw"}
        | {f"{n}[{i}]" for n in ("f", "w_gyro", "enc", "pos", "i_m") for i in (1, 2, 3)},
        states={"i_m[1]", "i_m[2]", "i_m[3]", "acc.b_rw[1]", "acc.b_rw[2]", "acc.b_rw[3]"}
        | {f"{g}Gimbal.{s}" for g in ("roll", "pitch", "azimuth") for s in ("gamma", "gd")},
    ),
    "AircraftDisturbance": dict(
        inputs={"n_u", "n_v", "n_w", "n_p", "n_vx", "n_vy", "n_vz"},
        outputs={"phi_b", "theta_b", "psi_b", "p_b", "q_b", "r_b", "dp_b", "dq_b", "dr_b",
                 "ax_b", "ay_b", "az_b", "u_g", "v_g", "w_g", "p_g", "q_g", "r_g"},
        states=None,  # 23 filter and aircraft states, checked by count
    ),
}


def test_every_file_has_within_matching_its_folder():
    # load_library raises LibraryLayoutError on any mismatch of within / file name / package.order
    program = fe.load_library()
    assert program.find("StabilizedPlatform.Systems.PitchAxis") is not None
    top = [c.name for c in program.find("StabilizedPlatform").classes]
    assert top == ["UsersGuide", "Systems", "Components", "Sensors", "Sources", "Interfaces"]


@pytest.mark.parametrize("name", SYSTEMS)
def test_system_structure(name):
    flat, system = fe.flat_and_system(f"StabilizedPlatform.Systems.{name}")
    spec = SYSTEMS[name]
    assert flat.is_balanced()
    assert system.index == 1
    # ThreeAxisPlatform: 524 flat equations with the explicit articulated-body recursion (6 s front end)
    assert len(flat.equations) < (560 if name == "ThreeAxisPlatform" else 400)
    inputs = {v.name for v in flat.variables if v.causality == "input"}
    outputs = {v.name for v in flat.variables if v.causality == "output"}
    assert inputs == spec["inputs"]
    assert outputs == spec["outputs"]
    if spec["states"] is not None:
        assert set(system.states) == spec["states"]
    else:
        assert len(system.states) == 23


@pytest.mark.parametrize("name", SYSTEMS)
def test_every_declaration_has_unit_and_description(name):
    flat, _ = fe.flat_and_system(f"StabilizedPlatform.Systems.{name}")
    for v in flat.variables:
        assert v.comment, f"{v.name} has no description"
        if v.base_type == "Real":
            assert v.unit, f"{v.name} has no unit"


@pytest.mark.parametrize("name", SYSTEMS)
def test_experiment_annotation(name, library_path):
    text = (library_path / "Systems" / f"{name}.mo").read_text()
    match = re.search(r"experiment\(([^)]*)\)", text)
    assert match, "no experiment annotation"
    keys = dict(kv.split("=") for kv in match.group(1).replace(" ", "").split(","))
    assert set(keys) == {"StartTime", "StopTime", "Tolerance", "Interval"}
    assert float(keys["Tolerance"]) == 1e-6
    assert float(keys["StopTime"]) > float(keys["StartTime"]) == 0


# the platforms' derivative inputs and the AircraftDisturbance outputs the scenarios feed them from
DERIVATIVE_FEEDS = {"der(theta_b)": "q_b", "der(p_b)": "dp_b", "der(q_b)": "dq_b", "der(r_b)": "dr_b"}


def test_disturbance_outputs_feed_every_platform_base_input():
    dist = {v.name for v in fe.flat_and_system("StabilizedPlatform.Systems.AircraftDisturbance")[0].variables
            if v.causality == "output"}
    for name in ("PitchAxis", "ThreeAxisPlatform"):
        base = {n for n in SYSTEMS[name]["inputs"] if n.endswith("_b")}
        assert base <= dist, base - dist
        fed = {DERIVATIVE_FEEDS[n] for n in SYSTEMS[name]["inputs"] if n.startswith("der(")}
        assert fed <= dist, fed - dist


def test_disturbance_rate_outputs_are_derivatives_of_its_rate_outputs():
    """What the scenarios feed into der(p_b), der(q_b), der(r_b) is the derivative of p_b, q_b, r_b (states)."""
    ev = fe.Evaluator("StabilizedPlatform.Systems.AircraftDisturbance")
    x = np.random.default_rng(3).normal(0.0, 0.1, len(ev.states))
    v, dx = ev.values(0.0, x, {}), ev.rhs(0.0, x, {})
    for axis in ("p", "q", "r"):
        assert v[f"d{axis}_b"] == pytest.approx(dx[ev.states.index(f"{axis}_b")], rel=1e-12, abs=1e-15)
