"""If-equations whose branches determine different variables (fmus/branchwise.py): each branch
computed by the FMU, no branch left unverified by the self-check, a wrong branch caught by it."""

from __future__ import annotations

import numpy as np
import pytest
from modelica.ir import nodes as ir

import fmus.branchwise
from fmus import ModelError, build
from fmus.errors import SelfCheckError
from fmus.exprs import subexpressions
from fmus.frontend import analyse
from fmus.piecewise import vanishes_in_a_branch
from fmus.source import load
from tests.fmus.drive import simulate_cs
from tests.fmus.language.cases import all_cases

CASES = {c.model: c for c in all_cases()}


def _line(case, text: str) -> int:
    """The first line of the case holding ``text``."""
    lines = case.path.read_text().splitlines()
    return next(k for k in range(case.first, case.last + 1) if text in lines[k - 1])


@pytest.mark.parametrize("k", [0.5, 2.0])
def test_parameter_condition_takes_the_other_branch_when_set(tmp_path, k):
    """swap = false at run time: a = 1, then b = a, in the branch the default never takes."""
    case = CASES["Ch08.IfParameterResidual"]
    fmu = build([case.path], case.model, tmp_path)
    t, y = simulate_cs(fmu, 1.0, 1 / 37, ["a", "b", "y"], start_values={"swap": False, "k": k})
    assert np.allclose(y, 1.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("model", ["Ch08.IfResidualForm", "Ch08.IfThreeUnknowns", "Ch08.IfNewtonBranch",
                                   "Ch08.IfParameterResidual", "Ch08.IfElseifResidual", "Ch08.IfStateDerivative",
                                   "Ch08.IfBooleanCondition"])
def test_the_cases_are_solved_branch_by_branch(model):
    """The front end alone tears each of them through a piecewise coefficient: their results in
    test_language.py are this pass's."""
    case = CASES[model]
    switches = analyse(load([case.path]), case.model).switches
    assert [(s.file, s.line) for s in switches] == [(str(case.path), _line(case, "if "))]


def test_no_equation_divides_by_a_piecewise_coefficient():
    """What the front end tore by dividing by ``if c then 0 else 1`` comes out without such a division."""
    case = CASES["Ch08.IfResidualForm"]
    system = analyse(load([case.path]), case.model).system
    solved = list(system.aliases.values()) + [b.assignment for b in system.blocks if b.assignment is not None]
    divisors = [n.rhs for e in solved for n in subexpressions(e) if isinstance(n, ir.Binary) and n.op == "/"]
    assert {"a", "b"} <= set(system.aliases) | {b.unknowns[0] for b in system.blocks}
    assert not any(vanishes_in_a_branch(d) for d in divisors)


def test_the_nonlinear_branch_is_left_to_newton():
    case = CASES["Ch08.IfNewtonBranch"]
    system = analyse(load([case.path]), case.model).system
    assert [b.unknowns for b in system.blocks if b.assignment is None] == [("a",)]


def test_a_branch_no_random_point_reaches_is_refused(tmp_path):
    source = tmp_path / "Late.mo"
    source.write_text("model Late\n  Real a;\n  Real b;\nequation\n  if noEvent(time > 5) then\n    a = 1;\n    b = a + time;\n"
                      "  else\n    b = 2;\n    0 = a - b + time;\n  end if;\nend Late;\n")
    with pytest.raises(SelfCheckError, match="branch 1 of the if-equation") as info:
        build([source], "Late", tmp_path / "out")
    assert (info.value.file, info.value.line) == (str(source), 5)


def test_a_mistranslated_branch_fails_the_self_check(tmp_path, monkeypatch):
    """Shift the explicit solutions of the else-branch (the second mode solved): the self-check must see it."""
    solve, calls = fmus.branchwise._solve, []

    def shifted(residuals, unknowns):
        solved, left, pending = solve(residuals, unknowns)
        calls.append(1)
        if len(calls) == 2:
            solved = {n: ir.Binary("+", e, ir.RealLiteral(1e-3)) for n, e in solved.items()}
        return solved, left, pending

    monkeypatch.setattr(fmus.branchwise, "_solve", shifted)
    case = CASES["Ch08.IfResidualForm"]
    with pytest.raises(ModelError, match="self-check failed") as info:
        build([case.path], case.model, tmp_path)
    assert info.value.file == str(case.path) and case.first < info.value.line < case.last
