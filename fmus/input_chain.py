"""``der(v)`` of a variable that moves with an input, restated through ``v``'s equations.

A component that differentiates a variable which, through alias, connect or other defining
equations, is a function of a top-level input (``w = der(phi_rel)`` with ``phi_rel =
flange_b.phi - flange_a.phi`` and ``flange_a.phi`` connected to an input angle) needs that
input's derivative. The front end substitutes the aliases and differentiates with the input
held constant, so its ``der`` silently drops the input's rate. Before causalization we
therefore replace such a ``der(v)`` by the time derivative of its definition, ``v = expr``
written with ``v`` alone on one side (the written orientation says which side is computed
from which), by the front end's own chain rule (:func:`modelica.ir.derive.d_dt`), recursively,
until every ``der`` is of a state or of an input. ``der(u)`` of an input then becomes the
companion input (:mod:`fmus.input_derivatives`). Each step differentiates an equation of the
model, so the result is equivalent; the self-check verifies it like everything else.

Only variables that are not states of the unchanged model's causalization are restated: a
state is integrated, nothing differentiates an equation through it, and models that take no
derivative through an input are left exactly as they were.
"""

from __future__ import annotations

from collections.abc import Collection
from modelica.ir import nodes as ir
from modelica.ir.derive import DerivativeError, d_dt, neg
from modelica.ir.flat import FlatModel

from fmus.errors import ModelError
from fmus.events import rewrite, rewrite_equations
from fmus.exprs import subexpressions
from fmus.source import Sources

__all__ = ["through_inputs"]


def _refs(expr: ir.Expr) -> set[str]:
    return {n.name for n in subexpressions(expr) if isinstance(n, ir.Ref)}


def _definitions(flat: FlatModel) -> dict[str, list[tuple[ir.Expr, ir.Equal]]]:
    """``v → [(expr, equation), ...]`` for every equation ``v = expr`` or ``-v = expr`` (either side), ``expr``
    free of ``der``."""
    out: dict[str, list[tuple[ir.Expr, ir.Equal]]] = {}
    for eq in flat.equations:
        if not isinstance(eq, ir.Equal):
            continue
        for side, other in ((eq.lhs, eq.rhs), (eq.rhs, eq.lhs)):
            if any(isinstance(n, ir.Call) and n.name == "der" for n in subexpressions(other)):
                continue
            match side:
                case ir.Ref(name=name):
                    out.setdefault(name, []).append((other, eq))
                case ir.Unary(op="-", operand=ir.Ref(name=name)):
                    out.setdefault(name, []).append((neg(other), eq))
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
        for expr, eq in definitions[name]:
            used = _refs(expr) & (inputs | moving - stack)
            if not used:
                continue
            try:
                rate = d_dt(expr, constants)
            except DerivativeError:
                file, line = (eq.span.file, eq.span.line) if eq.span else sources.locate(name, model)
                raise ModelError(f"derivative of input {upstream(used)!r} needed through an expression without a "
                                 f"derivative (a function compiled to C, a relation): der({name})",
                                 file, line) from None
            return rewrite(rate, lambda n: chain(n, stack | {name}))
        return None

    def chain(node: ir.Expr, stack: frozenset[str]) -> ir.Expr | None:
        if (isinstance(node, ir.Call) and node.name == "der" and len(node.args) == 1
                and isinstance(node.args[0], ir.Ref) and node.args[0].name in moving - stack):
            return expand(node.args[0].name, stack)
        return None

    restated = rewrite_equations(flat, lambda n: chain(n, frozenset()))
    unchanged = restated.equations == flat.equations and restated.initial_equations == flat.initial_equations
    return flat if unchanged else restated
