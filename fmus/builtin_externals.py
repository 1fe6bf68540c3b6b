"""``external "builtin"`` functions, such as the Modelica Standard Library's ``Modelica.Math.sin``.

Such a function has no body: it names a built-in (``external "builtin" y = sin(u);``, or the
function's own name with ``external "builtin";``). Every call of it, found by the lookup of
the class it is written in (imports included), becomes that built-in's call with the
function's inputs in the built-in's order, before the front end reads the program; the
function itself is then dropped, so that a scope importing it (``import Modelica.Math.*``)
reads ``sin`` as the built-in again. A built-in the translator does not know, or a clause of
another form, is refused at the clause where the function is called (:mod:`fmus.externals`).
"""

from __future__ import annotations

import dataclasses

from modelica.ir import nodes as ir

from fmus.cfunctions import resolve_class, walk_classes
from fmus.errors import ModelError
from fmus.externals import builtin_of
from fmus.rewrite import map_tree
from fmus.source import Sources

__all__ = ["restate_builtin_calls"]


def restate_builtin_calls(program: ir.Program, sources: Sources) -> ir.Program:
    """``program`` with the calls of its ``external "builtin"`` functions as calls of the built-ins.

    A builtin clause that cannot be read, or names an unknown built-in, is left to
    :func:`fmus.externals.external_call`, which refuses it where the function is called.
    """
    index = dict(walk_classes(program.classes))
    builtins = {}
    for q, cls in index.items():
        if cls.restriction == "function":
            try:
                found = builtin_of(sources, q, cls)
            except ModelError:  # refused where it is called (fmus.externals.external_call)
                continue
            if found is not None:
                builtins[q] = found
    if not builtins:
        return program

    def rebuild(cls: ir.Class, qualified: str) -> ir.Class:
        def visit(node: object) -> object | None:
            if not isinstance(node, ir.Call):
                return None
            target = resolve_class(index, qualified, node.name)
            args = tuple(map_tree(a, visit) for a in node.args)
            named = tuple((n, map_tree(a, visit)) for n, a in node.named)
            if target not in builtins:
                return dataclasses.replace(node, args=args, named=named)
            name, order = builtins[target]
            inputs = [c.name for c in index[target].components if c.causality == "input"]
            given = {**dict(zip(inputs, args)), **dict(named)}
            if set(given) != set(inputs) or len(args) > len(inputs):
                return dataclasses.replace(node, args=args, named=named)  # refused by fmus.calls
            return ir.Call(name, tuple(given[inputs[k]] for k in order))

        parts = {f: map_tree(getattr(cls, f), visit)
                 for f in ("components", "equations", "initial_equations", "algorithms", "extends")}
        return dataclasses.replace(cls, **parts, classes=tuple(rebuild(c, f"{qualified}.{c.name}") for c in cls.classes
                                                               if f"{qualified}.{c.name}" not in builtins))

    return ir.Program(tuple(rebuild(c, c.name) for c in program.classes if c.name not in builtins))
