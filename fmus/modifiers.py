"""Whole-array modifiers: ``each``, and one entry of an array value per element.

The parser drops ``each``, and the front end gives every element of an array modified as a
whole the whole value (``Filter f[3](T = {0.1, 0.2, 0.3})`` binds each ``f[k].T`` to the
array). :func:`spread_each` restores ``each`` before flattening; :func:`index_array_modifiers`
reads each element's entry out after it.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel
from modelica.ir.flatten import element

from fmus.arrays import integer, integer_constants
from fmus.errors import ModelError
from fmus.source import Sources

__all__ = ["index_array_modifiers", "spread_each"]


def index_array_modifiers(flat: FlatModel, sources: Sources, model: str) -> FlatModel:
    """Each element of an array modified as a whole takes its own entry of the modifier's value.

    The front end gives every element the whole array: ``Filter f[3](T = {0.1, 0.2, 0.3})``
    binds each ``f[k].T`` to ``{0.1, 0.2, 0.3}``, and ``s(e = {1, 0, 0})`` each ``s.e[k]``.
    A flat variable is a scalar, so an array value of depth ``n`` is read out at the last ``n``
    subscripts of its name (``f[2].T`` → entry 2; ``g[1].e[3]`` with a matrix → entry [1, 3]).
    A name of an array, ``g(k = kk)``, is read out the same way, as the element ``kk[2]``.
    A value that does not fit is left as it is, for the translator to refuse.

    Raises
    ------
    ModelError
        A value listing more or fewer entries than the array it is given to has elements.
    """
    names = {v.name for v in flat.variables}
    arrays: dict[str, list[tuple[int, ...]]] = {}
    for name in names:
        arrays.setdefault(_SUBSCRIPT.sub("[]", name), []).append(_subscripts(name))
    variables = []
    for v in flat.variables:
        changes = {}
        subscripts = _subscripts(v.name)
        for attribute in ("binding", "start"):
            value = getattr(v, attribute)
            if isinstance(value, ir.Array):
                picked = _pick(value, subscripts)
                if picked is not None:
                    _check_sizes(v.name, value, subscripts, arrays[_SUBSCRIPT.sub("[]", v.name)], sources, model)
            else:
                picked = _element_of(value, list(subscripts), names) if isinstance(value, ir.Ref) else None
            if picked is not None:
                changes[attribute] = picked
        variables.append(dataclasses.replace(v, **changes) if changes else v)
    return dataclasses.replace(flat, variables=tuple(variables) if isinstance(flat.variables, tuple) else variables)


_SUBSCRIPT = re.compile(r"\[([\d, ]+)\]")


def _subscripts(name: str) -> tuple[int, ...]:
    return tuple(int(i) for part in _SUBSCRIPT.findall(name) for i in part.split(","))


def _check_sizes(name: str, value: ir.Array, subscripts: tuple[int, ...], siblings: list[tuple[int, ...]],
                 sources: Sources, model: str) -> None:
    """The value read out at the last subscripts of ``name`` has one entry per element at every level."""
    for p in range(len(subscripts) - _depth(value), len(subscripts)):
        size = max(s[p] for s in siblings if s[:p] == subscripts[:p])
        if len(value.elements) != size:
            base = _SUBSCRIPT.sub("", name)
            raise ModelError(f"the value given to {base!r} lists {len(value.elements)} entries for its {size} "
                             f"elements (a size declared ':' is taken only from the declaration's own value or a "
                             f"modifier of a component that is no array)", *sources.locate(name, model))
        value = value.elements[subscripts[p] - 1]


def _depth(value: ir.Expr) -> int:
    """How many array levels ``value`` has (an empty array is one)."""
    depth = 0
    while isinstance(value, ir.Array):
        depth, value = depth + 1, value.elements[0] if value.elements else None
    return depth


def _element_of(ref: ir.Ref, subscripts: list[int], names: set[str]) -> ir.Ref | None:
    """The element of the array ``ref`` names at the last subscripts of the variable it is given to."""
    for rank in range(1, len(subscripts) + 1):
        last = element(ref.parts[-1], subscripts[len(subscripts) - rank:])
        if ".".join((*ref.parts[:-1], last)) in names:
            return dataclasses.replace(ref, parts=(*ref.parts[:-1], last))
    return None


def _pick(value: ir.Expr, subscripts: tuple[int, ...]) -> ir.Expr | None:
    depth = _depth(value)
    if depth > len(subscripts):
        return None
    for k in subscripts[len(subscripts) - depth:]:
        if not 1 <= k <= len(value.elements):
            return None
        value = value.elements[k - 1]
    return value


def spread_each(program: ir.Program, texts: Mapping[str, str]) -> ir.Program:
    """``Sensor s[2](each e = {0, 1, 0})`` as ``Sensor s[2](e = {{0, 1, 0}, {0, 1, 0}})``.

    The parser drops ``each``, and the front end then reads an array value as one entry per
    element of ``s`` (silently wrong). The prefix is read from the declaration's text, and the
    value repeated over the component's dimensions, which is what ``each`` means.

    Raises
    ------
    ModelError
        ``each`` with an array value on an array whose size is not an Integer literal.
    """
    def visit(cls: ir.Class) -> ir.Class:
        ints = integer_constants(cls, False)
        components = tuple(_spread(c, ints, texts) if c.dimensions and c.modification.entries else c
                           for c in cls.components)
        return dataclasses.replace(cls, components=components, classes=tuple(visit(c) for c in cls.classes))
    return ir.Program(tuple(visit(c) for c in program.classes))


def _spread(component: ir.Component, ints: dict[str, int], texts: Mapping[str, str]) -> ir.Component:
    span = component.span
    if span is None or span.file not in texts:
        return component
    lines = texts[span.file].splitlines()
    each = set(re.findall(r"\beach\s+(\w+)", _own_modification(
        _code("\n".join(lines[span.line - 1:span.line + 20]))[max(span.column - 1, 0):])))
    entries = dict(component.modification.entries)
    for name in each & set(entries):
        value = entries[name].value
        if not isinstance(value, ir.Array | ir.Matrix | ir.Call):
            continue  # a scalar broadcasts already
        dims = [integer(d, ints) for d in component.dimensions]
        if any(d is None for d in dims):
            raise ModelError(f"'each {name}' with an array value on {component.name!r}, whose size is not an Integer "
                             f"literal or constant, is not supported", span.file, span.line)
        for size in reversed(dims):
            value = ir.Array((value,) * size)
        entries[name] = dataclasses.replace(entries[name], value=value)
    return dataclasses.replace(component, modification=dataclasses.replace(component.modification, entries=entries))


def _own_modification(text: str) -> str:
    """The parenthesized modification at the start of a declaration's text (``f[3](...)``), up to its ``)``."""
    opening = re.match(r"\s*\w+\s*(?:\[[^\]]*\])?\s*\(", text)
    if opening is None:
        return ""
    depth = 1
    for k in range(opening.end(), len(text)):
        depth += {"(": 1, ")": -1}.get(text[k], 0)
        if depth == 0:
            return text[opening.end():k]
    return text[opening.end():]


def _code(text: str) -> str:
    """``text`` without comments and string literals."""
    return re.sub(r'//[^\n]*|/\*.*?\*/|"(?:[^"\\]|\\.)*"', '""', text, flags=re.S)
