"""Declaration equations the front end does not resolve, restated as equations.

``modelica`` 0.0.205 resolves these in equations but not in the declaration equation
of a variable:

* a user function's call: ``Real y = f(time)`` reached the flat model as ``y = f(time)`` with
  ``f`` not inlined, whatever the function's annotations;
* an ``outer`` component: ``Real f = world.g * 2`` flattened to the unknown ``b.world.g``;
* an element of an array of components or records: ``Real y = ps[1].k`` (quoted ``'ps[1]'.k`` by
  :mod:`fmus.source`), which :mod:`fmus.elements` addresses in equations only;
* a record returned by a function: ``State s = step(s0, time)`` was taken for a constructor of
  another record (a redeclaration); as an equation, :mod:`fmus.records` splits it field by field.

For a variable (scalar, array, or a record bound to a function's call) that is not a parameter or
constant, the declaration equation *is* an equation of its class (specification 4.4.1), so
:func:`equations_from_declarations` moves it into the class's equation section, where the
front end resolves them in the scope it was
written in. A parameter's binding cannot move (its value must be known before the
simulation): a call there is translated to C (:mod:`fmus.cfunctions`), an ``outer`` is refused
by the front end.

A modifier replaces a declaration equation (``extends Base(y = 2)``, ``Sub s(y = 2)``, on an
instance of the class or of one extending it): moved, it would stay beside the modifier's.
Such a variable keeps its binding (a call in it is then translated to C, like one in a
parameter's binding).
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterator

from modelica.ir import nodes as ir

from fmus.exprs import nodes
from fmus.symbolic import SUPPORTED_CALLS

__all__ = ["equations_from_declarations"]

_BUILTIN = SUPPORTED_CALLS | {"pre", "edge", "change", "initial", "terminal", "sample"}
_SCALARS = frozenset({"Real", "Integer", "Boolean"})
_ELEMENT = re.compile(r"^'\w+\[.*\]'$")  # 'ps[1]' in 'ps[1]'.k


def _short(name: str) -> str:
    return name.split(".")[-1]


def _entries(modification: ir.Modification, target: str | None) -> Iterator[tuple[str | None, str]]:
    """(class modified, or None where not known, name) of every entry of ``modification``."""
    for name, entry in modification.entries.items():
        yield target, name.split(".")[0]
        yield from _entries(entry, None)  # a nested entry modifies a member, of a type not looked up here


@dataclasses.dataclass(frozen=True)
class _Program:
    """What the restatement needs to know about the whole program."""

    functions: set[str]                          # short names of its functions
    modified: set[tuple[str | None, str]]        # (short name of the class modified, element name)
    bases: dict[str, set[str]]                   # short class name -> short names of the classes it extends

    @classmethod
    def of(cls, classes: tuple[ir.Class, ...]) -> _Program:
        out = cls(set(), set(), {})

        def walk(c: ir.Class) -> None:
            if c.restriction == "function":
                out.functions.add(c.name)
            out.bases.setdefault(c.name, set()).update(_short(e.type_name) for e in c.extends)
            for e in c.extends:
                out.modified.update(_entries(e.modification, _short(e.type_name)))
            for component in (*c.components, *c.redeclarations):
                out.modified.update(_entries(component.modification, _short(component.type_name)))
            for inner in c.classes:
                walk(inner)

        for c in classes:
            walk(c)
        return out

    def is_modified(self, owner: str, name: str) -> bool:
        """Whether a modifier may replace element ``name`` of class ``owner`` (directly or through an extends)."""
        if (None, name) in self.modified:
            return True
        heirs, todo = {owner}, [owner]
        while todo:
            base = todo.pop()
            for c, extended in self.bases.items():
                if base in extended and c not in heirs:
                    heirs.add(c)
                    todo.append(c)
        return any((c, name) in self.modified for c in heirs)


def _unresolved(value: ir.Expr, outer: set[str], program: _Program) -> bool:
    """Whether ``value`` calls one of the program's functions, reads an ``outer`` component or an element."""
    return any((isinstance(n, ir.Call) and n.name not in _BUILTIN and _short(n.name) in program.functions)
               or (isinstance(n, ir.Ref) and (n.parts[0] in outer or _ELEMENT.match(n.parts[0]) is not None))
               for n in nodes(value))


def _record_call(value: ir.Expr, program: _Program) -> bool:
    """Whether a record's binding is a call of one of the program's functions (for :mod:`fmus.records`)."""
    return isinstance(value, ir.Call) and value.name not in _BUILTIN and _short(value.name) in program.functions


def _class(cls: ir.Class, program: _Program) -> ir.Class:
    classes = tuple(_class(c, program) for c in cls.classes)
    if cls.restriction in ("function", "record", "package", "type", "connector"):
        return dataclasses.replace(cls, classes=classes) if classes != cls.classes else cls
    outer = {c.name for c in cls.components if c.scoping == "outer"}
    moved = [c for c in cls.components
             if c.variability in ("continuous", "discrete") and c.modification.value is not None
             and c.condition is None and c.scoping == "none"
             and (_unresolved(c.modification.value, outer, program) if c.type_name in _SCALARS
                  else _record_call(c.modification.value, program))
             and not program.is_modified(cls.name, c.name)]
    if not moved and classes == cls.classes:
        return cls
    ids = {id(c) for c in moved}
    components = tuple(dataclasses.replace(c, modification=dataclasses.replace(c.modification, value=None))
                       if id(c) in ids else c for c in cls.components)
    equations = tuple(ir.Equal(ir.Ref((c.name,)), c.modification.value, c.span) for c in moved)
    return dataclasses.replace(cls, components=components, equations=cls.equations + equations, classes=classes)


def equations_from_declarations(program: ir.Program) -> ir.Program:
    """The program with the declaration equations the front end does not resolve moved to equations.

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed sources.

    Returns
    -------
    modelica.ir.Program
        Each class's scalar non-parameter variables whose declaration equation calls a function
        of the program, reads an ``outer`` component or an element, and its records bound to a call of
        a function of the program, that no modifier may replace,
        declared without it, and the equation ``name = value`` added to the class's equations.
    """
    known = _Program.of(program.classes)
    return ir.Program(tuple(_class(c, known) for c in program.classes))
