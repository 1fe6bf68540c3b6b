"""``der(v)`` of a variable that moves with an input, restated through ``v``'s equations.

A component that differentiates a variable which, through alias, connect or other defining
equations, is a function of a top-level input (``w = der(phi_rel)`` with ``phi_rel =
flange_b.phi - flange_a.phi`` and ``flange_a.phi`` connected to an input angle) needs that
input's derivative. The front end substitutes the aliases and differentiates with the input
held constant, so its ``der`` silently drops the input's rate. Before causalization we
therefore replace such a ``der(v)`` by the time derivative of a definition of ``v``: an
equation ``v = expr`` with ``v`` alone on one side, or one of ``+ - * /`` only in which ``v``
has a numeric coefficient, solved for it. The front end's own chain rule
(:func:`modelica.ir.derive.d_dt`, parameters and discrete variables constant) differentiates
``expr``, and its ``der`` terms are restated in turn, never back through a variable on the way
there, until they are of states, of inputs, or of variables not defined from an input. Of a
variable's definitions the first that leaves no ``der`` of a variable defined from an input behind
is taken, else the first: in a connection set at an input angle, ``flange_a.phi`` of one element
solved from its own ``phi_rel`` leads back (``der(phi_rel)`` is left), the set's alias leads on to
the input; ``flange_b.phi``, solvable from ``phi_rel`` too, is an alias of the driven body's state.
``der(u)`` of an input then becomes the companion input (:mod:`fmus.input_derivatives`). Each
step differentiates an equation of the model, so the result is equivalent; the self-check
verifies it like everything else.

Only variables that are not states of the unchanged model's causalization are restated (the
variables with a fixed start value, where the front end cannot causalize it): a state is
integrated, nothing differentiates an equation through it, and models that take no derivative
through an input are left exactly as they were.
"""

from __future__ import annotations

from collections.abc import Collection

from modelica.ir import nodes as ir
from modelica.ir.derive import ZERO, DerivativeError, d_dt, d_dx, div, neg, sub
from modelica.ir.flat import FlatModel

from fmus.errors import ModelError
from fmus.events import rewrite, rewrite_equations
from fmus.exprs import subexpressions
from fmus.rewrite import map_tree
from fmus.source import Sources

__all__ = ["through_inputs"]


def _refs(expr: ir.Expr) -> set[str]:
    return {n.name for n in subexpressions(expr) if isinstance(n, ir.Ref)}


def _arithmetic(expr: ir.Expr) -> bool:
    """Only numbers, variables, ``+ - * /`` and negation: a constant coefficient of ``v`` makes it affine in ``v``."""
    return all(isinstance(n, ir.Ref | ir.RealLiteral | ir.IntLiteral)
               or (isinstance(n, ir.Binary) and n.op in ("+", "-", "*", "/"))
               or (isinstance(n, ir.Unary) and n.op == "-") for n in subexpressions(expr))


def _solved(residual: ir.Expr, name: str) -> ir.Expr | None:
    """``name`` from ``residual = 0`` where its coefficient is a nonzero number, else None."""
    coefficient = d_dx(residual, name)
    if not isinstance(coefficient, ir.RealLiteral | ir.IntLiteral) or coefficient.value == 0:
        return None
    rest = map_tree(residual, lambda n: ZERO if isinstance(n, ir.Ref) and n.name == name else None)
    return div(neg(rest), coefficient)


def _definitions(flat: FlatModel) -> dict[str, list[tuple[ir.Expr, ir.Equal]]]:
    """``v → [(expr, equation), ...]``: equations ``v = expr`` or ``-v = expr`` (either side), and arithmetic ones
    solved for each ``v`` with a numeric coefficient; none with ``der`` in them."""
    out: dict[str, list[tuple[ir.Expr, ir.Equal]]] = {}
    for eq in flat.equations:
        if not isinstance(eq, ir.Equal) or any(isinstance(n, ir.Call) and n.name == "der"
                                               for side in (eq.lhs, eq.rhs) for n in subexpressions(side)):
            continue
        alone = set()
        for side, other in ((eq.lhs, eq.rhs), (eq.rhs, eq.lhs)):
            match side:
                case ir.Ref(name=name):
                    out.setdefault(name, []).append((other, eq))
                    alone.add(name)
                case ir.Unary(op="-", operand=ir.Ref(name=name)):
                    out.setdefault(name, []).append((neg(other), eq))
                    alone.add(name)
        residual = sub(eq.lhs, eq.rhs)
        if _arithmetic(residual):
            for name in sorted(_refs(residual) - alone):
                solved = _solved(residual, name)
                if solved is not None:
                    out.setdefault(name, []).append((solved, eq))
    return out


def through_inputs(flat: FlatModel, states: Collection[str], sources: Sources, model: str) -> FlatModel:
    """``flat`` with ``der(v)`` of every non-state ``v`` that depends on an input restated (module docstring).

    Parameters
    ----------
    flat : FlatModel
        The flat model, before :func:`fmus.input_derivatives.companion_inputs`.
    states : collection of str
        The states the front end chose for ``flat`` as it is (their ``der`` is kept).
    sources, model
        For the ``file:line`` of a refusal.

    Returns
    -------
    FlatModel
        ``flat`` itself when no ``der`` goes through an input.

    Raises
    ------
    ModelError
        The input's derivative is needed through an expression that has none (a relation,
        an unknown function).
    """
    inputs = {v.name for v in flat.variables if v.causality == "input" and not v.is_constant}
    constants = {v.name for v in flat.variables if v.variability != "continuous"}  # discrete: no rate between events
    definitions = {v: exprs for v, exprs in _definitions(flat).items() if v not in states and v not in inputs}
    moving: set[str] = set()  # variables defined, directly or through others, from an input
    while True:
        grown = {v for v, exprs in definitions.items() if any(_refs(e) & (inputs | moving) for e, _ in exprs)}
        if grown <= moving:
            break
        moving |= grown
    if not moving:
        return flat

    def upstream(names: set[str]) -> str:
        """The first input (by name) that ``names`` are defined from."""
        seen, todo = set(), list(names)
        while todo:
            name = todo.pop()
            if name not in seen:
                seen.add(name)
                todo += [r for e, _ in definitions.get(name, ()) for r in _refs(e)]
        return min(seen & inputs)

    def expand(name: str, stack: frozenset[str]) -> ir.Expr | None:
        first = None
        for expr, eq in definitions[name]:
            used = _refs(expr) & (inputs | moving)
            if _refs(expr) & stack:  # back through an equation on the way here
                continue
            try:
                rate = d_dt(expr, constants)
            except DerivativeError:
                if not used:
                    continue
                file, line = (eq.span.file, eq.span.line) if eq.span else sources.locate(name, model)
                raise ModelError(f"derivative of input {upstream(used)!r} needed through an expression without a "
                                 f"derivative (a function compiled to C, a relation): der({name})",
                                 file, line) from None
            restated = rewrite(rate, lambda n: chain(n, stack | {name}))
            if not unresolved(restated):
                return restated
            first = restated if first is None else first  # a way on led back: a later definition may not
        return first

    def unresolved(expr: ir.Expr) -> bool:
        """A ``der`` of a variable defined from an input is left in ``expr`` (the front end may drop its rate)."""
        return any(isinstance(n, ir.Call) and n.name == "der" and isinstance(n.args[0], ir.Ref)
                   and n.args[0].name in moving for n in subexpressions(expr))

    def chain(node: ir.Expr, stack: frozenset[str]) -> ir.Expr | None:
        if (isinstance(node, ir.Call) and node.name == "der" and len(node.args) == 1
                and isinstance(node.args[0], ir.Ref) and node.args[0].name in moving - stack):
            return expand(node.args[0].name, stack)
        return None

    restated = rewrite_equations(flat, lambda n: chain(n, frozenset()))
    unchanged = restated.equations == flat.equations and restated.initial_equations == flat.initial_equations
    return flat if unchanged else restated
