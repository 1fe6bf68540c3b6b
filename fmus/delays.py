"""``delay(expr, delayTime)`` and ``delay(expr, delayTime, delayMax)`` (MLS 3.7.4.1).

Each distinct ``delay`` call of the continuous equations becomes a hidden variable
``_delay[k]`` that the FMU runtime sets before every evaluation of the model at a time ``t``:
the expression's value at ``t - delayTime``, or at the start time while ``t - delayTime`` is
before it. The runtime keeps a history of the states, discrete values and inputs at its accepted
steps (and at each step's start, with the inputs as set) and evaluates the expression at the
delayed time on the states interpolated there (cubic Hermite, with their derivatives) and the
inputs interpolated linearly (as Co-Simulation holds or extrapolates them over a step); an
expression of time, parameters and inputs alone is thus exact. In Co-Simulation no step is longer than the shortest delay, so the delayed time is
always in the recorded past.

The hidden variable sits with the discrete variables (it is a known of the continuous part,
like them) but is declared continuous. What the history cannot give is refused: a delay time
that is not a parameter expression, and an expression that reads an unknown of a nonlinear
loop or another delay.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel, FlatVariable

from fmus.rewrite import map_tree

__all__ = ["DELAY_PREFIX", "Delay", "hide_delays"]

DELAY_PREFIX = "_delay"


@dataclass(frozen=True)
class Delay:
    """One distinct ``delay`` call: ``name`` holds ``expr`` at ``time - delay_time``."""

    name: str
    expr: ir.Expr
    delay_time: ir.Expr
    delay_max: ir.Expr | None
    call: ir.Call


def hide_delays(flat: FlatModel) -> tuple[FlatModel, tuple[Delay, ...]]:
    """``flat`` with each ``delay(...)`` call of its equations replaced by a hidden variable, and the calls.

    Initial equations keep theirs (:func:`fmus.validate.validate` refuses them there).
    """
    delays: list[Delay] = []

    def fn(node: ir.Expr) -> ir.Expr | None:
        if not (isinstance(node, ir.Call) and node.name == "delay" and 2 <= len(node.args) <= 3 and not node.named):
            return None
        found = next((d for d in delays if d.call == node), None)
        if found is None:
            found = Delay(f"{DELAY_PREFIX}[{len(delays) + 1}]", node.args[0], node.args[1],
                          node.args[2] if len(node.args) == 3 else None, node)
            delays.append(found)
        return ir.Ref((found.name,))

    equations = map_tree(flat.equations, fn)
    if not delays:
        return flat, ()
    variables = tuple(FlatVariable(name=d.name, base_type="Real", variability="discrete",
                                   comment="value of a delay()") for d in delays)
    return replace(flat, variables=flat.variables + variables, equations=equations), tuple(delays)
