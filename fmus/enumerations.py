"""Enumeration types as array dimensions and ``for`` ranges, and ``Integer()`` of an enumeration value.

``modelica`` 0.0.205 reads an enumeration value as its ordinal (``Axis.pitch`` is 2), but not
an enumeration type where a size or a range belongs: ``Real y[Axis]`` and ``for a in Axis
loop`` end in "unknown name 'Axis'" (specification 10.1: the type stands for its literals,
``Axis.roll:Axis.yaw``). Before flattening each becomes the equivalent integer size ``3`` or
range ``1:3``, and a literal used as an index its ordinal (``y[Axis.pitch]`` is ``y[2]``, which
the front end does not read either), so that arrays are indexed by the ordinals the front end uses.
After flattening ``Integer(e)``, which the front end leaves as an unknown call, is the ordinal
itself; ``Integer()`` of a Real or Boolean is refused (``integer()`` rounds a Real).
"""

from __future__ import annotations

import dataclasses

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel
from modelica.ir.flatten import FlattenError, Found, Scope

from fmus.errors import ModelError
from fmus.rewrite import map_tree
from fmus.validate import expression_type

__all__ = ["enumeration_ordinals", "enumeration_ranges"]


def _literals(scope: Scope, node: ir.Expr) -> int | None:
    """The number of literals of the enumeration type ``node`` names, or None."""
    if not isinstance(node, ir.Ref):
        return None
    try:
        found = scope.resolve(".".join(node.parts))
    except (FlattenError, RecursionError):
        return None
    return len(found.cls.literals) if isinstance(found, Found) and found.cls.literals else None


def _ordinal(scope: Scope, node: ir.Expr) -> ir.Expr:
    """An enumeration literal ``Axis.pitch`` as its ordinal ``2``; anything else as it is."""
    if not isinstance(node, ir.Ref) or len(node.parts) < 2:
        return node
    try:
        found = scope.resolve(".".join(node.parts[:-1]))
    except (FlattenError, RecursionError):
        return node
    literals = found.cls.literals if isinstance(found, Found) else ()
    return ir.IntLiteral(literals.index(node.parts[-1]) + 1) if node.parts[-1] in literals else node


def _class(program: ir.Program, cls: ir.Class, chain: tuple[ir.Class, ...]) -> ir.Class:
    scope = Scope(program, chain)

    def visit(node: object) -> object | None:
        if isinstance(node, ir.Class):
            return node  # nested classes are restated with their own scope
        if isinstance(node, ir.Subscript):
            return dataclasses.replace(node, base=map_tree(node.base, visit),
                                       indices=tuple(_ordinal(scope, map_tree(i, visit)) for i in node.indices))
        if isinstance(node, ir.ForEquation | ir.ForStatement) and (n := _literals(scope, node.over)) is not None:
            body = map_tree(node.body, visit)
            return dataclasses.replace(node, over=ir.Range(ir.IntLiteral(1), ir.IntLiteral(n), None), body=body)
        if isinstance(node, ir.Component) and node.dimensions:
            sizes = [_literals(scope, d) for d in node.dimensions]
            if any(s is not None for s in sizes):
                dims = tuple(d if s is None else ir.IntLiteral(s) for d, s in zip(node.dimensions, sizes))
                return dataclasses.replace(node, dimensions=dims, modification=map_tree(node.modification, visit))
        return None

    classes = tuple(_class(program, c, (c, *chain)) for c in cls.classes)
    body = {f: map_tree(getattr(cls, f), visit) for f in ("components", "equations", "initial_equations",
                                                            "algorithms", "initial_algorithms")}
    return dataclasses.replace(cls, classes=classes, **body)


def enumeration_ranges(program: ir.Program) -> ir.Program:
    """The program with enumeration types as sizes and ``for`` ranges written as integers (see above).

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed sources.
    """
    if not any(_has_enumeration(c) for c in program.classes):
        return program
    return ir.Program(tuple(_class(program, c, (c,)) for c in program.classes))


def _has_enumeration(cls: ir.Class) -> bool:
    return bool(cls.literals) or any(_has_enumeration(c) for c in cls.classes)


def enumeration_ordinals(flat: FlatModel, where) -> FlatModel:
    """``flat`` with ``Integer(e)`` of an enumeration value replaced by ``e`` (its ordinal already).

    ``where(word)`` gives the file and line for a refusal.

    Raises
    ------
    ModelError
        ``Integer()`` of a Real or a Boolean.
    """
    types = {v.name: v.base_type for v in flat.variables}

    def visit(node: object) -> object | None:
        if isinstance(node, ir.Call) and node.name == "Integer" and len(node.args) == 1 and not node.named:
            arg = map_tree(node.args[0], visit)
            kind = expression_type(arg, types)
            if kind in ("Real", "Boolean"):
                raise ModelError(f"Integer() takes an enumeration value, not a {kind} (integer() rounds a Real "
                                 f"down)", *where("Integer"))
            return arg
        return None

    return map_tree(flat, visit)
