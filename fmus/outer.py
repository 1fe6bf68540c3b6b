"""Bindings that read an ``outer`` component restated as equations, which the front end resolves.

``modelica`` 0.0.205 maps ``world.g`` of an ``outer World world`` to the ``inner`` one in
equations, but not in a declaration's binding: ``Real f = world.g * 2`` flattens to the
unknown ``b.world.g``. A binding of a scalar variable is an equation, so here it becomes
one (``f = world.g * 2``) in the same class. A parameter's binding cannot (its value must be
known before the simulation): left as written, the front end refuses it.
"""

from __future__ import annotations

import dataclasses

from modelica.ir import nodes as ir

from fmus.exprs import nodes

__all__ = ["outer_bindings"]

_SCALARS = frozenset({"Real", "Integer", "Boolean"})


def _reads(node: object, names: set[str]) -> bool:
    """Whether an expression refers to one of ``names`` (first part of a reference)."""
    return any(isinstance(n, ir.Ref) and n.parts[0] in names for n in nodes(node))


def _class(cls: ir.Class) -> ir.Class:
    outer = {c.name for c in cls.components if c.scoping == "outer"}
    classes = tuple(_class(c) for c in cls.classes)
    if not outer or cls.restriction in ("function", "package", "record", "connector"):
        return dataclasses.replace(cls, classes=classes) if classes != cls.classes else cls
    components, equations = [], list(cls.equations)
    for c in cls.components:
        value = c.modification.value
        if (value is not None and c.variability not in ("parameter", "constant") and c.scoping == "none"
                and not c.dimensions and c.type_name in _SCALARS and _reads(value, outer)):
            equations.append(ir.Equal(ir.Ref((c.name,)), value, c.span))
            c = dataclasses.replace(c, modification=dataclasses.replace(c.modification, value=None))
        components.append(c)
    return dataclasses.replace(cls, classes=classes, components=tuple(components), equations=tuple(equations))


def outer_bindings(program: ir.Program) -> ir.Program:
    """The program with every scalar variable's binding that reads an ``outer`` component made an equation.

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed sources.
    """
    return ir.Program(tuple(_class(c) for c in program.classes))
