"""Walking front-end expressions (``modelica.ir`` nodes)."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

from modelica.ir import nodes as ir

__all__ = ["nodes", "subexpressions"]


def nodes(node: object) -> Iterator[object]:
    """``node`` and every node under it: statements, expressions, modifications (not into nested classes)."""
    yield node
    if isinstance(node, tuple):
        for item in node:
            yield from nodes(item)
    elif isinstance(node, ir.Modification):
        yield from nodes(node.value)
        for entry in node.entries.values():
            yield from nodes(entry)
    elif dataclasses.is_dataclass(node) and not isinstance(node, type | ir.Span | ir.Class):
        for f in dataclasses.fields(node):
            yield from nodes(getattr(node, f.name))


def subexpressions(node: ir.Expr, *, into_no_event: bool = True) -> Iterator[ir.Expr]:
    """``node`` and every expression inside it, depth first (not inside ``noEvent`` if asked)."""
    yield node
    match node:
        case ir.Call(name="noEvent") if not into_no_event:
            return
        case ir.Call(args=args, named=named):
            for a in (*args, *(v for _, v in named)):
                yield from subexpressions(a, into_no_event=into_no_event)
        case ir.Binary(lhs=a, rhs=b):
            yield from subexpressions(a, into_no_event=into_no_event)
            yield from subexpressions(b, into_no_event=into_no_event)
        case ir.Unary(operand=a):
            yield from subexpressions(a, into_no_event=into_no_event)
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            for part in (c, a, b):
                yield from subexpressions(part, into_no_event=into_no_event)
        case ir.Array(elements=items):
            for a in items:
                yield from subexpressions(a, into_no_event=into_no_event)
