"""Array types (``type Vec3 = Real[3]``, specification 4.5.1), restated as arrays of a scalar type.

``modelica`` 0.0.205 neither parses a short class definition with array dimensions nor
flattens a component of such a type. Two steps make them ordinary arrays:

* before parsing, :func:`mark_array_types` moves the dimensions into the type's modification
  (``type Vec3 = Real(__fmus_dims = {3})``), which the parser reads; lines stay where they were;
* before flattening, :func:`expand_array_types` gives every component of an array type the
  type's dimensions after its own (``Vec3 r[2]`` is ``Real r[2, 3]``, specification 10.1), and
  makes the type scalar. A type extending an array type (``type Pos3 = Vec3(each unit = "m")``,
  ``type M = Vec3[2]``) adds its own dimensions in front of its base's. The type's array-valued
  modifiers (``start = {1, 2, 3}``) move to the components, below their own modifiers and
  repeated over their own dimensions; its scalar ones (``each unit = "m"``) apply to every element.

Where no modifier of the chain of types reads a name, the component is declared of the
predefined type at its end with all of the chain's modifiers (``Real r[2, 3](unit = "m")``), so
the passes that know the shapes of predefined arrays only (:mod:`fmus.arrays`) know its shape;
else the scalar modifiers stay on the type, read in its scope. A size of the type that is a name
reads in the type's scope: an enumeration is its number of literals, an Integer constant with a
literal value that value. What cannot be restated so is refused at a component of a class the
model uses: another size that is not an Integer literal (unless the type is declared in the
component's own scope), a replaceable array type, an array-valued modifier of the type that reads
a name, or one to repeat over a size that is not a literal.
"""

from __future__ import annotations

import dataclasses
import re

from modelica.ir import nodes as ir
from modelica.ir.flatten import FlattenError, Found, Scope

from fmus.arrays import integer_constants
from fmus.errors import ModelError
from fmus.exprs import subexpressions
from fmus.rewrite import map_tree

__all__ = ["expand_array_types", "mark_array_types"]

_MARK = "__fmus_dims"
_COLON = ":"  # an open size, written as a string in the marker (a colon is no expression)
_BUILTIN = frozenset({"Real", "Integer", "Boolean", "String"})
_ARRAY_CALLS = frozenset({"fill", "zeros", "ones", "linspace", "identity", "diagonal", "cat"})
_HEAD = re.compile(r"\btype\s+\w+\s*=\s*(?:(?:input|output)\s+)?[A-Za-z_][\w.]*\s*\[")


def mark_array_types(text: str, code: str) -> str:
    """``type T = B[d](m)`` as ``type T = B(__fmus_dims = {d}, m)``, which the parser reads.

    Parameters
    ----------
    text : str
        A Modelica source.
    code : str
        ``text`` with its comments and strings blanked (same length), where the types are searched.
    """
    edits = []
    for head in _HEAD.finditer(code):
        depth, end = 1, head.end()
        while depth and end < len(code):
            depth += {"[": 1, "]": -1}.get(code[end], 0)
            end += 1
        if depth:
            return text  # unbalanced: let the parser report it
        sizes = re.sub(r"(^|,)\s*:\s*(?=,|$)", rf'\1"{_COLON}"', text[head.end():end - 1].replace("\n", " "))
        marker = f"({_MARK} = {{{sizes}}}" + "\n" * text.count("\n", head.end(), end)
        rest = re.match(r"\s*\(\s*(\)?)", code[end:])
        if rest is None:
            edits.append((head.end() - 1, end, marker + ")"))
        else:
            edits.append((head.end() - 1, end + rest.end(), marker + (")" if rest.group(1) else ", ")))
    for start, stop, new in reversed(edits):
        text = text[:start] + new + text[stop:]
    return text


@dataclasses.dataclass(frozen=True)
class _ShortType:
    """What a short type definition (``type T = B[d](m)``), with its bases, gives a component."""

    dims: tuple[ir.Expr, ...]
    """Its sizes, its own first; empty for a scalar type."""
    moved: dict[str, ir.Modification]
    """The array-valued modifiers, which the components take over."""
    scalar: dict[str, ir.Modification]
    """The others (a scalar broadcasts to every element)."""
    element: str | None
    """The predefined type at the end of the chain when the whole chain can be written on the
    component (no modifier reads a name): the component is then declared of it, so the passes
    that know the shapes of predefined arrays only (:mod:`fmus.arrays`) know its shape."""
    causality: ir.Causality
    replaceable: bool


_PREDEFINED = _ShortType((), {}, {}, None, "none", False)


def _is_array_value(value: ir.Expr | None) -> bool:
    return isinstance(value, ir.Array | ir.Matrix) or isinstance(value, ir.Call) and value.name in _ARRAY_CALLS


def _reads_names(entries: dict[str, ir.Modification]) -> bool:
    return any(isinstance(n, ir.Ref) for m in entries.values() if m.value is not None for n in subexpressions(m.value))


def _size(dim: ir.Expr) -> ir.Expr:
    return ir.Colon() if isinstance(dim, ir.StringLiteral) and dim.value == _COLON else dim


def _repeated(entries: dict[str, ir.Modification], dims: tuple[ir.Expr, ...], why: str) -> dict[str, ir.Modification]:
    """``entries`` with each value repeated over ``dims`` (Integer literals), as each element's share."""
    if not entries or not dims:
        return entries
    if not all(isinstance(d, ir.IntLiteral) for d in dims):
        raise _Refusal(f"{why}: the array-valued modifiers ({', '.join(entries)}) of its type are repeated over its "
                       f"own size, which must then be Integer literals")
    repeated = {}
    for name, mod in entries.items():
        value = mod.value
        for dim in reversed(dims):
            value = ir.Array((value,) * dim.value)
        repeated[name] = dataclasses.replace(mod, value=value)
    return repeated


class _Refusal(Exception):
    """Why a component of an array type cannot be restated (raised with the component's line)."""


class _Expander:
    """Finds the array types of one program and restates the components declared of them."""

    def __init__(self, program: ir.Program) -> None:
        self.program = program
        self.types: dict[int, _ShortType | _Refusal | None] = {}

    def array_type(self, found: Found) -> _ShortType | None:
        """What ``found`` gives a component, or None if it is no array type (see :meth:`short_type`)."""
        kind = self.short_type(found)
        return kind if kind is not None and kind.dims else None

    def short_type(self, found: Found) -> _ShortType | None:
        """What the short type ``found`` gives a component, or None if it is no short type.

        Raises ``_Refusal`` (each time it is asked) for an array type that cannot be restated.
        """
        key = id(found.cls)
        if key not in self.types:
            self.types[key] = None  # a type extending itself is the front end's to refuse
            try:
                self.types[key] = self._read(found)
            except _Refusal as exc:
                self.types[key] = exc
        if isinstance(self.types[key], _Refusal):
            raise self.types[key]
        return self.types[key]

    def _read(self, found: Found) -> _ShortType | None:
        cls = found.cls
        if cls.restriction != "type" or len(cls.extends) != 1:
            return None
        base = cls.extends[0]
        entries = {n: m for n, m in base.modification.entries.items() if n != _MARK}
        own = tuple(_size(d) for d in base.modification.entries[_MARK].value.elements) \
            if _MARK in base.modification.entries else ()
        if base.type_name in _BUILTIN:
            inherited = dataclasses.replace(_PREDEFINED, element=base.type_name)
        else:
            parent = self._resolved(Scope(self.program, found.chain[1:]), base.type_name)
            inherited = (self.short_type(parent) if parent is not None else None) or _PREDEFINED
        arrays = {n: m for n, m in entries.items() if _is_array_value(m.value)}
        scalar = {n: m for n, m in entries.items() if n not in arrays}
        moved = _repeated(inherited.moved, own, f"type {cls.name!r}") | arrays
        if (own or inherited.dims) and _reads_names(moved):
            raise _Refusal(f"an array-valued modifier ({', '.join(moved)}) of the array type {cls.name!r} reads a "
                           f"name: not supported (write it on the component)")
        return _ShortType(own + inherited.dims, moved, inherited.scalar | scalar,
                          None if _reads_names(scalar) else inherited.element,
                          cls.causality if cls.causality != "none" else inherited.causality,
                          cls.replaceable or inherited.replaceable)

    def _resolved(self, scope: Scope, name: str) -> Found | None:
        try:
            found = scope.resolve(name)
        except (FlattenError, RecursionError):
            return None
        return found if isinstance(found, Found) else None

    def component(self, component: ir.Component, chain: tuple[ir.Class, ...]) -> ir.Component:
        """``component`` with its type's dimensions after its own, and the type's array-valued modifiers
        (all its modifiers, and declared of the predefined type, where the chain can be written on it)."""
        found = self._resolved(Scope(self.program, chain), component.type_name)
        kind = self.array_type(found) if found is not None else None
        if kind is None:
            return component
        what = f"{component.name!r} of the array type {component.type_name!r}"
        if kind.replaceable:
            raise _Refusal(f"{what}: a replaceable array type is not supported")
        dims = tuple(self._sized(d, found, chain, what) for d in kind.dims)
        entries = _repeated(kind.moved, component.dimensions, what) | component.modification.entries
        new = dataclasses.replace(component, dimensions=component.dimensions + dims,
                                  modification=dataclasses.replace(component.modification, entries=entries))
        if kind.element is None:
            return new
        return dataclasses.replace(new, type_name=kind.element, causality=(
            component.causality if component.causality != "none" else kind.causality),
            modification=dataclasses.replace(new.modification, entries=kind.scalar | entries))

    def _sized(self, dim: ir.Expr, found: Found, chain: tuple[ir.Class, ...], what: str) -> ir.Expr:
        """A size of the type as the component can read it: a name of the type's scope as its value."""
        if isinstance(dim, ir.IntLiteral | ir.Colon):
            return dim
        if isinstance(dim, ir.Ref):
            named = self._resolved(Scope(self.program, found.chain[1:]), ".".join(dim.parts))
            if named is not None and named.cls.literals:  # an enumeration: its number of literals
                return ir.IntLiteral(len(named.cls.literals))
            holder = self._resolved(Scope(self.program, found.chain[1:]), ".".join(dim.parts[:-1])) \
                if len(dim.parts) > 1 else next((Found(c, found.chain[k:]) for k, c in enumerate(found.chain[1:], 1)
                                                 if any(m.name == dim.parts[0] for m in c.components)), None)
            value = integer_constants(holder.cls, False).get(dim.parts[-1]) if holder is not None else None
            if value is not None:
                return ir.IntLiteral(value)
        if len(found.chain) > 1 and any(c is found.chain[1] for c in chain):
            return dim  # the type is declared in the component's own scope: the names read the same
        raise _Refusal(f"{what}: a size of an array type that is neither an Integer literal nor an Integer constant "
                       f"is not supported outside the class declaring the type")

    def reachable(self, model: str) -> set[int]:
        """The ``id()`` of the classes ``model`` uses: its own, its components' and bases', the functions
        it calls and the classes it redeclares, transitively."""
        todo, seen = [self._resolved(Scope(self.program), model)], set()
        while todo:
            found = todo.pop()
            if found is None or id(found.cls) in seen:
                continue
            seen.add(id(found.cls))
            names: list[str] = []

            def visit(node: object) -> None:
                if isinstance(node, ir.Component | ir.Extends):
                    names.append(node.type_name)
                elif isinstance(node, ir.Call):
                    names.append(node.name)
                elif isinstance(node, ir.Modification) and node.redeclare is not None:
                    map_tree((node.redeclare.extends if isinstance(node.redeclare, ir.Class) else node.redeclare), visit)
            for part in ("extends", "components", "redeclarations", "equations", "initial_equations", "algorithms",
                         "initial_algorithms"):
                map_tree(getattr(found.cls, part), visit)
            scope = Scope(self.program, found.chain)
            todo += [self._resolved(scope, name) for name in names]
        return seen

    def restate(self, cls: ir.Class, chain: tuple[ir.Class, ...], used: set[int]) -> ir.Class:
        """``cls`` with its components and nested classes restated, and made scalar if it is an array type.

        A component that cannot be restated is refused if ``used`` holds its class, else left as it is.
        """
        def component(c: ir.Component) -> ir.Component:
            try:
                return self.component(c, chain)
            except _Refusal as exc:
                if id(cls) not in used:
                    return c
                file, line = (c.span.file, c.span.line) if c.span is not None else ("<no source>", 0)
                raise ModelError(str(exc), file, line) from None
        new = dataclasses.replace(cls, components=tuple(component(c) for c in cls.components),
                                  redeclarations=tuple(component(c) for c in cls.redeclarations),
                                  classes=tuple(self.restate(c, (c, *chain), used) for c in cls.classes))
        kind = self.types.get(id(cls))
        if kind is None or isinstance(kind, _ShortType) and not kind.dims:
            return new
        base = cls.extends[0]
        kept = {n: m for n, m in base.modification.entries.items() if n != _MARK and not _is_array_value(m.value)}
        return dataclasses.replace(new, extends=(dataclasses.replace(
            base, modification=dataclasses.replace(base.modification, entries=kept)),))


def expand_array_types(program: ir.Program, model: str) -> ir.Program:
    """The program with components of array types declared as arrays of scalar types (see above).

    Parameters
    ----------
    program : modelica.ir.Program
        Parsed by :func:`fmus.source.load` (array types marked by :func:`mark_array_types`).
    model : str
        The model being built: only the classes it uses are refused what cannot be restated.

    Raises
    ------
    ModelError
        At a component whose array type cannot be restated.
    """
    expander = _Expander(program)
    # every type first, so each is made scalar wherever it is declared, used or not
    pending = [(c, (c,)) for c in program.classes]
    while pending:
        cls, chain = pending.pop()
        pending += [(c, (c, *chain)) for c in cls.classes]
        if cls.restriction == "type":
            try:
                expander.short_type(Found(cls, chain))
            except _Refusal:
                pass  # refused where a component uses it; the type is still made scalar
    if not any(isinstance(kind, _Refusal) or kind is not None and kind.dims for kind in expander.types.values()):
        return program
    used = expander.reachable(model)
    return ir.Program(tuple(expander.restate(c, (c,), used) for c in program.classes))
