"""Array built-ins and concatenation, restated element by element before the front end flattens.

``modelica`` 0.0.205 scalarises array equations itself, but knows neither ``cross``,
``identity``, ``outerProduct``, ``skew``, ``symmetric``, ``diagonal``, ``cat``, ``ndims``,
``scalar``, ``vector``, ``matrix`` nor concatenation ``[a, b; c, d]``; where it meets them it repeats the call per element
(silently wrong) or reports mismatched shapes. An expression holding one of them is
rewritten here as a nested array literal ``{{e11, e12}, {e21, e22}}`` whose entries are
scalar expressions of subscripted references (``a[2] * b[3] - a[3] * b[2]``), which the
front end flattens like any array equation (and the self-check then verifies). Whole-array
modifiers are in :mod:`fmus.modifiers`.

Shapes come from the declarations of the class the expression is in. A dimension is known
when it is an Integer literal, or, in the model being built (which nobody can modify), a
parameter or constant with a literal value; anything else (a component of another class, a
function call, an inherited member) leaves the expression to the front end, as before. A
shape that cannot fit (``cross`` of 2-vectors, ``cat`` of mismatched blocks) is refused here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from itertools import product

from modelica.ir import nodes as ir

from fmus.errors import ModelError

__all__ = ["expand_arrays", "integer", "integer_constants", "literal", "shape_of"]

Shape = tuple[int, ...]

# Calls the front end does not restate; an expression containing one is expanded here.
_ARRAY_CALLS = frozenset({"cross", "transpose", "identity", "diagonal", "outerProduct", "skew", "symmetric", "cat",
                          "ndims", "linspace", "fill", "zeros", "ones", "scalar", "vector", "matrix"})
# Element-wise scalar functions: the shape of their argument(s) passes through.
_ELEMENTWISE = frozenset({"sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log",
                          "log10", "sqrt", "abs", "sign", "der", "pre", "noEvent", "floor", "ceil", "atan2"})
_PLAIN = {".*": "*", "./": "/", ".^": "^", ".+": "+", ".-": "-"}


class _SizeError(ValueError):
    """Shapes that cannot fit; the caller adds where."""


def integer(node: ir.Expr, ints: Mapping[str, int]) -> int | None:
    """The value of an Integer expression of literals and ``ints``, None if it reads anything else.

    Parameters
    ----------
    node : modelica.ir expression
    ints : mapping of name to int
        Known Integer values (see :func:`integer_constants`).
    """
    match node:
        case ir.IntLiteral(value=v):
            return int(v)
        case ir.Ref(parts=(name,)) if name in ints:
            return ints[name]
        case ir.Unary(op="-", operand=x):
            v = integer(x, ints)
            return None if v is None else -v
        case ir.Binary(op="+" | "-" | "*" as op, lhs=a, rhs=b):
            x, y = integer(a, ints), integer(b, ints)
            if x is None or y is None:
                return None
            return x + y if op == "+" else x - y if op == "-" else x * y
    return None


@dataclasses.dataclass
class _Scope:
    """Shapes of the class's array and scalar variables, and values of its Integer constants."""

    shapes: dict[str, Shape]
    ints: dict[str, int]

    def inner(self, index: str) -> _Scope:
        """The scope inside a ``for`` over ``index`` (an Integer whose value is not known here)."""
        return _Scope({**self.shapes, index: ()}, {k: v for k, v in self.ints.items() if k != index})


def integer_constants(cls: ir.Class, root: bool) -> dict[str, int]:
    """Integer constants of ``cls`` with literal values, and its Integer parameters if it is the model built.

    Parameters
    ----------
    cls : modelica.ir.Class
    root : bool
        Whether ``cls`` is the model being built (nobody can modify its parameters).
    """
    ints: dict[str, int] = {}
    for c in cls.components:
        if c.type_name == "Integer" and not c.dimensions and (root or c.variability == "constant") \
                and c.variability in ("parameter", "constant"):
            value = integer(c.modification.value, ints) if c.modification.value is not None else None
            if value is not None:
                ints[c.name] = value
    return ints


def _scope(cls: ir.Class, root: bool) -> _Scope:
    ints = integer_constants(cls, root)
    shapes: dict[str, Shape] = {}
    for c in cls.components:
        if c.type_name not in ("Real", "Integer", "Boolean"):
            continue
        dims = [integer(d, ints) for d in c.dimensions]
        if all(d is not None and d >= 0 for d in dims):
            shapes[c.name] = tuple(dims)
    return _Scope(shapes, ints)


def shape_of(node: ir.Expr, cls: ir.Class, root: bool) -> Shape | None:
    """The shape of ``node`` written in ``cls``, None when this pass cannot tell or it does not fit.

    Parameters
    ----------
    node : modelica.ir expression
    cls : modelica.ir.Class
        The class the expression is written in (its declarations give the shapes of names).
    root : bool
        Whether ``cls`` is the model being built (see :func:`integer_constants`).
    """
    try:
        return _Expander(_scope(cls, root), False).shape(node)
    except (_Unknown, _SizeError):
        return None


def _broadcast(a: Shape, b: Shape, op: str) -> Shape:
    if a == b or not b:
        return a
    if not a:
        return b
    if op == "=":
        raise _SizeError(f"the two sides of the equation have sizes {list(a)} and {list(b)}, which do not match")
    raise _SizeError(f"array sizes {list(a)} and {list(b)} do not match for '{op}'")


def _product_shape(a: Shape, b: Shape) -> Shape:
    if not a or not b:
        return a or b
    if len(a) > 2 or len(b) > 2 or a[-1] != b[0]:
        raise _SizeError(f"array sizes {list(a)} and {list(b)} do not match for a product (the last size of "
                         f"the left must equal the first of the right)")
    return (*a[:-1], *b[1:])


def _block(shape: Shape) -> Shape:
    """The shape an entry of ``[...]`` takes: promoted to a matrix (a vector is a column)."""
    if len(shape) > 2:
        raise _SizeError(f"an array of {len(shape)} dimensions cannot be an entry of a matrix constructor [...]")
    return (*shape, 1, 1)[:2]


def _cat_shape(dim: int, shapes: list[Shape]) -> Shape:
    first = shapes[0]
    if not 1 <= dim <= len(first):
        raise _SizeError(f"cat({dim}, ...) of arrays with {len(first)} dimension(s)")
    for s in shapes[1:]:
        if len(s) != len(first) or any(x != y for k, (x, y) in enumerate(zip(s, first), 1) if k != dim):
            raise _SizeError(f"array sizes {list(first)} and {list(s)} do not match for concatenation along "
                             f"dimension {dim}")
    return (*first[:dim - 1], sum(s[dim - 1] for s in shapes), *first[dim:])


class _Expander:
    """Shapes and elements of the expressions of one class."""

    def __init__(self, scope: _Scope, strict: bool) -> None:
        self.scope = scope
        self.strict = strict

    def count(self, node: ir.Expr) -> int:
        value = integer(node, self.scope.ints)
        if value is None:
            raise _Unknown
        return value

    def shape(self, node: ir.Expr) -> Shape:  # noqa: C901 -- one arm per node
        """The shape of ``node``; raises _Unknown when it depends on what this pass does not know."""
        match node:
            case ir.RealLiteral() | ir.IntLiteral() | ir.BoolLiteral():
                return ()
            case ir.Ref(parts=("time",)):
                return ()
            case ir.Ref(parts=(name,)) if name in self.scope.shapes:
                return self.scope.shapes[name]
            case ir.Subscript(base=ir.Ref(parts=(name,)), indices=indices) if name in self.scope.shapes:
                declared = self.scope.shapes[name]
                if len(indices) > len(declared):
                    raise _SizeError(f"{len(indices)} subscripts for the {len(declared)}-dimensional {name!r}")
                kept = [len(self._positions(i, size)) for i, size in zip(indices, declared)
                        if not self._scalar_index(i)]
                return (*kept, *declared[len(indices):])
            case ir.Array(elements=elements) if elements:
                shapes = [self.shape(e) for e in elements]
                if any(s != shapes[0] for s in shapes):
                    raise _SizeError(f"the elements of an array constructor have different sizes "
                                     f"{sorted({str(list(s)) for s in shapes})}")
                return (len(elements), *shapes[0])
            case ir.Matrix(rows=rows):
                return self._matrix(rows)[0]
            case ir.Unary(operand=x):
                return self.shape(x)
            case ir.Binary(op="*", lhs=a, rhs=b):
                return _product_shape(self.shape(a), self.shape(b))
            case ir.Binary(op="/" | "^", lhs=a, rhs=b):
                if self.shape(b):
                    raise _Unknown
                if node.op == "^" and self.shape(a):
                    raise _Unknown  # matrix power
                return self.shape(a)
            case ir.Binary(op="+" | "-" | ".*" | "./" | ".^" | ".+" | ".-" as op, lhs=a, rhs=b):
                return _broadcast(self.shape(a), self.shape(b), op)
            case ir.Binary(lhs=a, rhs=b):  # relations, and, or
                if self.shape(a) or self.shape(b):
                    raise _Unknown
                return ()
            case ir.IfExpr(condition=c, then=a, otherwise=b):
                if self.shape(c):
                    raise _Unknown
                return _broadcast(self.shape(a), self.shape(b), "if")
            case ir.Call(named=()) as call:
                return self._call_shape(call)
        raise _Unknown

    def _call_shape(self, call: ir.Call) -> Shape:  # noqa: C901 -- one arm per built-in
        name, args = call.name, call.args
        shapes = [self.shape(a) for a in args] if name not in ("fill", "zeros", "ones", "identity", "linspace",
                                                                "cat") else []
        match name, len(args):
            case ("cross", 2):
                if shapes[0] != (3,) or shapes[1] != (3,):
                    raise _SizeError(f"cross() needs two 3-vectors, not arrays of sizes {list(shapes[0])} and "
                                     f"{list(shapes[1])}")
                return (3,)
            case ("transpose", 1):
                if len(shapes[0]) < 2:
                    raise _SizeError(f"transpose() needs a matrix, not an array of size {list(shapes[0])}")
                return (shapes[0][1], shapes[0][0], *shapes[0][2:])
            case ("identity", 1):
                n = self.count(args[0])
                return (n, n)
            case ("diagonal", 1):
                if len(shapes[0]) != 1:
                    raise _SizeError(f"diagonal() needs a vector, not an array of size {list(shapes[0])}")
                return (shapes[0][0], shapes[0][0])
            case ("outerProduct", 2):
                if len(shapes[0]) != 1 or len(shapes[1]) != 1:
                    raise _SizeError("outerProduct() needs two vectors")
                return (shapes[0][0], shapes[1][0])
            case ("skew", 1):
                if shapes[0] != (3,):
                    raise _SizeError(f"skew() needs a 3-vector, not an array of size {list(shapes[0])}")
                return (3, 3)
            case ("symmetric", 1):
                if len(shapes[0]) != 2 or shapes[0][0] != shapes[0][1]:
                    raise _SizeError(f"symmetric() needs a square matrix, not an array of size {list(shapes[0])}")
                return shapes[0]
            case ("scalar", 1):
                if any(n != 1 for n in shapes[0]):
                    raise _SizeError(f"scalar() needs an array of size 1 in every dimension, not {list(shapes[0])}")
                return ()
            case ("vector", 1):
                if sum(n != 1 for n in shapes[0]) > 1:
                    raise _SizeError(f"vector() needs an array with at most one dimension of size other than 1, not "
                                     f"{list(shapes[0])}")
                return (max((*shapes[0], 1)) if 0 not in shapes[0] else 0,)
            case ("matrix", 1):
                if any(n != 1 for n in shapes[0][2:]):
                    raise _SizeError(f"matrix() needs an array of size 1 beyond its second dimension, not "
                                     f"{list(shapes[0])}")
                return (*shapes[0], 1, 1)[:2]
            case ("cat", n) if n >= 2:
                return _cat_shape(self.count(args[0]), [self.shape(a) for a in args[1:]])
            case ("ndims" | "size" | "sum" | "product" | "min" | "max", 1) if shapes[0] or name == "ndims":
                return () if name != "size" else (len(shapes[0]),)
            case ("size", 2):
                return ()
            case ("linspace", 3):
                if self.shape(args[0]) or self.shape(args[1]):
                    raise _SizeError("linspace() needs scalar end points")
                return (self.count(args[2]),)
            case ("fill", n) if n >= 2:
                return (*(self.count(a) for a in args[1:]), *self.shape(args[0]))
            case ("zeros" | "ones", n) if n >= 1:
                return tuple(self.count(a) for a in args)
            case (_, _) if name in _ELEMENTWISE and args:
                out: Shape = ()
                for s in shapes:
                    out = _broadcast(out, s, name)
                return out
        raise _Unknown

    @staticmethod
    def _scalar_index(index: ir.Expr) -> bool:
        return not isinstance(index, ir.Colon | ir.Range | ir.Array)

    def _positions(self, index: ir.Expr, size: int) -> list[ir.Expr]:
        """The subscripts a ``:``, range or index vector selects in a dimension of ``size``."""
        match index:
            case ir.Colon():
                return [ir.IntLiteral(k) for k in range(1, size + 1)]
            case ir.Range(start=a, stop=b, step=s):
                first, last, step = self.count(a), self.count(b), 1 if s is None else self.count(s)
                if not step:
                    raise _Unknown
                return [ir.IntLiteral(k) for k in range(first, last + (1 if step > 0 else -1), step)]
            case ir.Array(elements=elements):
                return list(elements)
        raise _Unknown

    def _matrix(self, rows: tuple[tuple[ir.Expr, ...], ...]) -> tuple[Shape, list[list[tuple[ir.Expr, Shape]]]]:
        """Shape of ``[a, b; c, d]`` and its blocks (each entry with its promoted shape)."""
        blocks = [[(e, _block(self.shape(e))) for e in row] for row in rows]
        widths = []
        for row in blocks:
            heights = {s[0] for _, s in row}
            if len(heights) != 1:
                raise _SizeError(f"the entries of a row of [...] have different numbers of rows {sorted(heights)}")
            widths.append(sum(s[1] for _, s in row))
        if len(set(widths)) != 1:
            raise _SizeError(f"the rows of [...] have different numbers of columns {widths}")
        return (sum(row[0][1][0] for row in blocks), widths[0]), blocks

    def element(self, node: ir.Expr, index: tuple[int, ...]) -> ir.Expr:  # noqa: C901 -- one arm per node
        """The scalar expression at ``index`` (one-based) of ``node``, whose shape is known."""
        shape = self.shape(node)
        if not shape and not index and not self._needs(node):
            return node
        match node:
            case ir.Ref():
                return ir.Subscript(node, tuple(ir.IntLiteral(i) for i in index)) if index else node
            case ir.Subscript(base=base, indices=indices):
                declared = self.scope.shapes[base.parts[0]]
                rest, picked = list(index), []
                for i, size in zip(indices, declared):
                    picked.append(self.scalar(i) if self._scalar_index(i) else self._positions(i, size)[rest.pop(0) - 1])
                return ir.Subscript(base, (*picked, *(ir.IntLiteral(i) for i in rest)))
            case ir.Array(elements=elements):
                return self.element(elements[index[0] - 1], index[1:])
            case ir.Matrix(rows=rows):
                _, blocks = self._matrix(rows)
                i, j = index
                for row in blocks:
                    height = row[0][1][0]
                    if i > height:
                        i -= height
                        continue
                    for entry, (_, width) in row:
                        if j > width:
                            j -= width
                            continue
                        inner = self.shape(entry)
                        return self.element(entry, (i, j)[:len(inner)])
            case ir.Unary(op=op, operand=x):
                return ir.Unary(op, self.element(x, index))
            case ir.Binary(op="*", lhs=a, rhs=b) if self.shape(a) and self.shape(b):
                sa = self.shape(a)
                left, right = index[:len(sa) - 1], index[len(sa) - 1:]
                terms = [ir.Binary("*", self.element(a, (*left, k)), self.element(b, (k, *right)))
                         for k in range(1, sa[-1] + 1)]
                return _fold("+", terms)
            case ir.Binary(op=op, lhs=a, rhs=b):
                return ir.Binary(_PLAIN.get(op, op), self._part(a, index), self._part(b, index))
            case ir.IfExpr(condition=c, then=a, otherwise=b):
                return ir.IfExpr(self.scalar(c), self._part(a, index), self._part(b, index))
            case ir.Call():
                return self._call_element(node, index)
        raise AssertionError(f"no element of {type(node).__name__}")

    def _part(self, node: ir.Expr, index: tuple[int, ...]) -> ir.Expr:
        """An operand's element, a scalar operand broadcast."""
        return self.element(node, index) if self.shape(node) else self.scalar(node)

    def _call_element(self, call: ir.Call, index: tuple[int, ...]) -> ir.Expr:  # noqa: C901, PLR0911
        name, args = call.name, call.args
        el = self.element
        match name:
            case "cross":
                i = index[0]
                j, k = i % 3 + 1, (i + 1) % 3 + 1
                return ir.Binary("-", ir.Binary("*", el(args[0], (j,)), el(args[1], (k,))),
                                 ir.Binary("*", el(args[0], (k,)), el(args[1], (j,))))
            case "transpose":
                return el(args[0], (index[1], index[0], *index[2:]))
            case "identity":
                return ir.IntLiteral(int(index[0] == index[1]))
            case "diagonal":
                return el(args[0], index[:1]) if index[0] == index[1] else ir.IntLiteral(0)
            case "outerProduct":
                return ir.Binary("*", el(args[0], index[:1]), el(args[1], index[1:]))
            case "skew":
                i, j = index
                if i == j:
                    return ir.IntLiteral(0)
                k = 6 - i - j  # the third index; skew(x)[i, j] = -epsilon_ijk x[k]
                value = el(args[0], (k,))
                return value if (j - i) % 3 == 2 else ir.Unary("-", value)
            case "symmetric":
                i, j = index
                return el(args[0], (i, j) if i <= j else (j, i))
            case "cat":
                dim = self.count(args[0])
                k = index[dim - 1]
                for part in args[1:]:
                    size = self.shape(part)[dim - 1]
                    if k <= size:
                        return el(part, (*index[:dim - 1], k, *index[dim:]))
                    k -= size
            case "ndims":
                return ir.IntLiteral(len(self.shape(args[0])))
            case "scalar":
                return el(args[0], (1,) * len(self.shape(args[0])))
            case "vector":  # the one dimension that is not 1 takes the index
                inner = self.shape(args[0])
                wide = next((k for k, n in enumerate(inner) if n != 1), 0)
                return el(args[0], tuple(index[0] if k == wide else 1 for k in range(len(inner))))
            case "matrix":
                inner = self.shape(args[0])
                return el(args[0], (*index, *(1,) * len(inner))[:len(inner)])
            case "size" if len(args) == 2:
                return ir.IntLiteral(self.shape(args[0])[self.count(args[1]) - 1])
            case "size":
                return ir.IntLiteral(self.shape(args[0])[index[0] - 1])
            case "sum" | "product":
                terms = [el(args[0], i) for i in _indices(self.shape(args[0]))]
                return _fold("+" if name == "sum" else "*", terms)
            case "min" | "max" if len(args) == 1:
                terms = [el(args[0], i) for i in _indices(self.shape(args[0]))]
                out = terms[-1]
                for term in reversed(terms[:-1]):
                    out = ir.Call(name, (term, out))
                return out
            case "linspace":
                a, b, n = self.scalar(args[0]), self.scalar(args[1]), self.count(args[2])
                if n < 2:
                    raise _SizeError(f"linspace() needs at least 2 points, not {n}")
                step = ir.Binary("/", ir.Binary("*", ir.Binary("-", b, a), ir.IntLiteral(index[0] - 1)),
                                 ir.IntLiteral(n - 1))
                return ir.Binary("+", a, step)
            case "fill":
                return self._part(args[0], index[len(args) - 1:])
            case "zeros" | "ones":
                return ir.IntLiteral(int(name == "ones"))
        # element-wise: each argument's element, scalars broadcast
        return ir.Call(name, tuple(self._part(a, index) for a in args))

    def scalar(self, node: ir.Expr) -> ir.Expr:
        """``node`` (a scalar, or not known to this pass) with the array built-ins inside it expanded."""
        if not self._needs(node):
            return node
        try:
            if self.shape(node):
                return node  # an array where a scalar belongs: the front end reports it
            return self.element(node, ())
        except _Unknown:
            return self._constants(node)

    def expand(self, node: ir.Expr) -> ir.Expr:
        """``node`` as an array literal of scalar expressions, when it holds a built-in to expand.

        For a binding (which the front end reads element by element); an equation is split
        into one equation per element instead (:meth:`split`), because the front end does not
        qualify the names inside an array literal written in an equation.
        """
        if not self._needs(node):
            return node
        try:
            return literal(self.shape(node), lambda index: self.element(node, index))
        except _Unknown:
            return self._constants(node)
        except _SizeError:
            if self.strict:
                raise
            return node  # a class the model may not use: the front end refuses it if it is used

    def split(self, eq: ir.Equal) -> tuple[ir.Equal, ...]:
        """The equation as one scalar equation per element, when a side holds a built-in to expand."""
        try:
            shape = _broadcast(self.shape(eq.lhs), self.shape(eq.rhs), "=")
            if not (self._needs(eq.lhs) or self._needs(eq.rhs)):
                return (eq,)  # the front end flattens it; sizes are checked above, with the line
            return tuple(dataclasses.replace(eq, lhs=self._part(eq.lhs, index), rhs=self._part(eq.rhs, index))
                         for index in _indices(shape))
        except _Unknown:
            if not (self._needs(eq.lhs) or self._needs(eq.rhs)):
                return (eq,)
            return (dataclasses.replace(eq, lhs=self._constants(eq.lhs), rhs=self._constants(eq.rhs)),)
        except _SizeError:
            if self.strict:
                raise
            return (eq,)

    def _constants(self, node: ir.Expr) -> ir.Expr:
        """``node`` with its constant array sub-expressions (no names in them) written as literals."""
        if not self._needs(node):
            return node
        if not any(isinstance(n, ir.Ref) for n in _walk(node)):
            try:
                return literal(self.shape(node), lambda index: self.element(node, index))
            except (_Unknown, _SizeError):
                pass
        return _map_children(node, self._constants)

    def _needs(self, node: ir.Expr) -> bool:
        """Whether ``node`` holds what the front end cannot flatten in an equation.

        A built-in above, ``[...]``, a slice, or an array literal with names in it (which the
        front end does not qualify inside a component).
        """
        return any(isinstance(n, ir.Matrix) or (isinstance(n, ir.Call) and n.name in _ARRAY_CALLS)
                   or (isinstance(n, ir.Subscript) and not all(map(self._scalar_index, n.indices)))
                   or (isinstance(n, ir.Array) and any(isinstance(m, ir.Ref) for m in _walk(n)))
                   for n in _walk(node))


class _Unknown(Exception):
    """A shape this pass does not know: leave the expression to the front end."""


def _walk(node: object):
    yield node
    match node:
        case ir.Call(args=args, named=named):
            for a in (*args, *(v for _, v in named)):
                yield from _walk(a)
        case ir.Binary(lhs=a, rhs=b):
            yield from _walk(a)
            yield from _walk(b)
        case ir.Unary(operand=a):
            yield from _walk(a)
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            for part in (c, a, b):
                yield from _walk(part)
        case ir.Array(elements=items):
            for a in items:
                yield from _walk(a)
        case ir.Matrix(rows=rows):
            for row in rows:
                for a in row:
                    yield from _walk(a)
        case ir.Subscript(indices=indices):
            for a in indices:
                yield from _walk(a)


def _map_children(node: ir.Expr, fn: Callable[[ir.Expr], ir.Expr]) -> ir.Expr:
    match node:
        case ir.Call(args=args, named=named):
            return dataclasses.replace(node, args=tuple(fn(a) for a in args),
                                       named=tuple((k, fn(v)) for k, v in named))
        case ir.Binary(lhs=a, rhs=b):
            return dataclasses.replace(node, lhs=fn(a), rhs=fn(b))
        case ir.Unary(operand=a):
            return dataclasses.replace(node, operand=fn(a))
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            return ir.IfExpr(fn(c), fn(a), fn(b))
        case ir.Array(elements=items):
            return ir.Array(tuple(fn(a) for a in items))
        case ir.Matrix(rows=rows):
            return ir.Matrix(tuple(tuple(fn(a) for a in row) for row in rows))
    return node


def _indices(shape: Shape) -> list[tuple[int, ...]]:
    return list(product(*(range(1, n + 1) for n in shape)))


def _fold(op: str, terms: list[ir.Expr]) -> ir.Expr:
    out = terms[0]
    for term in terms[1:]:
        out = ir.Binary(op, out, term)
    return out


def literal(shape: Shape, entry: Callable[[tuple[int, ...]], ir.Expr], prefix: tuple[int, ...] = ()) -> ir.Expr:
    """The nested array literal of ``shape`` whose entry at each (one-based) index is ``entry(index)``."""
    if not shape:
        return entry(prefix)
    return ir.Array(tuple(literal(shape[1:], entry, (*prefix, k)) for k in range(1, shape[0] + 1)))


def _where(span: ir.Span | None) -> tuple[str, int]:
    return (span.file, span.line) if span is not None else ("<unknown>", 0)


def _equations(equations: tuple[ir.Equation, ...], ex: _Expander) -> tuple[ir.Equation, ...]:
    out = []
    for eq in equations:
        match eq:
            case ir.Equal(span=span):
                try:
                    out.extend(ex.split(eq))
                except _SizeError as exc:
                    raise ModelError(str(exc), *_where(span)) from None
            case ir.ForEquation(index=index, body=body):
                out.append(dataclasses.replace(eq, body=_equations(body, _Expander(ex.scope.inner(index), ex.strict))))
            case ir.IfEquation(branches=branches, otherwise=otherwise):
                out.append(ir.IfEquation(tuple(ir.IfBranch(ex.scalar(b.condition), _equations(b.body, ex))
                                               for b in branches), _equations(otherwise, ex)))
            case _:
                out.append(eq)
    return tuple(out)


def _modification(mod: ir.Modification, ex: _Expander, where: tuple[str, int]) -> ir.Modification:
    try:
        value = ex.expand(mod.value) if mod.value is not None else None
    except _SizeError as exc:
        raise ModelError(str(exc), *where) from None
    entries = {k: _modification(v, ex, where) for k, v in mod.entries.items()}
    if value is mod.value and all(entries[k] is mod.entries[k] for k in entries):
        return mod
    return dataclasses.replace(mod, value=value, entries=entries)


def expand_arrays(cls: ir.Class, *, root: bool) -> ir.Class:
    """``cls`` with its array built-ins and concatenations restated as array literals.

    Parameters
    ----------
    cls : modelica.ir.Class
        One class (not its nested classes, which the caller visits).
    root : bool
        Whether ``cls`` is the model being built: only there do parameter values fix sizes
        (elsewhere a modifier may change them).

    Raises
    ------
    ModelError
        Sizes that cannot fit, at the equation or declaration.
    """
    ex = _Expander(_scope(cls, root), root)
    components, moved = [], []
    for c in cls.components:
        value = c.modification.value
        if value is not None and c.variability == "continuous" and c.causality != "input" \
                and any(isinstance(n, ir.Subscript | ir.Comprehension) for n in _walk(value)):
            # the front end cannot qualify a subscript in a binding of a component's member,
            # nor reduce an iterator in any binding: `Real y = e[1]` is the equation `y = e[1]`
            c = dataclasses.replace(c, modification=dataclasses.replace(c.modification, value=None))
            moved.append(ir.Equal(ir.Ref((c.name,)), value, c.span))
        components.append(dataclasses.replace(c, modification=_modification(c.modification, ex, _where(c.span))))
    return dataclasses.replace(cls, components=tuple(components),
                               equations=_equations(tuple(moved) + cls.equations, ex),
                               initial_equations=_equations(cls.initial_equations, ex))
