"""``der(expr)`` of an expression, restated by the chain rule.

The specification lets ``der`` take any differentiable expression (3.7.4); the front end's
causalization takes a variable only. Before causalization, :func:`differentiate_expressions`
replaces each ``der(expr)`` whose argument is not a variable by the time derivative of
``expr`` (the front end's :func:`modelica.ir.derive.d_dt`): partial derivatives times
``der(v)`` of the variables it holds, ``d time/dt = 1``, parameters, constants and discrete
variables (constant between events) 0. The result is the same expression, so the self-check
verifies it like any other equation. An expression without a derivative (a relation, a
function the front end does not differentiate) or holding ``der`` itself is refused with
file:line; ``der(der(v))`` of a variable is left to the front end.
"""

from __future__ import annotations

from dataclasses import replace

from modelica.ir import nodes as ir
from modelica.ir.derive import DerivativeError, d_dt
from modelica.ir.flat import FlatModel
from modelica.lang import unparse_expr

from fmus.cfunctions import PREFIX
from fmus.errors import ModelError
from fmus.events import rewrite
from fmus.exprs import subexpressions
from fmus.source import Sources

__all__ = ["differentiate_expressions"]


def _variable(node: ir.Expr) -> bool:
    """A variable, or ``der`` of one (``der(der(u))``: a higher derivative the front end takes itself)."""
    while isinstance(node, ir.Call) and node.name == "der" and len(node.args) == 1:
        node = node.args[0]
    return isinstance(node, ir.Ref)


def differentiate_expressions(flat: FlatModel, sources: Sources, model: str) -> FlatModel:
    """``flat`` with every ``der(expr)`` of a non-variable ``expr`` replaced by its chain-rule expansion.

    Parameters
    ----------
    flat : FlatModel
        The flat model, before causalization.
    sources, model
        For the ``file:line`` of a refusal.

    Returns
    -------
    FlatModel
        ``flat`` itself when every ``der`` is of a variable.

    Raises
    ------
    ModelError
        ``expr`` has no derivative the translator can state, or holds ``der``.
    """
    constants = {v.name for v in flat.variables if v.variability != "continuous"}

    def restated(eq: ir.Equation) -> ir.Equation:
        if not isinstance(eq, ir.Equal):
            return eq

        def chain(node: ir.Expr) -> ir.Expr | None:
            if not (isinstance(node, ir.Call) and node.name == "der" and len(node.args) == 1
                    and not _variable(node.args[0])):
                return None
            why = None
            if any(isinstance(n, ir.Call) and n.name == "der" for n in subexpressions(node.args[0])):
                why = "der() of an expression that holds der() is not supported"
            else:
                try:
                    return d_dt(node.args[0], constants)
                except DerivativeError:
                    why = ("the expression has no derivative the translator can state (a relation, or a function "
                           "it does not differentiate): write der() of a variable")
            file, line = (eq.span.file, eq.span.line) if eq.span is not None else sources.locate("der", model)
            text = unparse_expr(node.args[0])
            if PREFIX in text:  # its name is ours, not the modeller's
                raise ModelError("der() of an expression that calls a function translated to C (external, recursive "
                                 "or with a loop known only at run time): it has no symbolic derivative; write der() "
                                 "of a variable", file, line)
            raise ModelError(f"der({text[:80]}): {why}", file, line)

        return replace(eq, lhs=rewrite(eq.lhs, chain), rhs=rewrite(eq.rhs, chain))

    equations = tuple(restated(e) for e in flat.equations)
    initial = tuple(restated(e) for e in flat.initial_equations)
    if equations == flat.equations and initial == flat.initial_equations:
        return flat
    return replace(flat, equations=equations, initial_equations=initial)
