"""Does a piecewise expression vanish in one of its branches?

The front end's tearing may divide by the coefficient of the variable it solves for; when that
coefficient is an ``if`` whose value is zero in one branch (an if-equation whose branches
determine different variables), the division is not finite there. A literal 0 branch somewhere
in the divisor is not enough to say so (``T - 0 * (if c then 0.5 else 0)`` never vanishes), so
the divisor is evaluated (the front end's own evaluator) with every combination of branches
forced, the names in it at generic values.
"""

from __future__ import annotations

import itertools
import math

from modelica.ir import nodes as ir
from modelica.ir.evaluate import EvaluationError, evaluate
from modelica.ir.rewrite import names

from fmus.exprs import subexpressions
from fmus.rewrite import map_tree

__all__ = ["vanishes_in_a_branch"]

_MAX_IFS = 8  # 2**8 branch combinations at most; beyond that, undecided (False)


def _forced(node: ir.Expr, choice: dict[int, bool]) -> ir.Expr:
    """``node`` with each ``if``-expression in ``choice`` replaced by its chosen branch."""
    def visit(n: object) -> object | None:
        if isinstance(n, ir.IfExpr) and id(n) in choice:
            return _forced(n.then if choice[id(n)] else n.otherwise, choice)
        return None

    return map_tree(node, visit)


def vanishes_in_a_branch(expr: ir.Expr) -> bool:
    """True when forcing the branches of the ``if``-expressions in ``expr`` can make it exactly zero.

    False when no branch combination does, or when ``expr`` holds something the evaluator does
    not know (then the self-check at random points remains the guard).
    """
    ifs = [n for n in subexpressions(expr) if isinstance(n, ir.IfExpr)]
    if not ifs or len(ifs) > _MAX_IFS:
        return False
    # generic, distinct values: a coincidental zero is unlikely
    env = {name: math.pi / (3 + k) + 0.1 * k for k, name in enumerate(sorted(names(expr)))}
    for combo in itertools.product((True, False), repeat=len(ifs)):
        try:
            value = evaluate(_forced(expr, {id(n): c for n, c in zip(ifs, combo)}), env)
        except (EvaluationError, ArithmeticError, ValueError, TypeError):
            continue
        if value == 0:
            return True
    return False
