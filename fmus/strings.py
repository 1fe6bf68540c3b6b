"""String parameters: kept out of the numeric model, exposed as FMI String parameters.

The generated code computes with doubles only, so a ``parameter String`` is accepted where
no equation needs its value: read nowhere, only in the message of an ``assert`` (a message is
text, logged as written), or in comparisons ``==``/``<>`` with string literals and other String
parameters and constants (``if mode == "fast" then ...``), which are decided when the model is
compiled. :func:`split_strings` takes such parameters out of the flat model; the FMU declares
each as a String parameter (``variability="fixed"``) with its value as start, readable and
settable (before initialization ends) through ``fmi2GetString``/``fmi2SetString`` and
``fmi3GetString``/``fmi3SetString``, except one a comparison decided: a constant of the FMU
(``causality="local" variability="constant"``), which a set would not change, so it is
refused. A String variable that is not a parameter or constant, a String read by an equation,
a binding, a ``when`` or an assert's condition otherwise, and a value other than a string
literal, are refused with file:line. A String constant is dropped once its comparisons are
decided (nothing else reads its value).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel

from fmus.errors import ModelError
from fmus.exprs import nodes
from fmus.rewrite import map_tree
from fmus.source import Sources

__all__ = ["StringParameter", "split_strings"]


@dataclass(frozen=True)
class StringParameter:
    """One String parameter of the FMU."""

    name: str
    value: str
    description: str = ""
    constant: bool = False
    """Its value decided a comparison when the model was compiled: a constant of the FMU."""


def _value(v, sources: Sources, model: str) -> str:
    given = v.binding if v.binding is not None else v.start
    if given is None:
        return ""
    if isinstance(given, ir.StringLiteral):
        return given.value
    raise ModelError(f"String parameter {v.name!r}: only a string literal is supported as its value",
                     *sources.locate(v.name, model))


def _decide_comparisons(flat: FlatModel, values: dict[str, str]) -> tuple[FlatModel, set[str]]:
    """``flat`` with each ``==``/``<>`` of string literals and the Strings in ``values`` (name → value) a
    Boolean literal, and the names those comparisons read."""
    compared: set[str] = set()

    def text(side: ir.Expr) -> str | None:
        match side:
            case ir.StringLiteral(value=v):
                return v
            case ir.Ref(name=name) if name in values:
                return values[name]
        return None

    def visit(node: object) -> ir.Expr | None:
        if isinstance(node, ir.Binary) and node.op in ("==", "<>"):
            sides = (text(node.lhs), text(node.rhs))
            if None not in sides:
                compared.update(s.name for s in (node.lhs, node.rhs) if isinstance(s, ir.Ref))
                return ir.BoolLiteral((sides[0] == sides[1]) == (node.op == "=="))
        return None

    return map_tree(flat, visit), compared


def split_strings(flat: FlatModel, sources: Sources, model: str) -> tuple[FlatModel, tuple[StringParameter, ...]]:
    """``flat`` without its String variables, and the String parameters the FMU exposes.

    Raises
    ------
    ModelError
        A String variable or a String read where its value is needed (module docstring).
    """
    strings = [v for v in flat.variables if v.base_type == "String"]
    if not strings:
        return flat, ()
    names = {v.name for v in strings}
    for v in strings:
        if v.variability not in ("parameter", "constant"):
            raise ModelError(f"String variable {v.name!r} is not supported (String parameters read only in assert "
                             f"messages are)", *sources.locate(v.name, model))
    literal = {v.name: v.binding if v.binding is not None else v.start for v in strings}
    flat, compared = _decide_comparisons(flat, {n: e.value for n, e in literal.items() if isinstance(e, ir.StringLiteral)})
    rest = [v for v in flat.variables if v.base_type != "String"]
    readers = (*flat.equations, *flat.initial_equations, *flat.whens, *(a.condition for a in flat.asserts),
               *((v.binding, v.start) for v in rest))
    for reader in readers:
        used = next((n for n in nodes(reader) if isinstance(n, ir.Ref) and n.name in names), None)
        if used is not None:
            span = getattr(reader, "span", None) or used.span
            raise ModelError(f"String parameter {used.name!r} is read where its value is needed: a String is "
                             f"supported only in assert messages",
                             *((span.file, span.line) if span else sources.locate(used.name, model)))
    exposed = tuple(StringParameter(v.name, _value(v, sources, model), v.comment, v.name in compared)
                    for v in strings if v.variability == "parameter")
    return replace(flat, variables=tuple(rest)), exposed
