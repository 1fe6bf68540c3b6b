"""``extends Base(redeclare model F = G)`` restated as ``extends Base__Derived``, a copy of Base with F = G.

``modelica`` 0.0.205 ignores a class redeclaration in an ``extends`` modifier (the base keeps
its original class, silently; :mod:`fmus.validate` refuses it). The same redeclaration on a
component works, so here the base class is copied, beside the original, with its replaceable
nested class replaced, and the ``extends`` names the copy. This is done only when the names
in the redeclaration mean the same classes from the copy's place as from the derived class;
otherwise the extends is left as written, and refused.
"""

from __future__ import annotations

import dataclasses

from modelica.ir import nodes as ir
from modelica.ir.flatten import FlattenError, Found, Scope

__all__ = ["redeclare_extends"]

Path = tuple[str, ...]


def _resolve(program: ir.Program, chain: tuple[ir.Class, ...], name: str) -> ir.Class | None:
    try:
        found = Scope(program, chain).resolve(name)
    except (FlattenError, RecursionError):
        return None
    return found.cls if isinstance(found, Found) else None


def _names(cls: ir.Class) -> list[str]:
    """Class names the redeclared class refers to (its bases and component types)."""
    return [e.type_name for e in cls.extends] + [c.type_name for c in cls.components]


def _restated(program: ir.Program, chain: tuple[ir.Class, ...], base: ir.Extends,
              taken: set[tuple[Path, str]]) -> tuple[Path, ir.Class, ir.Extends] | None:
    """(package path of the copy, the copy, the new extends clause), or None to leave it."""
    redeclared = {k: v.redeclare for k, v in base.modification.entries.items() if isinstance(v.redeclare, ir.Class)}
    if not redeclared:
        return None
    try:
        found = Scope(program, chain).resolve(base.type_name)
    except (FlattenError, RecursionError):
        return None
    if not isinstance(found, Found):
        return None
    original = found.cls
    classes = list(original.classes)
    for name, new in redeclared.items():
        k = next((i for i, c in enumerate(classes) if c.name == name and c.replaceable), None)
        same = all(_resolve(program, chain, n) is _resolve(program, (new, *found.chain), n) is not None
                   for n in _names(new))
        if k is None or not same:
            return None
        classes[k] = dataclasses.replace(new, replaceable=True)
    package = tuple(c.name for c in reversed(found.chain[1:]))
    name = f"{original.name}__{chain[0].name}"
    if (package, name) in taken or any(c.name == name for c in (found.chain[1].classes if len(found.chain) > 1
                                                                    else program.classes)):
        return None
    taken.add((package, name))
    entries = {k: v for k, v in base.modification.entries.items() if k not in redeclared}
    head = base.type_name.rsplit(".", 1)
    type_name = f"{head[0]}.{name}" if len(head) == 2 else name
    return (package, dataclasses.replace(original, name=name, classes=tuple(classes)),
            dataclasses.replace(base, type_name=type_name,
                                modification=dataclasses.replace(base.modification, entries=entries)))


def redeclare_extends(program: ir.Program) -> ir.Program:
    """The program with every class redeclaration in an ``extends`` modifier restated (see above).

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed sources.
    """
    copies: dict[Path, list[ir.Class]] = {}
    new_extends: dict[Path, dict[int, ir.Extends]] = {}
    taken: set[tuple[Path, str]] = set()

    def visit(cls: ir.Class, chain: tuple[ir.Class, ...], path: Path) -> None:
        for i, base in enumerate(cls.extends):
            restated = _restated(program, chain, base, taken)
            if restated is not None:
                package, copy, clause = restated
                copies.setdefault(package, []).append(copy)
                new_extends.setdefault(path, {})[i] = clause
        for c in cls.classes:
            visit(c, (c, *chain), (*path, c.name))

    for top in program.classes:
        visit(top, (top,), (top.name,))
    if not copies:
        return program

    def rebuild(cls: ir.Class, path: Path) -> ir.Class:
        extends = tuple(new_extends.get(path, {}).get(i, e) for i, e in enumerate(cls.extends))
        classes = tuple(rebuild(c, (*path, c.name)) for c in cls.classes) + tuple(copies.get(path, ()))
        return dataclasses.replace(cls, extends=extends, classes=classes)

    top = tuple(rebuild(c, (c.name,)) for c in program.classes) + tuple(copies.get((), ()))
    return ir.Program(top)
