"""The compiler refuses what it cannot translate, checks itself, and fails cleanly."""

from __future__ import annotations

import ctypes
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from fmus import ModelError, SelfCheckError, build
from tests.fmus.drive import Driven, simulate_me

MODELS = Path(__file__).parent / "models"
LOOPS = MODELS / "Loops.mo"
ROOT = Path(__file__).parents[2]

ALL = ["PitchTest.Axis", "Loops.Gear", "Loops.LinearLoop", "Loops.NonlinearLoop", "Loops.NoRoot",
       "Loops.Arrays", "Loops.SignTrap", "Loops.NoEventTrap", "Loops.InitSteady", "Loops.Matrix2D"]


def test_self_check_refuses_a_mode_it_can_never_evaluate(tmp_path):
    """Unevaluable random points are tolerated, but not all of one Boolean mode: it would go unchecked."""
    source = tmp_path / "DeadMode.mo"
    source.write_text("""model DeadMode "y is NaN whenever b is true"
  Real x(start = 1, fixed = true);
  Real y;
  discrete Boolean b(start = false, fixed = true);
equation
  der(x) = -x;
  y = if b then sqrt(-1 - x^2) else x;
  when x < 0.5 then
    b = true;
  end when;
end DeadMode;
""")
    with pytest.raises(SelfCheckError, match=r"could not evaluate the model at any of the \d+ random points with b = true"):
        build([source], "DeadMode", tmp_path)
    source.write_text(source.read_text().replace("sqrt(-1 - x^2)", "sqrt(1 + x^2)"))  # both modes evaluable
    assert build([source], "DeadMode", tmp_path).is_file()


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", ALL)
def test_fmpy_validation_is_clean(fmu, model, fmi):
    assert validate_fmu(str(fmu(model, fmi))) == []


def _line_of(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


@pytest.mark.parametrize("model", ["Loops.NoEventTrap", "Loops.SignTrap"])
def test_sign_trap_gives_the_right_derivatives(fmu, model):
    """With v of either sign the friction is +c or -c, not the constant the front end folds to.

    noEvent(v > 0) is read as written at any state; v > 0 and sign(v) without noEvent hold their
    values between events (MLS 8.5): a state set past the switch changes the friction only when the
    importer updates the discrete states."""
    d = Driven(fmu(model, 2), "me")
    held = 0.0  # sign(v) at the start, v = 0
    for x, v in [(0.3, 0.7), (0.3, -0.7), (-0.2, 1e-3), (-0.2, -1e-3)]:
        d.fmu.setContinuousStates((ctypes.c_double * 2)(x, v), 2)
        if model == "Loops.SignTrap":
            assert d.get(["f_sign"])[0] == held
            d.fmu.enterEventMode()
            d.fmu.newDiscreteStates()
            d.fmu.enterContinuousTimeMode()
        f_if, f_sign, dv = d.get(["f_if", "f_sign", "der(v)"])
        held = 0.5 * np.sign(v)
        assert (f_if, f_sign) == (held, held)
        assert dv == pytest.approx(-4 * x - held, rel=1e-15)
    d.free()


def _friction(t):
    """x of SignTrap up to the first stop (v < 0 throughout), by scipy."""
    sol = solve_ivp(lambda t, s: [s[1], -4 * s[0] - 0.5 * np.sign(s[1]) if s[1] != 0 else -4 * s[0] + 0.5],
                    (0, 0.7), [1.0, 0.0], rtol=1e-12, atol=1e-14, dense_output=True)
    return sol.sol(np.asarray(t, float))[0]


def test_sign_trap_trajectory_before_the_first_stop(fmu):
    """Without events (noEvent), an importer's integrator alone gives the trajectory."""
    t_eval = np.linspace(0, 0.7, 15)  # v < 0 throughout: analytic check of the branch taken
    t, y = simulate_me(fmu("Loops.NoEventTrap", 2), 0.7, ["x"], t_eval=t_eval)
    assert np.max(np.abs(y[:, 0] - _friction(t_eval))) < 1e-6


@pytest.mark.parametrize("kind", ["ModelExchange", "CoSimulation"])
def test_friction_with_events_before_the_first_stop(fmu, kind):
    """With events, v leaving 0 at t = 0 switches sign(v) from 0 to -1 at once (fmpy's CVode loop in ME)."""
    result = simulate_fmu(str(fmu("Loops.SignTrap", 2)), fmi_type=kind, stop_time=0.7, output_interval=0.05,
                          output=["x"], relative_tolerance=1e-10)
    assert np.max(np.abs(result["x"] - _friction(result["time"]))) < 1e-6


def test_self_check_refuses_the_front_ends_folded_discontinuity(tmp_path):
    """Without our guard the front end folds noEvent(v > 0) inside an if to a constant: the self-check must catch it."""
    with pytest.raises(SelfCheckError) as info:
        build([LOOPS], "Loops.NoEventTrap", tmp_path, guard=False)
    err = info.value
    assert err.file == str(LOOPS)
    assert err.line in (_line_of(LOOPS, "f_if = if noEvent(v > 0)"), _line_of(LOOPS, "f_sign = c*noEvent(sign(v))"))
    assert "self-check failed" in str(err)
    assert not list(tmp_path.glob("*.fmu"))


@pytest.mark.parametrize("fmi", [2, 3])
def test_non_converging_loop_returns_an_error_status(fmu, fmi):
    from fmpy.fmi1 import FMICallException
    d = Driven(fmu("Loops.NoRoot", fmi), "cs", tolerance=1e-8)
    with pytest.raises(FMICallException) as info:
        for k in range(300):
            d.fmu.doStep(k * 0.01, 0.01)
    assert info.value.status == 3  # fmi2Error / fmi3Error, never OK with garbage
    assert 1.9 <= k * 0.01 <= 2.0  # x = 3 - t reaches 1 (no real root below) at t = 2


@pytest.mark.parametrize("fmi", [2, 3])
def test_non_converging_loop_logs_the_reason(fmu, fmi):
    from fmpy.fmi1 import FMICallException

    messages = []
    d = Driven(fmu("Loops.NoRoot", fmi), "cs", log=messages)
    with pytest.raises(FMICallException):
        for k in range(300):
            d.fmu.doStep(k * 0.01, 0.01)
    assert any(status == 3 and "did not converge" in text and "t=" in text for status, text in messages), messages


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "fmus", *args], capture_output=True, text=True, cwd=ROOT)


@pytest.mark.parametrize(("source", "model", "expect"), [
    ("k = noEvent(integer(2*time))", "Loops.IntegerEvents", "which would then never change"),
    ("model Pendulum", "Loops.Pendulum", "dynamic state selection"),
    ("model Unbalanced", "Loops.Unbalanced", "unbalanced"),
    ("NoSuchClass thing;", "Loops.UnknownClass", "NoSuchClass"),
    ("Real w(start=0);", "Loops.InputDerivative", "needs the time derivative of input(s) wb"),
])
def test_refusals_name_file_and_line(tmp_path, source, model, expect):
    done = run_cli("build", str(LOOPS), "--model", model, "--out", str(tmp_path))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    file, line, message = lines[0].split(":", 2)
    assert file == str(LOOPS) and expect in message
    assert source in LOOPS.read_text().splitlines()[int(line) - 1]  # the line the problem is on
    assert not list(tmp_path.iterdir())


def test_syntax_error_gives_file_line_and_no_fmu(tmp_path):
    bad = tmp_path / "Bad.mo"
    bad.write_text("model Bad\n  Real x(start=1)\nequation\n  der(x) = -x;\nend Bad;\n")
    out = tmp_path / "out"
    done = run_cli("build", str(bad), "--model", "Bad", "--out", str(out))
    assert done.returncode == 2
    assert done.stderr.startswith(f"{bad}:3: syntax error")
    assert len(done.stderr.strip().splitlines()) == 1
    assert not out.exists() or not list(out.iterdir())


def test_missing_file_and_unknown_model(tmp_path):
    done = run_cli("build", str(tmp_path / "Nope.mo"), "--model", "Nope", "--out", str(tmp_path))
    assert done.returncode == 2 and done.stderr.strip() == f"{tmp_path / 'Nope.mo'}: no such file or library folder"
    done = run_cli("build", str(LOOPS), "--model", "Loops.Missing", "--out", str(tmp_path))
    assert done.returncode == 2 and "no class named 'Loops.Missing'" in done.stderr
    assert not list(tmp_path.glob("*.fmu"))


def test_failed_rebuild_keeps_no_partial_fmu(tmp_path):
    good = tmp_path / "M.mo"
    good.write_text("model M\n  Real x(start=1, fixed=true);\nequation\n  der(x) = -x;\nend M;\n")
    target = build([good], "M", tmp_path)
    before = target.read_bytes()
    good.write_text("model M\n  Real x(start=1, fixed=true);\n  Real y;\nequation\n  der(x) = -x;\nend M;\n")
    with pytest.raises(ModelError):
        build([good], "M", tmp_path)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.suffix != ".mo"] == ["M.fmu"]


def test_check_reports_structure():
    done = run_cli("check", str(LOOPS), "--model", "Loops.NonlinearLoop")
    assert done.returncode == 0, done.stderr
    assert "1 states" in done.stdout and "nonlinear algebraic loop" in done.stdout
    done = run_cli("check", str(LOOPS), "--model", "Loops.LinearLoop")
    assert "linear algebraic loop (2)" in done.stdout


def test_model_description_carries_units_descriptions_limits_and_experiment(fmu):
    from fmpy import read_model_description
    md = read_model_description(str(fmu("PitchTest.Axis", 2)))
    var = {v.name: v for v in md.modelVariables}
    assert var["frame.J"].unit == "kg.m2" and var["frame.J"].description == "Inertia about the pitch axis"
    assert var["frame.J"].min == "0" or float(var["frame.J"].min) == 0.0
    assert var["motor.i"].unit == "A" and var["motor.tau"].causality == "local"
    assert var["der(frame.phi)"].derivative is var["frame.phi"]
    assert float(md.defaultExperiment.stopTime) == 2.0 and float(md.defaultExperiment.tolerance) == 1e-8
    assert md.modelExchange is not None and md.coSimulation is not None
    for name in ["frame.tau_f", "frame.tau_g", "motor.w", "acc.w", "source.p.v", "f", "angle"]:
        assert name in var  # locals and aliases are readable
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    # r*der(w) feeds the disturbance torque straight through; the voltage acts via the current
    assert deps["f"] == {"motor.i", "frame.phi", "frame.w", "tau_d"}
    assert deps["angle"] == {"frame.phi"}


def test_locals_and_aliases_read_their_values(fmu):
    d = Driven(fmu("PitchTest.Axis", 2), "cs", tolerance=1e-10)
    d.set("V", 5.0)
    for k in range(100):
        d.fmu.doStep(k * 1e-3, 1e-3)
    i, tau, w_motor, w_frame, tf, f_phi, angle = d.get(
        ["motor.i", "motor.tau", "motor.w", "frame.w", "frame.tau_f", "frame.flange.phi", "angle"])
    assert tau == pytest.approx(1.2 * i, rel=1e-14) and i != 0
    assert w_motor == w_frame != 0
    assert tf == pytest.approx(0.05 * w_frame + 0.3 * np.tanh(w_frame / 0.01), rel=1e-12)
    assert f_phi == angle
    d.free()


def test_fmu_state_rollback(fmu):
    d = Driven(fmu("PitchTest.Axis", 2), "cs", tolerance=1e-10)
    d.set("V", 2.0)
    d.fmu.doStep(0.0, 0.01)
    saved = d.fmu.getFMUstate()
    d.fmu.doStep(0.01, 0.01)
    first = d.get(["angle", "motor.i"])
    d.fmu.setFMUstate(saved)
    d.fmu.doStep(0.01, 0.01)
    assert np.array_equal(d.get(["angle", "motor.i"]), first)
    d.fmu.freeFMUstate(saved)
    d.free()


def test_illegal_call_sequence_is_an_error_not_a_crash(fmu):
    from fmpy.fmi1 import FMICallException
    d = Driven(fmu("PitchTest.Axis", 2), "cs")
    with pytest.raises(FMICallException):
        d.set("frame.J", 2.0)  # a fixed parameter after initialization
    d.free()


def test_build_all_is_incremental(tmp_path):
    config = tmp_path / "exports.toml"
    config.write_text(f'[[fmu]]\npath = "{LOOPS}"\nmodel = "Loops.Arrays"\n\n'
                      f'[[fmu]]\npath = "{MODELS / "PitchTest.mo"}"\nmodel = "PitchTest.Axis"\n')
    out = tmp_path / "build"
    first = run_cli("build-all", "--config", str(config), "--out", str(out))
    assert first.returncode == 0, first.stderr
    assert first.stdout.count("built:") == 2
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("*.fmu")}
    second = run_cli("build-all", "--config", str(config), "--out", str(out))
    assert second.stdout.count("up to date:") == 2 and "built:" not in second.stdout
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.fmu")} == stamps  # nothing rewritten
    changed = tmp_path / "Loops.mo"
    changed.write_text(LOOPS.read_text().replace('{1, 2, 3} "Decay rates"', '{1, 2, 4} "Decay rates"'))
    config.write_text(config.read_text().replace(str(LOOPS), str(changed)))
    third = run_cli("build-all", "--config", str(config), "--out", str(out))
    assert third.stdout.count("built:") == 1 and third.stdout.count("up to date:") == 1  # only the changed model


def test_piecewise_divisor_is_refused_only_when_a_branch_makes_it_zero():
    from modelica.ir import nodes as ir

    from fmus.piecewise import vanishes_in_a_branch

    c = ir.Binary(op="<", lhs=ir.Ref(parts=("time",)), rhs=ir.RealLiteral(value=0.5))
    piece = ir.IfExpr(condition=c, then=ir.RealLiteral(value=0.0), otherwise=ir.RealLiteral(value=1.0))
    assert vanishes_in_a_branch(ir.Unary(op="-", operand=ir.Call(name="noEvent", args=(piece,))))
    # a zero branch multiplied by zero never makes T - 0 * (...) vanish; nor does an if without a zero
    times_zero = ir.Binary(op="*", lhs=ir.RealLiteral(value=0.0), rhs=piece)
    assert not vanishes_in_a_branch(ir.Binary(op="-", lhs=ir.Ref(parts=("T",)), rhs=times_zero))
    shifted = ir.Binary(op="+", lhs=piece, rhs=ir.RealLiteral(value=2.0))
    assert not vanishes_in_a_branch(shifted)
