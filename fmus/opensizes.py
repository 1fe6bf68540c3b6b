"""Open array sizes, ``parameter Real k[:] = {1, 2, 3}``, fixed from the value before flattening.

``modelica`` 0.0.205 evaluates every dimension when it flattens and cannot evaluate ``:``
(nor ``size(k, 1)`` in a declaration), so a class declaring ``k[:]`` is refused. Here the
``:`` takes the size of the value that fixes it:

* in the class itself, the size of its own binding (``k[:] = {1, 2, 3}`` is ``k[3]``), when
  the binding's shape is known there (:func:`fmus.arrays.shape_of`);
* for a component that modifies it, ``Gains g(k = {1, 2})``, the size of the modifier's value:
  ``g`` gets its own copy of the class (placed beside it, so names resolve as before) with
  ``k[2]`` and without its own binding, which the modifier replaces; the same for
  ``extends Gains(k = {1, 2})``;
* for a modifier levels further up, ``Outer o(g(k = {1, 2}))``, ``o`` gets its own copy of
  ``Outer`` whose ``g`` is declared ``g(k = zeros(2))``: a stand-in of the value's size (read where
  the modifier is written), which the modifier still overrides, and the case above from there.

Then ``size(k, i)`` of an array whose size is now written out becomes that number in the
declarations (dimensions, bindings, modifiers, ``extends`` modifiers), where the front end
does not evaluate it (``parameter Integer n = size(k, 1)``, ``extends MIMO(nin = size(K, 2))``).
A size that cannot be read off a value is refused in the model being built, and left to the
front end elsewhere (which refuses it if the class is used so).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from modelica.ir import nodes as ir
from modelica.ir.flatten import FlattenError, Found, Scope

from fmus.arrays import integer, integer_constants, shape_of
from fmus.errors import ModelError
from fmus.rewrite import map_tree

__all__ = ["fix_open_sizes"]

Path = tuple[str, ...]
Shape = tuple[int, ...]


def _open(component: ir.Component) -> bool:
    return any(isinstance(d, ir.Colon) for d in component.dimensions)


def _sized(component: ir.Component, shape: Shape | None, keep_binding: bool) -> ir.Component:
    """``component`` with its ``:`` dimensions taken from ``shape`` (left as it is if they do not fit)."""
    dims = component.dimensions
    if shape is None or len(shape) != len(dims) or any(
            integer(d, {}) not in (None, n) for d, n in zip(dims, shape)):
        return component
    new = tuple(ir.IntLiteral(n) if isinstance(d, ir.Colon) else d for d, n in zip(dims, shape))
    modification = component.modification if keep_binding else dataclasses.replace(component.modification, value=None)
    return dataclasses.replace(component, dimensions=new, modification=modification)


def _merged(mod: ir.Modification, stand_in: ir.Modification) -> ir.Modification:
    """``mod`` overridden by ``stand_in`` (a value replaces the declared one, as the modifier it stands for
    would; entries recursively)."""
    entries = dict(mod.entries)
    for name, sub in stand_in.entries.items():
        entries[name] = _merged(entries[name], sub) if name in entries else sub
    value = stand_in.value if stand_in.value is not None else mod.value
    return dataclasses.replace(mod, value=value, entries=entries)


def _fold_sizes(cls: ir.Class, root: bool) -> ir.Class:
    """``size(a, i)`` and ``size(a)`` of the arrays of known size, as numbers in the declarations."""
    probe = dataclasses.replace(cls, equations=(), initial_equations=(), algorithms=())

    def visit(node: object) -> ir.Expr | None:
        if not (isinstance(node, ir.Call) and node.name == "size" and node.args
                and isinstance(node.args[0], ir.Ref) and len(node.args[0].parts) == 1):
            return None
        shape = shape_of(node.args[0], probe, root)
        if shape is None:
            return None
        if len(node.args) == 1:
            return ir.Array(tuple(ir.IntLiteral(n) for n in shape))
        k = integer(node.args[1], integer_constants(cls, root))
        return ir.IntLiteral(shape[k - 1]) if k is not None and 1 <= k <= len(shape) else None

    components = tuple(dataclasses.replace(c, dimensions=map_tree(c.dimensions, visit),
                                           modification=map_tree(c.modification, visit)) for c in cls.components)
    extends = tuple(dataclasses.replace(e, modification=map_tree(e.modification, visit)) for e in cls.extends)
    return dataclasses.replace(cls, components=components, extends=extends)


def _refuse_open(cls: ir.Class) -> None:
    """An open size left in the model being built: nobody can give it a value any more."""
    for c in cls.components:
        if _open(c):
            where = (c.span.file, c.span.line) if c.span is not None else ("<unknown>", 0)
            why = ("it has no value to take the size from" if c.modification.value is None else
                   "the size of its value is not known when the model is compiled (only literal arrays, "
                   "array built-ins and arrays of known size are read)")
            raise ModelError(f"the open size of {c.name!r} (declared with ':') must be that of its value, and {why}",
                             *where)


class _Sizer:
    """Fixes the open sizes of every class, copying a class for each set of sizes its instances give it."""

    def __init__(self, program: ir.Program, model: str) -> None:
        self.program, self.model = program, model
        self.copies: dict[tuple[Path, tuple[tuple[str, Shape], ...]], str] = {}
        self.extra: dict[Path, list[ir.Class]] = {}

    def visit(self, cls: ir.Class, chain: tuple[ir.Class, ...], path: Path,
              given: Mapping[str, Shape] | None = None) -> ir.Class:
        """``cls`` (resolving in ``chain``, its original) with its sizes fixed; ``given``: sizes set by a modifier."""
        given = given or {}
        classes = tuple(self.visit(c, (c, *chain), (*path, c.name)) for c in cls.classes)
        if cls.restriction in ("package", "type", "function"):  # a function's sizes are its call's (cfunctions)
            return dataclasses.replace(cls, classes=classes)
        root = ".".join(path) == self.model
        sized = dataclasses.replace(cls, classes=classes, components=tuple(
            _sized(c, given[c.name], keep_binding=False) if c.name in given
            else _sized(c, shape_of(c.modification.value, cls, root), keep_binding=True)
            if _open(c) and c.modification.value is not None else c for c in cls.components))
        if root:
            _refuse_open(sized)
        components = tuple(dataclasses.replace(c, type_name=self._retyped(c.type_name, c.modification, c.dimensions,
                                                                          sized, chain, root))
                           for c in sized.components)
        extends = tuple(dataclasses.replace(e, type_name=self._retyped(e.type_name, e.modification, (), sized,
                                                                       chain, root))
                        for e in sized.extends)
        return _fold_sizes(dataclasses.replace(sized, components=components, extends=extends), root)

    def _retyped(self, type_name: str, modification: ir.Modification, dimensions: tuple[ir.Expr, ...],
                 cls: ir.Class, chain: tuple[ir.Class, ...], root: bool) -> str:
        """The class a component (or ``extends``) takes: its own copy when its modifier fixes an open size there."""
        found = self._model_class(chain, type_name)
        if found is None:
            return type_name
        modified = [m for m in found.cls.components if _open(m) and m.name in modification.entries
                    and modification.entries[m.name].value is not None]
        ints = integer_constants(cls, root)
        outer = [integer(d, ints) for d in dimensions]
        given = {}
        for member in modified:
            shape = shape_of(modification.entries[member.name].value, cls, root)
            if shape is None or None in outer or len(shape) != len(outer) + len(member.dimensions) \
                    or list(shape[:len(outer)]) != outer:
                continue  # not read off here: the front end refuses the open size
            given[member.name] = shape[len(outer):]
        nested = {m.name: stand_in for m in found.cls.components if not _open(m) and not outer
                  and m.name in modification.entries
                  and (stand_in := self._stand_in(modification.entries[m.name], m, found, cls, root)) is not None}
        if not given and not nested:
            return type_name
        path = tuple(c.name for c in reversed(found.chain))
        key = (path, tuple(sorted(given.items())), tuple(sorted((k, repr(v)) for k, v in nested.items())))
        if key not in self.copies:
            parts = [f"{k}{'x'.join(map(str, s))}" for k, s in key[1]] + [k for k, _ in key[2]]
            name = f"{found.cls.name}__" + "_".join(parts)
            self.copies[key] = name
            source = dataclasses.replace(found.cls, name=name, components=tuple(
                dataclasses.replace(c, modification=_merged(c.modification, nested[c.name])) if c.name in nested else c
                for c in found.cls.components))
            copy = self.visit(source, found.chain, (*path[:-1], name), given)
            self.extra.setdefault(path[:-1], []).append(copy)
        # by its full name: the copy is beside the class, which the written name may reach through an import
        return ".".join((*path[:-1], self.copies[key]))

    def _model_class(self, chain: tuple[ir.Class, ...], type_name: str) -> Found | None:
        """The class of components ``type_name`` names, seen from ``chain`` (None: not one, or not found)."""
        try:
            found = Scope(self.program, chain).resolve(type_name)
        except (FlattenError, RecursionError):
            return None
        if not isinstance(found, Found) or found.cls.restriction in ("function", "package", "type"):
            return None
        return found

    def _stand_in(self, mod: ir.Modification, member: ir.Component, owner: Found, cls: ir.Class,
                  root: bool) -> ir.Modification | None:
        """What of ``member``'s modifier ``mod`` (written in ``cls``) fixes an open size below it, as stand-ins of
        the values' sizes (``k = zeros(2)``); None if nothing does."""
        found = self._model_class(owner.chain, member.type_name)
        if found is None:
            return None
        entries = {}
        for inner in found.cls.components:
            sub = mod.entries.get(inner.name)
            if sub is None:
                continue
            if _open(inner) and sub.value is not None:
                shape = shape_of(sub.value, cls, root)
                if shape is not None and len(shape) == len(inner.dimensions):
                    entries[inner.name] = ir.Modification(value=ir.Call("zeros", tuple(ir.IntLiteral(n) for n in shape)))
            elif not _open(inner) and not inner.dimensions:
                deeper = self._stand_in(sub, inner, found, cls, root)
                if deeper is not None:
                    entries[inner.name] = deeper
        return ir.Modification(entries=entries) if entries else None

    def place(self, cls: ir.Class, path: Path) -> ir.Class:
        """``cls`` with the copies made of its nested classes beside them."""
        classes = cls.classes + tuple(self.extra.get(path, ()))
        return dataclasses.replace(cls, classes=tuple(self.place(c, (*path, c.name)) for c in classes))


def fix_open_sizes(program: ir.Program, model: str) -> ir.Program:
    """The program with every ``:`` dimension whose size a value fixes written as that size.

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed sources.
    model : str
        The model being built: only there do parameter values count as known.
    """
    sizer = _Sizer(program, model)
    try:
        top = [sizer.visit(c, (c,), (c.name,)) for c in program.classes]
    except RecursionError:  # a class that contains itself: the front end says so
        return program
    return ir.Program(tuple(sizer.place(c, (c.name,)) for c in top + sizer.extra.get((), [])))
