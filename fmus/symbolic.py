"""Front-end expressions (``modelica.ir`` nodes) → CasADi SX expressions."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import casadi as ca
from modelica.ir import nodes as ir

__all__ = ["SUPPORTED_CALLS", "UnsupportedExpression", "is_external", "register_external", "to_sx"]

_BINARY: dict[str, Callable[[ca.SX, ca.SX], ca.SX]] = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    ".*": lambda a, b: a * b,
    "/": lambda a, b: a / b,
    "./": lambda a, b: a / b,
    "^": lambda a, b: a**b,
    ".^": lambda a, b: a**b,
    "<": ca.lt,
    "<=": ca.le,
    ">": ca.gt,
    ">=": ca.ge,
    "==": ca.eq,
    "<>": ca.ne,
    "and": ca.logic_and,
    "or": ca.logic_or,
}

_CALLS: dict[str, Callable[..., ca.SX]] = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "asin": ca.asin, "acos": ca.acos,
    "atan": ca.atan, "atan2": ca.atan2, "sinh": ca.sinh, "cosh": ca.cosh, "tanh": ca.tanh,
    "exp": ca.exp, "log": ca.log, "log10": lambda x: ca.log(x) / ca.log(10.0), "sqrt": ca.sqrt,
    "abs": ca.fabs, "sign": ca.sign, "min": ca.fmin, "max": ca.fmax, "floor": ca.floor,
    "ceil": ca.ceil, "integer": ca.floor, "mod": lambda x, y: x - ca.floor(x / y) * y,
    "rem": ca.fmod, "div": lambda x, y: ca.sign(x / y) * ca.floor(ca.fabs(x / y)),
    "noEvent": lambda x: x, "homotopy": lambda actual, simplified: actual,
    "semiLinear": lambda x, positive, negative: ca.if_else(x >= 0, positive * x, negative * x),
}


SUPPORTED_CALLS = frozenset(_CALLS) | {"der", "smooth"}
"""Names of the operators and functions :func:`to_sx` translates."""


# Calls of Modelica functions translated to C (fmus.cfunctions): name -> (CasADi external, output).
# Process-wide because every translation stage reads expressions; the names carry a hash of the
# function, so two builds in one process never take each other's function.
_EXTERNAL: dict[str, tuple[ca.Function, int]] = {}


def register_external(name: str, function: ca.Function, output: int) -> None:
    """Translate a call ``name(...)`` as output ``output`` (0-based) of the external ``function``."""
    _EXTERNAL[name] = (function, output)


def is_external(name: str) -> bool:
    """Whether ``name`` is a registered call of a function translated to C."""
    return name in _EXTERNAL


class UnsupportedExpression(ValueError):
    """An expression node or function the translator does not know; ``name`` says which."""

    def __init__(self, message: str, name: str) -> None:
        super().__init__(message)
        self.name = name


def to_sx(node: ir.Expr, env: Mapping[str, ca.SX], der: Callable[[str], ca.SX] | None = None) -> ca.SX:
    """Translate one expression.

    Parameters
    ----------
    node : modelica.ir expression
    env : mapping of variable name to SX
        Value of every variable the expression may read (``time`` included).
    der : callable, optional
        ``der(name)`` for flat (pre-causalization) equations; None where ``der`` cannot occur.
    """
    match node:
        case ir.RealLiteral(value=v) | ir.IntLiteral(value=v):
            return ca.SX(float(v))
        case ir.BoolLiteral(value=v):
            return ca.SX(1.0 if v else 0.0)
        case ir.Ref():
            try:
                return env[node.name]
            except KeyError:
                raise UnsupportedExpression(f"unknown variable {node.name!r}", node.name) from None
        case ir.Binary(op=op, lhs=lhs, rhs=rhs) if op in _BINARY:
            return _BINARY[op](to_sx(lhs, env, der), to_sx(rhs, env, der))
        case ir.Unary(op="-", operand=x):
            return -to_sx(x, env, der)
        case ir.Unary(op="+", operand=x):
            return to_sx(x, env, der)
        case ir.Unary(op="not", operand=x):
            return ca.logic_not(to_sx(x, env, der))
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            return ca.if_else(to_sx(c, env, der), to_sx(a, env, der), to_sx(b, env, der))
        case ir.Call(name="der", args=(ir.Ref() as ref,)) if der is not None:
            return der(ref.name)
        case ir.Call(name="smooth", args=(_, x)):
            return to_sx(x, env, der)
        case ir.Call(name=name, args=args, named=()) if name in _CALLS:
            return _CALLS[name](*(to_sx(a, env, der) for a in args))
        case ir.Call(name=name, args=args, named=()) if name in _EXTERNAL:
            function, output = _EXTERNAL[name]
            return function.call([to_sx(a, env, der) for a in args])[output]
        case ir.Call(name=name):
            raise UnsupportedExpression(f"function {name!r} is not supported", name)
        case _:
            kind = type(node).__name__
            raise UnsupportedExpression(f"expression {kind} is not supported", kind)
