"""Does a piecewise expression vanish in one of its branches?

The front end's tearing may divide by the coefficient of the variable it solves for; when that
coefficient is an ``if`` whose value is zero in one branch (an if-equation whose branches
determine different variables), the division is not finite there. A literal 0 branch somewhere
in the divisor is not enough to say so (``T - 0 * (if c then 0.5 else 0)`` never vanishes), so
the divisor is evaluated with every combination of branches forced, the other names at
generic values.
"""

from __future__ import annotations

import itertools
import math

from modelica.ir import nodes as ir

from fmus.exprs import subexpressions

__all__ = ["vanishes_in_a_branch"]

_MAX_IFS = 8  # 2**8 branch combinations at most; beyond that, undecided (False)
_FUNCTIONS = {"sin": math.sin, "cos": math.cos, "exp": math.exp, "tanh": math.tanh, "abs": abs, "sqrt": math.sqrt}
_BINARY = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b, "/": lambda a, b: a / b,
           "^": lambda a, b: a ** b}


class _Undecided(Exception):
    """An expression this evaluator does not know: say nothing about it."""


def _value(node: ir.Expr, choice: dict[int, bool], names: dict[str, float]) -> float:
    if isinstance(node, ir.RealLiteral | ir.IntLiteral):
        return float(node.value)
    if isinstance(node, ir.Ref):
        # generic, distinct, irrational-ish values: a coincidental zero is unlikely
        return names.setdefault(".".join(node.parts), math.pi / (3 + len(names)) + 0.1 * len(names))
    if isinstance(node, ir.Unary) and str(node.op) in ("-", "+"):
        return (-1.0 if str(node.op) == "-" else 1.0) * _value(node.operand, choice, names)
    if isinstance(node, ir.Binary) and node.op in _BINARY:
        return _BINARY[node.op](_value(node.lhs, choice, names), _value(node.rhs, choice, names))
    if isinstance(node, ir.Call) and node.name == "noEvent" and len(node.args) == 1:
        return _value(node.args[0], choice, names)
    if isinstance(node, ir.Call) and node.name in _FUNCTIONS and len(node.args) == 1:
        return _FUNCTIONS[node.name](_value(node.args[0], choice, names))
    if isinstance(node, ir.IfExpr) and id(node) in choice:
        return _value(node.then if choice[id(node)] else node.otherwise, choice, names)
    raise _Undecided


def vanishes_in_a_branch(expr: ir.Expr) -> bool:
    """True when forcing the branches of the ``if``-expressions in ``expr`` can make it exactly zero.

    False when no branch combination does, or when ``expr`` holds something this evaluator does
    not know (then the self-check at random points remains the guard).
    """
    ifs = [n for n in subexpressions(expr) if isinstance(n, ir.IfExpr)]
    if not ifs or len(ifs) > _MAX_IFS:
        return False
    for combo in itertools.product((True, False), repeat=len(ifs)):
        try:
            value = _value(expr, {id(n): c for n, c in zip(ifs, combo)}, {})
        except (_Undecided, ArithmeticError, ValueError, TypeError):
            continue
        if value == 0.0:
            return True
    return False
