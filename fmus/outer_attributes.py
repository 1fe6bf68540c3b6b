"""``outer`` components read in a variable's attributes, resolved to their ``inner`` element.

``modelica`` 0.0.205 resolves an ``outer`` component in equations but not in the attributes of
a declaration: ``parameter Real weight = 2 * world.g`` in the component ``b`` (whose class
declares ``outer World world``) reached the flat model as ``2 * b.world.g``, the name of
nothing. By the specification (5.4) the element an ``outer`` stands for is the ``inner`` one of
the same name in the nearest enclosing instance: for ``a.b.world.g``, ``a.world.g`` if ``a``
holds an ``inner world``, else ``world.g``. Here each such name (binding, start, nominal,
min, max) is looked up that way among the flat variables; the first that exists is taken, when
the name it drops is an ``outer`` component of the program and the one it keeps an ``inner``.
"""

from __future__ import annotations

import dataclasses

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel, FlatVariable

from fmus.events import rewrite

__all__ = ["resolve_outer_attributes"]

_ATTRIBUTES = ("binding", "start", "nominal", "minimum", "maximum")


def _scoped(program: ir.Program, scoping: str) -> set[str]:
    """Names of the components declared with ``scoping`` (``inner``/``outer``) anywhere in the program."""
    found: set[str] = set()

    def collect(classes: tuple[ir.Class, ...]) -> None:
        for c in classes:
            found.update(k.name for k in c.components if k.scoping in (scoping, "inner outer"))
            collect(c.classes)

    collect(program.classes)
    return found


def _inner(parts: tuple[str, ...], known: set[str], outer: set[str], inner: set[str]) -> tuple[str, ...] | None:
    """The flat name an unresolved ``parts`` stands for through an ``outer`` in it, or None."""
    for i in range(len(parts) - 1, 0, -1):  # parts[i]: the outer component, parts[:i] the instance declaring it
        if parts[i] not in outer or parts[i] not in inner:
            continue
        for j in range(i - 1, -1, -1):      # the nearest enclosing instance first
            candidate = parts[:j] + parts[i:]
            if ".".join(candidate) in known:
                return candidate
    return None


def resolve_outer_attributes(flat: FlatModel, program: ir.Program) -> FlatModel:
    """``flat`` with the names of its variables' attributes that go through an ``outer`` read from its ``inner``."""
    outer, inner = _scoped(program, "outer"), _scoped(program, "inner")
    if not outer:
        return flat
    known = {v.name for v in flat.variables}

    def resolve(node: ir.Expr) -> ir.Expr | None:
        if isinstance(node, ir.Ref) and ".".join(node.parts) not in known:
            found = _inner(node.parts, known, outer, inner)
            if found is not None:
                return dataclasses.replace(node, parts=found)
        return None

    def variable(v: FlatVariable) -> FlatVariable:
        changes = {a: rewrite(getattr(v, a), resolve) for a in _ATTRIBUTES if getattr(v, a) is not None}
        return dataclasses.replace(v, **changes)

    return dataclasses.replace(flat, variables=tuple(variable(v) for v in flat.variables))
