"""String parameters: kept out of the numeric model, exposed as FMI String parameters.

The generated code computes with doubles only, so a ``parameter String`` is accepted where
no equation needs its value: read nowhere, or only in the message of an ``assert`` (a
message is text, logged as written). :func:`split_strings` takes such parameters out of
the flat model; the FMU declares each as a String parameter (``variability="fixed"``) with
its value as start, readable and settable (before initialization ends) through
``fmi2GetString``/``fmi2SetString`` and ``fmi3GetString``/``fmi3SetString``. A String
variable that is not a parameter or constant, a String read by an equation, a binding, a
``when`` or an assert's condition, and a value other than a string literal, are refused
with file:line. A String constant is dropped (nothing reads its value).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel

from fmus.errors import ModelError
from fmus.exprs import nodes
from fmus.source import Sources

__all__ = ["StringParameter", "split_strings"]


@dataclass(frozen=True)
class StringParameter:
    """One String parameter of the FMU."""

    name: str
    value: str
    description: str = ""


def _value(v, sources: Sources, model: str) -> str:
    given = v.binding if v.binding is not None else v.start
    if given is None:
        return ""
    if isinstance(given, ir.StringLiteral):
        return given.value
    raise ModelError(f"String parameter {v.name!r}: only a string literal is supported as its value",
                     *sources.locate(v.name, model))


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
    exposed = tuple(StringParameter(v.name, _value(v, sources, model), v.comment)
                    for v in strings if v.variability == "parameter")
    return replace(flat, variables=tuple(rest)), exposed
