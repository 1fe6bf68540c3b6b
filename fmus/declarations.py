"""Declaration equations that call user functions, restated as equations.

``modelica`` 0.0.205 inlines user functions in equations, but not in the declaration
equation of a variable (``Real y = f(time)`` reached the flat model as ``y = f(time)``
with ``f`` unresolved, whatever the function's annotations). For a variable that is not a
parameter or constant, the declaration equation *is* an equation of its class
(specification 4.4.1), so :func:`equations_from_declarations` moves it into the class's
equation section, where the front end inlines the call in the scope it was written in.

A modifier replaces a declaration equation (``extends Base(y = 2)``, ``Sub s(y = 2)``):
moved, it would stay beside the modifier's. So a variable whose name any modifier of the
program names is left alone: like a call in a parameter's binding or a start value, its call
is then translated to C (:mod:`fmus.cfunctions`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

from modelica.ir import nodes as ir

from fmus.exprs import nodes
from fmus.symbolic import SUPPORTED_CALLS

__all__ = ["equations_from_declarations"]

_BUILTIN = SUPPORTED_CALLS | {"pre", "edge", "change", "initial", "terminal", "sample"}


def _modified_names(modification: ir.Modification) -> Iterator[str]:
    for name, entry in modification.entries.items():
        yield name.split(".")[0]
        yield from _modified_names(entry)


def _all_modified(classes: tuple[ir.Class, ...]) -> set[str]:
    """Every name a modifier of a component, an extends or a redeclaration sets, at any depth."""
    out: set[str] = set()
    for cls in classes:
        for holder in (*cls.components, *cls.redeclarations, *cls.extends):
            out.update(_modified_names(holder.modification))
        out |= _all_modified(cls.classes)
    return out


def _functions(classes: tuple[ir.Class, ...]) -> set[str]:
    """The names of the program's functions (the last part: a call may qualify them or not)."""
    return {n for c in classes for n in ({c.name} if c.restriction == "function" else set()) | _functions(c.classes)}


def _movable(c: ir.Component, modified: set[str], functions: set[str]) -> bool:
    return (c.variability in ("continuous", "discrete") and c.modification.value is not None
            and c.condition is None and c.scoping != "outer" and c.name not in modified
            and any(isinstance(n, ir.Call) and n.name not in _BUILTIN and n.name.split(".")[-1] in functions
                    for n in nodes(c.modification.value)))


def _class(cls: ir.Class, modified: set[str], functions: set[str]) -> ir.Class:
    classes = tuple(_class(c, modified, functions) for c in cls.classes)
    if cls.restriction in ("function", "record", "package", "type"):
        return dataclasses.replace(cls, classes=classes) if classes != cls.classes else cls
    moved = [c for c in cls.components if _movable(c, modified, functions)]
    if not moved and classes == cls.classes:
        return cls
    ids = {id(c) for c in moved}
    components = tuple(dataclasses.replace(c, modification=dataclasses.replace(c.modification, value=None))
                       if id(c) in ids else c for c in cls.components)
    equations = tuple(ir.Equal(ir.Ref((c.name,)), c.modification.value, c.span) for c in moved)
    return dataclasses.replace(cls, components=components, equations=equations + cls.equations, classes=classes)


def equations_from_declarations(program: ir.Program) -> ir.Program:
    """The program with the declaration equations of variables that call user functions moved to equations.

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed program (after our earlier passes).

    Returns
    -------
    modelica.ir.Program
        Each class's non-parameter components whose declaration equation calls a function of
        the program, and that no modifier of the program names, declared
        without it, and the equation ``name = value`` added to the class's equations.
    """
    modified, functions = _all_modified(program.classes), _functions(program.classes)
    return ir.Program(tuple(_class(c, modified, functions) for c in program.classes))
