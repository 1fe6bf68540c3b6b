"""The event-generating built-ins (MLS 3.7.1–3.7.2) as discrete variables and relations.

``floor``, ``integer``, ``ceil``, ``div``, ``mod``, ``rem`` of a time-varying argument jump
at instants, and ``sign``/``abs`` switch there: each jump is an event, unless inside
``noEvent(...)``. Everything is said with two things the event machinery of
:mod:`fmus.events` already handles:

* ``sign(e)`` → ``if e > 0 then 1 else if e < 0 then -1 else 0`` and ``abs(e)`` →
  ``if e >= 0 then e else -e``: plain relations, each with its event indicator;
* ``floor(e)`` (and ``integer(e)``) → a hidden discrete Integer ``_floor[k]``, constant
  between events, with the two relations ``e >= _floor[k] + 1`` and ``e < _floor[k]`` as
  event indicators (they bound the interval where it is right), and the event-time equation
  ``_floor[k] = floor(e)``. The equation reads ``e`` itself, not the relations' modes: where an
  event was located the indicator already has its new sign, so ``floor(e)`` is on the new
  side; where an importer stopped just short of a crossing, the value stays and the crossing
  is an event again a step later. ``ceil(e) = -floor(-e)``, ``div(x, y)`` truncates ``x/y``
  (``if x/y >= 0 then floor(x/y) else ceil(x/y)``), ``mod(x, y) = x - floor(x/y)*y``,
  ``rem(x, y) = x - div(x, y)*y``.

Arguments made of parameters and discrete variables only change at events already: they
are left as they are.
"""

from __future__ import annotations

from dataclasses import replace

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel, FlatVariable

__all__ = ["FLOOR_PREFIX", "discretize"]

FLOOR_PREFIX = "_floor"
_STEPPING = frozenset({"floor", "integer", "ceil", "div", "mod", "rem", "sign", "abs"})


def _names(node: ir.Expr) -> set[str]:
    match node:
        case ir.Ref(name=name):
            return {name}
        case ir.Call(args=args):
            return set().union(*(_names(a) for a in args))
        case ir.Binary(lhs=a, rhs=b):
            return _names(a) | _names(b)
        case ir.Unary(operand=a):
            return _names(a)
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            return _names(c) | _names(a) | _names(b)
        case ir.Array(elements=items):
            return set().union(*(_names(a) for a in items))
    return set()


def _number(v: int) -> ir.Expr:
    return ir.IntLiteral(v) if v >= 0 else ir.Unary("-", ir.IntLiteral(-v))


class _Discretizer:
    """Rewrites expressions top-down (stopping at ``noEvent``), collecting the hidden floors."""

    def __init__(self, steady: set[str]) -> None:
        self.steady = steady          # names whose value changes at events only
        self.floors: list[tuple[str, ir.Expr]] = []

    def floor(self, e: ir.Expr) -> ir.Expr:
        for name, arg in self.floors:
            if arg == e:
                return ir.Ref((name,))
        name = f"{FLOOR_PREFIX}[{len(self.floors) + 1}]"
        self.floors.append((name, e))
        return ir.Ref((name,))

    def __call__(self, node: ir.Expr) -> ir.Expr:
        match node:
            case ir.Call(name="noEvent"):
                return node
            case ir.Call(name=name, args=args, named=()) if name in _STEPPING and _names(node) - self.steady:
                return self.expand(name, tuple(self(a) for a in args), node)
            case ir.Call(args=args):
                return replace(node, args=tuple(self(a) for a in args))
            case ir.Binary(lhs=a, rhs=b):
                return replace(node, lhs=self(a), rhs=self(b))
            case ir.Unary(operand=a):
                return replace(node, operand=self(a))
            case ir.IfExpr(condition=c, then=a, otherwise=b):
                return ir.IfExpr(self(c), self(a), self(b))
            case ir.Array(elements=items):
                return ir.Array(tuple(self(a) for a in items))
        return node

    def expand(self, name: str, args: tuple[ir.Expr, ...], node: ir.Call) -> ir.Expr:
        if len(args) != (2 if name in ("div", "mod", "rem") else 1):
            return node  # a wrong call: left for the translator to refuse
        zero = ir.IntLiteral(0)
        match name, args:
            case ("floor" | "integer"), (e,):
                return self.floor(e)
            case "ceil", (e,):
                return ir.Unary("-", self.floor(ir.Unary("-", e)))
            case "div", (x, y):
                q = ir.Binary("/", x, y)
                return ir.IfExpr(ir.Binary(">=", q, zero), self.floor(q), ir.Unary("-", self.floor(ir.Unary("-", q))))
            case "mod", (x, y):
                return ir.Binary("-", x, ir.Binary("*", self.floor(ir.Binary("/", x, y)), y))
            case "rem", (x, y):
                return ir.Binary("-", x, ir.Binary("*", self.expand("div", args, node), y))
            case "sign", (e,):
                return ir.IfExpr(ir.Binary(">", e, zero), _number(1),
                                 ir.IfExpr(ir.Binary("<", e, zero), _number(-1), zero))
            case "abs", (e,):
                return ir.IfExpr(ir.Binary(">=", e, zero), e, ir.Unary("-", e))
        raise AssertionError(name)

    def equations(self) -> tuple[tuple[ir.Equal, ...], tuple[ir.Binary, ...]]:
        """The event-time equations of the hidden floors and the relations that bound them."""
        equations, relations = [], []
        for name, e in self.floors:
            f = ir.Ref((name,))
            equations.append(ir.Equal(f, ir.Call(name="floor", args=(e,)), None))
            relations += [ir.Binary(">=", e, ir.Binary("+", f, _number(1))), ir.Binary("<", e, f)]
        return tuple(equations), tuple(relations)


def discretize(flat: FlatModel, discrete_names: set[str]) -> tuple[FlatModel, tuple[ir.Equal, ...],
                                                                    tuple[ir.Binary, ...]]:
    """``flat`` with its event-generating built-ins restated (see the module docstring).

    Parameters
    ----------
    flat : FlatModel
        The flat model, ``when`` clauses included.
    discrete_names : set of str
        Variables that change at events only (discrete, or assigned in a ``when``).

    Returns
    -------
    FlatModel, tuple of Equal, tuple of Binary
        The restated model, with one discrete Integer ``_floor[k]`` per distinct ``floor``
        argument; the event-time equations of those variables; their relations (indicators).
    """
    steady = {v.name for v in flat.variables if v.is_constant} | discrete_names
    d = _Discretizer(steady)

    def both(eq: ir.Equal) -> ir.Equal:
        return replace(eq, lhs=d(eq.lhs), rhs=d(eq.rhs))

    equations = tuple(both(e) if isinstance(e, ir.Equal) else e for e in flat.equations)
    whens = tuple(replace(w, branches=tuple(replace(b, condition=d(b.condition)) for b in w.branches))
                  for w in flat.whens)
    hidden = tuple(FlatVariable(name=name, base_type="Integer", variability="discrete",
                                comment="value of an event-generating floor()/integer()") for name, _ in d.floors)
    return (replace(flat, variables=flat.variables + hidden, equations=equations, whens=whens), *d.equations())

