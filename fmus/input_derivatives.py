"""``der(u)`` of a top-level input ``u``: a companion input the importer supplies.

An FMU receives the values of its inputs, not their derivatives, and the front end drops
``der(u)`` of an input without a word (``shared/notes/fmu-pipeline.md``). So before
causalization every ``der(u)`` of an input becomes a reference to a new Real input named
``der(u)``, declared right after ``u`` (so that its value reference is ``u``'s plus one)
with ``derivative`` pointing at ``u`` in the model description (FMI 2 §2.2.7 names an
input that is the derivative of another input as a use of the attribute; FMI 3 the same).
The importer sets it like any input; in Co-Simulation, ``fmi2SetRealInputDerivatives`` of
``u`` sets it too, and inside a step ``u`` is extrapolated with that slope
(:file:`runtime/runtime.c`), so the two stay consistent. ``der(der(u))`` is a second
companion, of the first, named ``der(u,2)`` as FMI 2's structured naming writes a second
derivative (``der(der(u))`` is no legal name there).
"""

from __future__ import annotations

import re
from dataclasses import replace

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel, FlatVariable

from fmus.events import rewrite_equations

__all__ = ["companion_inputs", "companion_name"]


def companion_name(name: str) -> str:
    """The companion input holding ``der(name)``: ``der(u)``, and ``der(u,n+1)`` for ``der(u,n)``."""
    nested = re.fullmatch(r"der\((.+?)(?:,(\d+))?\)", name)
    if nested is None:
        return f"der({name})"
    return f"der({nested[1]},{int(nested[2] or 1) + 1})"


def companion_inputs(flat: FlatModel) -> tuple[FlatModel, dict[str, str]]:
    """``flat`` with ``der(u)`` of every input ``u`` replaced by its companion input.

    Returns
    -------
    FlatModel, dict
        The restated model, and companion name → the input it is the derivative of.
    """
    inputs = {v.name: v for v in flat.variables if v.causality == "input" and not v.is_constant}
    companions: dict[str, str] = {}

    def fn(node: ir.Expr) -> ir.Expr | None:
        if (isinstance(node, ir.Call) and node.name == "der" and len(node.args) == 1
                and isinstance(node.args[0], ir.Ref) and node.args[0].name in inputs | companions.keys()):
            name = companion_name(node.args[0].name)
            companions[name] = node.args[0].name
            return ir.Ref((name,))
        return None

    restated = rewrite_equations(flat, fn)
    if not companions:
        return flat, {}
    variables: list[FlatVariable] = []
    pending = list(flat.variables)
    added: set[str] = set()
    while pending:  # each companion right after the input it differentiates
        v = pending.pop(0)
        variables.append(v)
        name = companion_name(v.name)
        if name in companions and name not in added:
            added.add(name)
            pending.insert(0, FlatVariable(name=name, causality="input", unit=f"{v.unit}/s" if v.unit else "",
                                           comment=f"time derivative of the input {v.name}"))
    return replace(restated, variables=tuple(variables)), companions
