"""Elements of an array of components addressed one by one: ``connect(a, r[1].p)``, ``y = rs[2].x``.

The parser takes a subscript only on the last name of a reference, so :mod:`fmus.source`
quotes ``r[k]`` in ``r[k].p`` into the name ``'r[k]'``. Here, in the class that declares
the array ``r`` (of known size), every ``for``-equation that uses such a name is unrolled,
each quoted name becomes the element ``r[2]``, and the array is declared as its elements,
``r[1]``, ``r[2]``, ... (the front end's own names for them), each with its share of the
array's modifiers. The flat model is then the one the front end would give for the array.
A member of the whole array, ``g.y`` (which the front end does not know), is the array of
the elements' members ``{g[1].y, g[2].y, g[3].y}``; ``connect(g.y, h.u)`` is one ``connect``
per element.

An equation of two whole arrays of one size, ``qs = rs``, is one equation per element
(``qs[1] = rs[1]``, record equations where they hold records). Refused at the equation: an
index that is not known when the model is compiled, an index out of range, and a class that
also uses the array otherwise as a whole (``size(rs, 1)``).
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable
from itertools import product

from modelica.ir import nodes as ir
from modelica.ir.evaluate import EvaluationError, evaluate
from modelica.ir.flatten import element
from modelica.lang import ModelicaSyntaxError, parse_expression, unparse_expr

from fmus.arrays import integer, integer_constants, literal
from fmus.rewrite import map_tree
from fmus.source import split_commas

__all__ = ["ElementError", "address_elements"]

_QUOTED = re.compile(r"^'(\w+)\[(.*)\]'$")


def _parts(node: object):
    """Every reference (``Ref`` and connect endpoint) in a node, depth first."""
    if isinstance(node, ir.Ref):
        yield node
    elif isinstance(node, tuple):
        for n in node:
            yield from _parts(n)
    elif dataclasses.is_dataclass(node) and not isinstance(node, type | ir.Span | ir.Class):
        for f in dataclasses.fields(node):
            yield from _parts(getattr(node, f.name))


def _rebuild(node: object, ref: Callable[[ir.Ref], ir.Expr]) -> object:
    """``node`` with every ``Ref`` replaced by ``ref(Ref)``."""
    if isinstance(node, ir.Ref):
        return ref(node)
    if isinstance(node, tuple):
        return tuple(_rebuild(n, ref) for n in node)
    if isinstance(node, ir.Modification):
        return dataclasses.replace(node, value=_rebuild(node.value, ref),
                                   entries={k: _rebuild(v, ref) for k, v in node.entries.items()})
    if dataclasses.is_dataclass(node) and not isinstance(node, type | ir.Span | ir.Class):
        return dataclasses.replace(node, **{f.name: _rebuild(getattr(node, f.name), ref)
                                            for f in dataclasses.fields(node)})
    return node


def _quote_subscripts(node: object, arrays: set[str]) -> object:
    """``r[2]`` (a subscripted reference to an element) as the quoted name ``'r[2]'``, like ``r[2].p``."""
    if isinstance(node, ir.Subscript) and node.base.parts[0] in arrays and len(node.base.parts) == 1:
        return ir.Ref((f"'{node.base.parts[0]}[{', '.join(unparse_expr(i) for i in node.indices)}]'",))
    if isinstance(node, tuple):
        return tuple(_quote_subscripts(n, arrays) for n in node)
    if dataclasses.is_dataclass(node) and not isinstance(node, type | ir.Span | ir.Class | ir.Ref):
        return dataclasses.replace(node, **{f.name: _quote_subscripts(getattr(node, f.name), arrays)
                                            for f in dataclasses.fields(node)})
    return node


def _whole_members(equations: tuple[ir.Equation, ...], arrays: dict[str, tuple[int, ...]]) -> tuple[ir.Equation, ...]:
    """``g.y`` (a member of every element of the array ``g``) as ``{'g[1]'.y, 'g[2]'.y}``, outside ``connect``s.

    A subscript on the member stays on each element's member: ``g.x[2]`` is ``{'g[1]'.x[2], 'g[2]'.x[2]}``.
    """
    def spread(ref: ir.Ref, wrap) -> ir.Expr:
        name, rest = ref.parts[0], ref.parts[1:]
        return literal(arrays[name], lambda index: wrap(dataclasses.replace(
            ref, parts=(f"'{name}[{','.join(map(str, index))}]'", *rest))))

    def visit(node: object) -> object | None:
        match node:
            case ir.Connect():
                return node
            case ir.Subscript(base=ir.Ref(parts=(name, _, *_)) as ref) if name in arrays:
                return spread(ref, lambda element: dataclasses.replace(node, base=element))
            case ir.Ref(parts=(name, _, *_)) if name in arrays:
                return spread(node, lambda element: element)
        return None

    return map_tree(equations, visit)


def _element_equations(equations: tuple[ir.Equation, ...], arrays: dict[str, tuple[int, ...]],
                       used: set[str]) -> tuple[tuple[ir.Equation, ...], set[str]]:
    """``qs = rs`` of two whole arrays of one size, one of them addressed element by element, as one equation
    per element (``'qs[1]' = 'rs[1]'``, a record equation where they hold records); and the arrays paired so."""
    out, paired = [], set()
    for eq in equations:
        match eq:
            case ir.Equal(lhs=ir.Ref(parts=(a,)), rhs=ir.Ref(parts=(b,))) \
                    if {a, b} & used and a in arrays and arrays[a] == arrays.get(b):
                out += [ir.Equal(ir.Ref((f"'{a}[{','.join(map(str, k))}]'",)), ir.Ref((f"'{b}[{','.join(map(str, k))}]'",)),
                                 eq.span) for k in product(*(range(1, n + 1) for n in arrays[a]))]
                paired |= {a, b}
            case _:
                out.append(eq)
    return tuple(out), paired


def _connect_elements(equations: tuple[ir.Equation, ...], arrays: dict[str, tuple[int, ...]],
                      members: set[str]) -> tuple[ir.Equation, ...]:
    """``connect(g.y, h.u)`` of members of whole arrays (or an array connector) as one connect per element.

    An endpoint that is neither stays, and the array is then refused as used as a whole.
    """
    def ends(end: ir.Ref | ir.Subscript) -> dict[tuple[int, ...], ir.Ref | ir.Subscript] | None:
        match end:
            case ir.Ref(parts=(name, _, *rest)) if name in members:
                return {i: dataclasses.replace(end, parts=(f"'{name}[{','.join(map(str, i))}]'", end.parts[1], *rest))
                        for i in product(*(range(1, n + 1) for n in arrays[name]))}
            case ir.Ref(parts=(name,)) if name in arrays:
                return {i: ir.Subscript(end, tuple(ir.IntLiteral(k) for k in i))
                        for i in product(*(range(1, n + 1) for n in arrays[name]))}
        return None

    out: list[ir.Equation] = []
    for eq in equations:
        match eq:
            case ir.Connect(a=a, b=b) if ends(a) is not None and ends(b) is not None and set(ends(a)) == set(ends(b)):
                out.extend(dataclasses.replace(eq, a=end, b=ends(b)[i]) for i, end in ends(a).items())
            case ir.ForEquation(body=body):
                out.append(dataclasses.replace(eq, body=_connect_elements(body, arrays, members)))
            case _:
                out.append(eq)
    return tuple(out)


def _quoted(node: object, arrays: dict[str, tuple[int, ...]]) -> bool:
    return any((m := _QUOTED.match(p)) and m.group(1) in arrays for r in _parts(node) for p in r.parts)


class _Addresser:
    def __init__(self, arrays: dict[str, tuple[int, ...]], ints: dict[str, int]) -> None:
        self.arrays, self.ints = arrays, ints

    def name(self, part: str, values: dict[str, int], span: ir.Span | None) -> str:
        """``'r[k + 1]'`` → ``r[3]`` for k = 2."""
        match = _QUOTED.match(part)
        if match is None or match.group(1) not in self.arrays:
            return part
        array, text = match.group(1), match.group(2)
        try:
            indices = [evaluate(parse_expression(i), {**self.ints, **values}) for i in split_commas(text)]
        except (ModelicaSyntaxError, EvaluationError, ArithmeticError, TypeError):
            raise _error(f"the subscript [{text}] of {array!r} must be known when the model is compiled", span,
                         array) from None
        shape = self.arrays[array]
        if len(indices) != len(shape) or not all(float(i).is_integer() and 1 <= i <= n for i, n in zip(indices, shape)):
            raise _error(f"{array}[{text}] is outside {array}, which has size {list(shape)}", span, array)
        return element(array, [int(i) for i in indices])

    def equations(self, equations: tuple[ir.Equation, ...], values: dict[str, int]) -> tuple[ir.Equation, ...]:
        out: list[ir.Equation] = []
        for eq in equations:
            span = getattr(eq, "span", None)
            if isinstance(eq, ir.ForEquation) and _quoted(eq.body, self.arrays):
                over = eq.over
                start, stop = integer(over.start, self.ints), integer(over.stop, self.ints)
                step = 1 if over.step is None else integer(over.step, self.ints)
                if not isinstance(over, ir.Range) or None in (start, stop, step) or not step:
                    raise _error(f"the range of 'for {eq.index}' must be known when the model is compiled", span,
                                 "for")
                for value in range(start, stop + (1 if step > 0 else -1), step):
                    body = _rebuild(eq.body, lambda r, v=value: ir.IntLiteral(v) if r.parts == (eq.index,) else r)
                    out.extend(self.equations(body, {**values, eq.index: value}))
            else:
                out.append(_rebuild(eq, lambda r: dataclasses.replace(
                    r, parts=tuple(self.name(p, values, span) for p in r.parts))))
        return tuple(out)


class ElementError(ValueError):
    """An element reference that cannot be resolved; ``word`` locates it where no span does."""

    def __init__(self, message: str, span: ir.Span | None, word: str) -> None:
        super().__init__(message)
        self.span, self.word = span, word


def _error(message: str, span: ir.Span | None, word: str) -> ElementError:
    return ElementError(message, span, word)


def _pick(mod: ir.Modification, index: tuple[int, ...]) -> ir.Modification:
    """The share of one element in an array's modification: array values indexed, scalars kept."""
    value = mod.value
    for k in index:
        if isinstance(value, ir.Array) and k <= len(value.elements):
            value = value.elements[k - 1]
    return dataclasses.replace(mod, value=value, entries={n: _pick(e, index) for n, e in mod.entries.items()})


def _class(cls: ir.Class, root: bool) -> ir.Class:
    ints = integer_constants(cls, root)
    arrays = {}
    for c in cls.components:
        dims = [integer(d, ints) for d in c.dimensions]
        if c.dimensions and all(d is not None and d > 0 for d in dims):
            arrays[c.name] = tuple(dims)
    used = {m.group(1) for r in _parts(cls.equations) for p in r.parts if (m := _QUOTED.match(p))} & set(arrays)
    members = {r.parts[0] for r in _parts(cls.equations) if len(r.parts) > 1} & set(arrays)
    used |= members
    if not used:
        return cls
    equations, paired = _element_equations(cls.equations, arrays, used)
    used |= paired
    equations = _connect_elements(_quote_subscripts(equations, used), arrays, members)
    cls = dataclasses.replace(cls, equations=_whole_members(equations, {k: arrays[k] for k in members}))
    whole = [eq for eq in cls.equations for r in _parts(eq) if r.parts[0] in used]
    if whole:
        name = sorted(used)[0]
        raise _error(f"the array {name!r} is used as a whole where its elements are addressed one by one: only "
                     f"a member of all its elements ({name}.y) is, or connect() of such members with arrays of the "
                     f"same size", getattr(whole[0], "span", None), name)
    components = []
    for c in cls.components:
        if c.name not in used:
            components.append(c)
            continue
        for index in product(*(range(1, n + 1) for n in arrays[c.name])):
            components.append(dataclasses.replace(c, name=element(c.name, index), dimensions=(),
                                                  modification=_pick(c.modification, index)))
    equations = _Addresser({k: arrays[k] for k in used}, ints).equations(cls.equations, {})
    return dataclasses.replace(cls, components=tuple(components), equations=equations)


def address_elements(program: ir.Program, model: str) -> ir.Program:
    """The program with arrays of components addressed element by element declared as their elements.

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed sources.
    model : str
        The model being built: only there do parameter values fix sizes.

    Raises
    ------
    ElementError
        In the model built: an index not known at compile time or out of range, or an array
        used both as a whole and element by element.
    """
    def visit(cls: ir.Class, path: str) -> ir.Class:
        cls = dataclasses.replace(cls, classes=tuple(visit(c, f"{path}.{c.name}") for c in cls.classes))
        if cls.restriction in ("function", "package"):
            return cls
        try:
            return _class(cls, path == model)
        except ElementError:
            if path == model:
                raise
            return cls  # a class the model may not use: the front end refuses it if it is used

    return ir.Program(tuple(visit(c, c.name) for c in program.classes))
