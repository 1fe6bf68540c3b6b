"""Flat equations of whole arrays the front end left unscalarized, written element by element.

``modelica`` 0.0.205 scalarizes the equations of the classes, but not the connection
equations of a connector with array members: ``connect(d.b, l.b)`` of ``connector Bus Real
v[2]; flow Real i[2]; end Bus;`` flattens to ``d.b.v = l.b.v`` and ``d.b.i + l.b.i = 0``, whose
names are not variables (``d.b.v[1]``, ``d.b.v[2]`` are). Here such an equation becomes one
equation per element, when every array in it has the same shape and the operations between
them are element-wise (``+``, ``-``, a scalar factor, a negation); anything else is left as it
is, for :mod:`fmus.validate` to refuse by name.
"""

from __future__ import annotations

import dataclasses
import re
from itertools import product

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel

from fmus.exprs import subexpressions

__all__ = ["scalarize_arrays"]

_ELEMENT = re.compile(r"^(.*)\[([\d,]+)\]$")

Shape = tuple[int, ...]


class _NotElementwise(Exception):
    pass


def _shapes(flat: FlatModel) -> dict[str, Shape]:
    """Shape of every array whose elements are flat variables (``a.v`` -> (2,) from ``a.v[1]``, ``a.v[2]``)."""
    largest: dict[str, tuple[int, ...]] = {}
    for v in flat.variables:
        m = _ELEMENT.match(v.name)
        if m:
            index = tuple(int(k) for k in m.group(2).split(","))
            seen = largest.get(m.group(1))
            largest[m.group(1)] = index if seen is None else tuple(max(a, b) for a, b in zip(seen, index))
    return largest


def _element(node: ir.Expr, index: tuple[int, ...], shapes: dict[str, Shape], names: set[str]) -> ir.Expr:
    """Element ``index`` of an element-wise expression of arrays, or the scalar itself."""
    match node:
        case ir.Ref() if node.name in shapes and node.name not in names:
            last = f"{node.parts[-1]}[{','.join(map(str, index))}]"
            return dataclasses.replace(node, parts=(*node.parts[:-1], last))
        case ir.Ref() | ir.IntLiteral() | ir.RealLiteral():
            return node
        case ir.Unary(op="-", operand=a):
            return dataclasses.replace(node, operand=_element(a, index, shapes, names))
        case ir.Binary(op="+" | "-" | ".+" | ".-" | ".*", lhs=a, rhs=b):
            return dataclasses.replace(node, op=node.op.lstrip("."), lhs=_element(a, index, shapes, names),
                                       rhs=_element(b, index, shapes, names))
        case ir.Binary(op="*" | "/", lhs=a, rhs=b) if not (_arrays(a, shapes, names) and _arrays(b, shapes, names)):
            return dataclasses.replace(node, lhs=_element(a, index, shapes, names), rhs=_element(b, index, shapes, names))
    raise _NotElementwise


def _arrays(node: ir.Expr, shapes: dict[str, Shape], names: set[str]) -> set[Shape]:
    """Shapes of the whole arrays ``node`` reads."""
    return {shapes[n.name] for n in subexpressions(node) if isinstance(n, ir.Ref) and n.name in shapes
            and n.name not in names}


def _split(eq: ir.Equation, shapes: dict[str, Shape], names: set[str]) -> tuple[ir.Equation, ...]:
    if not isinstance(eq, ir.Equal):
        return (eq,)
    found = _arrays(eq.lhs, shapes, names) | _arrays(eq.rhs, shapes, names)
    if len(found) != 1:
        return (eq,)  # scalar, or arrays of different shapes: not ours to restate
    shape = found.pop()
    try:
        return tuple(ir.Equal(_element(eq.lhs, index, shapes, names), _element(eq.rhs, index, shapes, names), eq.span)
                     for index in product(*(range(1, n + 1) for n in shape)))
    except _NotElementwise:
        return (eq,)


def scalarize_arrays(flat: FlatModel) -> FlatModel:
    """``flat`` with its element-wise equations of whole arrays written element by element (see above).

    Parameters
    ----------
    flat : modelica.ir.flat.FlatModel
        The front end's flat model.
    """
    names = {v.name for v in flat.variables}
    shapes = _shapes(flat)
    if not shapes:
        return flat
    return dataclasses.replace(
        flat, equations=tuple(e for eq in flat.equations for e in _split(eq, shapes, names)),
        initial_equations=tuple(e for eq in flat.initial_equations for e in _split(eq, shapes, names)))
