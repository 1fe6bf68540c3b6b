"""Functions and algorithm sections that cannot be unrolled, compiled to C and called from CasADi.

The front end turns a function body or an algorithm section into one expression by symbolic
execution (:mod:`fmus.loops` unrolls what it can first). A ``while`` loop whose trip count is
known only during the simulation, and a recursive function, have no such expression. Here
they become C instead:

* a **function** that is recursive, holds such a loop, or assigns an array element (``w[2] := x``,
  which the front end's inlining drops without a word), is emitted as a C function (together
  with every user function it calls), and every call of it is renamed
  ``gm_fn_<name>_<hash>__o<k>`` (its ``k``-th scalar result), a name the front end does not
  inline; ``(a, b) = f(x)`` becomes one equation per output (per element of an array output);
* a **model's algorithm section** holding such a loop becomes a C function of the variables it
  reads (and ``time``), and the section one equation ``v = gm_fn_...__o<k>(...)`` per
  variable it assigns.

A function called in a modification (a parameter's binding ``parameter Real p = f(3)``, a
start value, a modifier's equation) or in a ``when`` clause, where the front end does not inline
it, is a C function
too (:mod:`fmus.declarations` moves a variable's own declaration equation to the equations
first). An ``external "C"`` function (:mod:`fmus.externals`) is a C function too: its body calls the
C function, after its ``Include`` code and a prototype from the Modelica types.

The emitted C (:func:`c_source`) is compiled into the FMU, where CasADi's generated code calls
it as an external function (derivatives by central finite differences), and into a shared
library loaded with ``casadi.external`` so that the translator and the self-check evaluate
the very same code. Relations in the C code generate no events (a function's body is
evaluated as under ``noEvent``, the language's default for functions; ``GenerateEvents = true``
is refused). Values are C doubles (Integer and Boolean too: exact
below 2^53). At run time a ``while`` loop that exceeds :data:`WHILE_CAP` iterations, or a
call chain deeper than :data:`DEPTH_CAP`, makes the call fail: the FMU returns
``fmi2Error``/``fmi3Error`` and logs the ``.mo`` file:line.

Arrays are C arrays of doubles (row-major) of sizes known at translation time; the external's
arguments and results are their elements (:meth:`_Routine.spread`, one equation per element
of an array output; inside an expression, the array literal of its elements' calls), so the rest
of the pipeline sees scalars only. An input of open size
(``input Real v[:]``) takes its size from each call's argument (an array literal, or a
variable the calling class declares with integer literals): the function is specialized per
set of argument sizes (:meth:`_Routine.specialize`, one C function each, the sizes in its
hashed name), and the sizes of outputs and locals written with ``size(v, k)`` follow; a call
from one C function to another passes its own sizes on, a slice's or an array expression's
too. Inside a C function, slices whose bounds are known at translation time (``a:b``,
``a:s:b`` of literals and ``size(...)``, ``:``, missing trailing indices) are read, assigned
and passed, element by element (:meth:`_Emitter.expand`); a range whose bounds are known only
at run time takes its size from its use (a value of an array of known size, or assigned one),
each element checking at run time that the range has that many elements (``gm_slice``);
``sum``, ``product``, ``min``, ``max`` of an array or of ``expr for i in a:b``, an array with a
scalar, and matrix and vector products are translated for the sizes known there. A branch whose condition compares
sizes (:func:`_known`) is the only one translated, so that the recursion
``total(v[2:size(v, 1)])`` ends at a base case such as ``if size(v, 1) == 1``; a function
needing more than :data:`SIZES_CAP` sets of sizes is refused. A subscript computed at run
time out of range, a run-time slice of another length than its use needs, an array element
read before it is assigned, and a violated ``assert`` (level error) fail the call the same way;
a violated warning-level ``assert`` calls the runtime's ``rt_fn_warning``, which logs each site
once, and the call goes on.

Records of Real, Integer and Boolean scalars and fixed-size arrays (nested too) are inputs,
outputs and locals: each stands for its leaves (``r.a``, ``r.w.b``: :class:`_Record`), scalars
and arrays like any other, so a record input is passed and a record output returned as its
fields; ``r := R(...)`` (positional, named, the fields' defaults), ``r := r2`` and ``r := f(x)``
assign every field, the values computed first (:meth:`_Emitter.record`). A function taking a
record result of a C function is C too, since inlined it would read one scalar of it. An array of
records (one dimension, an integer literal size) is an input or a local: each leaf an array with
that size first, ``p[k].a`` read and assigned as ``p.a[k]`` (:func:`_record_elements`); in the
model it takes an array literal of constructor calls.

What the C emission cannot translate faithfully (other records, arrays of records as outputs or
whole elements ``p[k]``, sizes not known at translation
time, such as an input's value, a run-time slice where no size is given, or an argument the
call's class does not size with literals, a record output inside an expression, ``when``, names
that are not the function's own, a scalar read before any assignment) is refused with
file:line when the model uses it; a class the model does not use is never refused.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
import re
import subprocess
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel
from modelica.lang import ModelicaSyntaxError, parse_expression

from fmus.errors import BuildError, ModelError
from fmus.exprs import nodes, subexpressions
from fmus.externals import External, external_call
from fmus.loops import LoopError, unroll_whiles
from fmus.rewrite import map_tree
from fmus.source import Sources
from fmus.symbolic import register_external

__all__ = ["DEPTH_CAP", "PREFIX", "SIZES_CAP", "WHILE_CAP", "CFunctions", "c_source", "extract", "resolve_class",
           "walk_classes"]

WHILE_CAP = 1_000_000
"""Iterations one execution of a ``while`` loop may take before the call fails (the FMU never hangs)."""
DEPTH_CAP = 1000
"""Nested calls of C-translated functions before the call fails (recursion that does not end)."""
SIZES_CAP = 100
"""Sets of argument sizes one function may be translated for (a recursion whose sizes never reach a base case)."""
PREFIX = "gm_fn_"
"""Start of the names the calls of C-translated functions get."""

_C_CALLS = {"sin": "sin", "cos": "cos", "tan": "tan", "asin": "asin", "acos": "acos", "atan": "atan",
            "atan2": "atan2", "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "exp": "exp", "log": "log",
            "log10": "log10", "sqrt": "sqrt", "abs": "fabs", "min": "fmin", "max": "fmax", "floor": "floor",
            "ceil": "ceil", "integer": "floor", "rem": "fmod", "sign": "gm_sign", "mod": "gm_mod", "div": "gm_div",
            "semiLinear": "gm_semilinear"}
_C_ARITY = {"atan2": 2, "min": 2, "max": 2, "rem": 2, "mod": 2, "div": 2, "semiLinear": 3}  # the others take 1
_ELEMENTWISE = {"+", "-", "*", "/", ".+", ".-", ".*", "./"}
_C_BINARY = {"+": "+", "-": "-", "*": "*", "/": "/", "<": "<", "<=": "<=", ">": ">", ">=": ">=", "==": "==",
             "<>": "!=", "and": "&&", "or": "||"}
_TYPES = {"Real", "Integer", "Boolean"}
_COMPARE = {"<": int.__lt__, "<=": int.__le__, ">": int.__gt__, ">=": int.__ge__, "==": int.__eq__,
            "<>": int.__ne__}
_REDUCTIONS = {"sum": ("0.0", "({} + {})"), "product": ("1.0", "({} * {})"), "min": ("INFINITY", "fmin({}, {})"),
               "max": ("-INFINITY", "fmax({}, {})")}  # the value of no element, and how one more is taken in

_PRELUDE = f"""/* Generated by fmus (fmus/cfunctions.py): Modelica functions translated to C, called by CasADi's code. */
#include <math.h>
#include <stdio.h>
typedef double casadi_real;
typedef long long int casadi_int;
#ifdef GM_EXPORT /* the compiler's own copy, loaded with casadi.external */
char rt_fn_error[512];
void rt_fn_warning(const char *why) {{ (void)why; }} /* the translator's evaluations log nothing */
#define GM_API
#else
extern char rt_fn_error[512]; /* reported by the runtime (runtime.c) */
void rt_fn_warning(const char *why); /* logged by the runtime, once per site (runtime.c) */
#define GM_API static
#endif
static int gm_fail(const char *why) {{
    if (!rt_fn_error[0]) snprintf(rt_fn_error, sizeof rt_fn_error, "%s", why);
    return 1;
}}
/* 0-based offset of the 1-based index i along a dimension of n elements; -1 (the call fails) out of range */
static long gm_at(double i, long n, const char *where) {{
    if (i >= 1 && i <= n && i == floor(i)) return (long)i - 1;
    if (!rt_fn_error[0]) snprintf(rt_fn_error, sizeof rt_fn_error, "%s: index %.17g out of range 1:%ld", where, i, n);
    return -1;
}}
/* 0-based offset of element k of the slice a:s:b, bounds known only at run time, along a dimension of n
   elements; -1 (the call fails) if the slice has not the len elements where it is used, or out of range */
static long gm_slice(double a, double s, double b, long len, long k, long n, const char *where) {{
    double count = s != 0 && (b - a) / s >= 0 ? floor((b - a) / s) + 1 : 0;
    if (count == len) return gm_at(a + k * s, n, where);
    if (!rt_fn_error[0] && s == 1)
        snprintf(rt_fn_error, sizeof rt_fn_error, "%s: slice %.17g:%.17g has %.17g element(s), where %ld are needed",
                 where, a, b, count, len);
    else if (!rt_fn_error[0])
        snprintf(rt_fn_error, sizeof rt_fn_error, "%s: slice %.17g:%.17g:%.17g has %.17g element(s), where %ld are "
                 "needed", where, a, s, b, count, len);
    return -1;
}}
static double gm_sign(double x) {{ return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0; }}
static double gm_mod(double x, double y) {{ return x - floor(x / y) * y; }}
static double gm_div(double x, double y) {{ return trunc(x / y); }}
static double gm_semilinear(double x, double k1, double k2) {{ return x >= 0 ? k1 * x : k2 * x; }}
#define GM_WHILE_CAP {WHILE_CAP}L
#define GM_DEPTH_CAP {DEPTH_CAP}
"""


@dataclass(frozen=True)
class _Record:
    """A record type a function translated to C declares: its fields in order (a nested record as its own)."""

    name: str
    fields: tuple[tuple[str, ir.Component, _Record | None], ...]  # field name, declaration, nested record
    size: int = 0  # an array of records (one dimension): each leaf an array of that many, prefixed

    def leaves(self, prefix: str) -> list[tuple[str, ir.Component]]:
        """The scalars and arrays a record variable ``prefix`` stands for (``prefix.a``, ``prefix.w.b``), declared."""
        return [leaf for name, c, nested in self.fields
                for leaf in (nested.leaves(f"{prefix}.{name}") if nested else [(f"{prefix}.{name}", c)])]

    def nested(self, prefix: str) -> dict[str, _Record]:
        """Record variable ``prefix`` of this type and its nested records, by name (``prefix``, ``prefix.w``)."""
        inner = (r.nested(f"{prefix}.{name}") for name, _, r in self.fields if r)
        return functools.reduce(dict.__or__, inner, {prefix: self})

    def values(self, value: ir.Expr | None, what: str) -> list[ir.Expr | None]:
        """``value`` given for a record of this type, one expression per leaf (None: no value, no default).

        A record variable gives its fields; a constructor call (named as this record) its
        positional, then named arguments, then the fields' defaults; None the defaults only.

        Raises
        ------
        ValueError
            Any other value, or a constructor with too many arguments or an unknown field.
        """
        names = [name for name, _, _ in self.fields]
        if self.size:
            return self.array_values(value, what)
        match value:
            case None:
                given: dict[str, ir.Expr] = {}
            case ir.Ref(parts=parts):
                given = {n: ir.Ref((*parts, n)) for n in names}
            case ir.Call(name=called, args=args, named=named) if called.split(".")[-1] == self.name.split(".")[-1]:
                if len(args) > len(names):
                    raise ValueError(f"record constructor {called}() takes {len(names)} argument(s), not {len(args)}")
                unknown = sorted(set(dict(named)) - set(names))
                if unknown:
                    raise ValueError(f"record constructor {called}() has no field named {unknown[0]!r} (its fields: "
                                     f"{', '.join(names)})")
                given = {**dict(zip(names, args)), **dict(named)}
            case _:
                raise ValueError(f"{what} is a record {self.name}: it takes a record variable or a constructor "
                                 f"call {self.name.split('.')[-1]}(...) in a function translated to C")
        out: list[ir.Expr | None] = []
        for name, component, nested in self.fields:
            v = given.get(name, component.modification.value)
            if name not in given and v is not None and any(isinstance(n, ir.Ref) for n in subexpressions(v)):
                raise ValueError(f"the default of field {name!r} of record {self.name} reads other names: not "
                                 f"supported in a function translated to C")  # they are the record's, not ours
            out += nested.values(v, f"{what}.{name}") if nested else [v]
        return out

    def array_values(self, value: ir.Expr | None, what: str) -> list[ir.Expr | None]:
        """:meth:`values` of an array of records: a variable's leaves, or an array literal's, element by element."""
        element = dataclasses.replace(self, size=0)
        match value:
            case ir.Ref(parts=parts):  # in a C function (the model's are refused by _Renamer.call)
                return [ir.Ref((*parts, *leaf.split(".")[1:])) for leaf, _ in self.leaves(parts[-1])]
            case ir.Array(elements=elements) if len(elements) == self.size:
                columns = zip(*(element.values(e, f"{what}[{k + 1}]") for k, e in enumerate(elements)))
                return [None if None in column else ir.Array(tuple(column)) for column in columns]
            case None:
                return [None] * len(self.leaves(""))
        raise ValueError(f"{what} is an array of {self.size} records {self.name}: it takes a variable or an array "
                         f"literal of {self.size} constructor calls in a function translated to C")


@dataclass
class _Routine:
    """One C function: a Modelica function, or a model's algorithm section."""

    qualified: str              # the function, or ``<model>.algorithm`` for a model's section
    inputs: list[str]
    outputs: list[str]
    locals: list[tuple[str, ir.Expr | None]]   # protected variables and outputs with their bindings
    body: tuple[ir.Statement, ...]
    where: tuple[str, int]      # file:line of the declaration (recursion depth messages)
    scope: str                  # the class names are looked up from
    defaults: dict[str, ir.Expr] = field(default_factory=dict)
    shapes: dict[str, tuple[int, ...]] = field(default_factory=dict)  # the arrays' sizes (scalars absent)
    sized: dict[str, tuple[ir.Expr, ...]] = field(default_factory=dict)  # arrays whose sizes the calls decide
    records: dict[str, _Record] = field(default_factory=dict)  # record variables (nested too): each its leaves
    signature: tuple[str, ...] = ()  # the inputs as declared, a record as one (not as its leaves)
    returns: tuple[str, ...] = ()    # the outputs as declared
    external: External | None = None  # the C function an external function calls (its body is that call)

    def scalar(self) -> bool:
        """Whether the first output is a scalar (the value of a call inside an expression)."""
        return self.returns[0] not in self.records and self.returns[0] not in self.shapes

    def leaves(self, name: str) -> list[str]:
        """The variables of :attr:`inputs`, :attr:`outputs` or :attr:`locals` a declared variable stands for."""
        return [n for n, _ in self.records[name].leaves(name)] if name in self.records else [name]

    @functools.cached_property
    def ident(self) -> str:
        """The C name: the class's, with a hash of the routine (two builds in one process never collide)."""
        digest = hashlib.sha1(repr((self.qualified, self.inputs, self.outputs, self.locals, self.body,
                                    self.shapes, self.external)).encode())
        # CasADi's names take no '__' (records.py's copies 'f__a' have them)
        return PREFIX + re.sub("_+", "_", self.qualified.replace(".", "_")) + "_" + digest.hexdigest()[:8]

    def width(self, name: str) -> int:
        """Number of scalars in variable ``name`` (1 for a scalar)."""
        return math.prod(self.shapes.get(name, ()))

    def slot(self, output: int) -> int:
        """Position of output ``output``'s first element among the external's scalar results."""
        return sum(self.width(n) for n in self.outputs[:output])

    def call_name(self, slot: int) -> str:
        """Name of a call that reads the external's scalar result ``slot`` (0-based)."""
        return f"{self.ident}__o{slot + 1}"

    def specialize(self, given: dict[str, tuple[int, ...] | None]) -> _Routine:
        """This routine with every size known: an open input's from its argument's (``given``), the rest computed.

        Parameters
        ----------
        given : dict
            Input name -> the size of the argument given for it (None: not known at translation time),
            for every input in :attr:`sized`.

        Returns
        -------
        _Routine
            A copy without :attr:`sized`, whose :attr:`shapes` (hence C name) hold every size.

        Raises
        ------
        ValueError
            An argument's size unknown or not the declared one, or a size below 1.
        """
        shapes = dict(self.shapes)
        for name in sorted(self.sized, key=lambda n: n not in self.inputs):  # inputs first: the rest read them
            dims = self.sized[name]
            if name not in self.inputs:
                shape = tuple(_size(d, shapes) for d in dims)
            elif given[name] is None:
                raise ValueError(f"the size of the argument for input {name!r} of {self.qualified!r} is not known at "
                                 f"translation time (an array literal's is, and a variable's declared with integer "
                                 f"literals in the calling class)")
            elif len(given[name]) != len(dims) or any(not isinstance(d, ir.Colon) and _size(d, shapes) != n
                                                      for d, n in zip(dims, given[name])):
                raise ValueError(f"the argument for input {name!r} of {self.qualified!r} has size {list(given[name])}, "
                                 f"not the declared one")
            else:
                shape = given[name]
            if min(shape) < 1:
                raise ValueError(f"array {name!r} of {self.qualified!r} would have size {list(shape)}: a function "
                                 f"translated to C takes sizes of at least 1")
            shapes[name] = shape
        return dataclasses.replace(self, shapes=shapes, sized={})

    def spread(self, args: tuple[ir.Expr, ...]) -> tuple[ir.Expr, ...]:
        """The arguments (in input order) as the external's scalar arguments: arrays element by element."""
        return tuple(e for name, a in zip(self.inputs, args, strict=True)
                     for e in _elements(a, self.shapes.get(name, ()), f"input {name!r} of {self.qualified!r}"))


def _size(dim: ir.Expr, shapes: dict[str, tuple[int, ...]]) -> int:
    """Value of an array dimension: integer literals, ``size(a, k)`` of an array in ``shapes``, ``+ - *`` of them."""
    match dim:
        case ir.IntLiteral(value=v):
            return v
        case ir.Unary(op="-", operand=a):  # a slice's step
            return -_size(a, shapes)
        case ir.Call(name="size", args=(ir.Ref(name=a), ir.IntLiteral(value=k)), named=()) if (
                a in shapes and 0 < k <= len(shapes[a])):
            return shapes[a][k - 1]
        case ir.Binary(op="+" | "-" | "*" as op, lhs=a, rhs=b):
            x, y = _size(a, shapes), _size(b, shapes)
            return x + y if op == "+" else x - y if op == "-" else x * y
    raise ValueError("a size not known at translation time")


def _known(condition: ir.Expr, shapes: dict[str, tuple[int, ...]]) -> bool | None:
    """Value of ``condition`` if known at translation time (comparisons of sizes, as :func:`_size` reads them).

    A branch whose condition is known is the only one translated: a recursion on ever smaller
    slices ends at its base case ``if size(v, 1) == 1``, where the other branch's call (of a
    smaller size still) would be refused.
    """
    match condition:
        case ir.BoolLiteral(value=v):
            return v
        case ir.Unary(op="not", operand=a):
            v = _known(a, shapes)
            return None if v is None else not v
        case ir.Binary(op="and" | "or" as op, lhs=a, rhs=b):
            x, y = _known(a, shapes), _known(b, shapes)
            decisive = op == "or"  # the value one side needs to decide alone
            return decisive if decisive in (x, y) else None if None in (x, y) else not decisive
        case ir.Binary(op=op, lhs=a, rhs=b) if op in _COMPARE:
            try:
                return _COMPARE[op](_size(a, shapes), _size(b, shapes))
            except ValueError:
                return None
    return None


def _shape(value: ir.Expr, variable: Callable[[ir.Ref], tuple[int, ...] | None]) -> tuple[int, ...] | None:
    """Size of the array ``value`` as :func:`_elements` and :meth:`_Emitter.values` read it; None if unknown.

    ``variable`` gives a reference's size (None if unknown). An array literal's depth is its
    nesting of literals: the entries of the innermost are scalars.
    """
    match value:
        case ir.Array(elements=(first, *_) as entries):
            inner = _shape(first, variable) if isinstance(first, ir.Array | ir.Matrix) else ()
            return None if inner is None else (len(entries), *inner)
        case ir.Matrix(rows=rows) if rows:
            return len(rows), len(rows[0])
        case ir.Ref():
            return variable(value)
    return None


def _elements(value: ir.Expr, shape: tuple[int, ...], what: str) -> list[ir.Expr]:
    """``value`` given for an array of ``shape``, element by element (row-major); ValueError if it cannot be.

    A variable becomes its subscripted elements (whether it has that size is checked on the flat
    model, :func:`_check_sizes`), an array literal its entries.
    """
    if not shape:
        return [value]
    if isinstance(value, ir.Ref):
        return [ir.Subscript(value, tuple(ir.IntLiteral(i + 1) for i in index))
                for index in itertools.product(*(range(n) for n in shape))]
    rows = value.elements if isinstance(value, ir.Array) else (
        tuple(ir.Array(r) for r in value.rows) if isinstance(value, ir.Matrix) and len(shape) == 2 else None)
    if rows is None:
        raise ValueError(f"{what} is an array: it takes a variable or an array literal in a function translated to C")
    if len(rows) != shape[0]:
        raise ValueError(f"{what} has {shape[0]} elements along dimension 1, the value given {len(rows)}")
    return [e for r in rows for e in _elements(r, shape[1:], what)]


@dataclass(frozen=True)
class _SliceIndex:
    """Index of element ``k`` (0-based) of ``over``, a range whose bounds are known only at run time, used where
    ``length`` elements are needed: :meth:`_Emitter.offset` checks both (``gm_slice``)."""

    over: ir.Range
    length: int
    k: int


def _run_time_range(index: object, shapes: dict[str, tuple[int, ...]]) -> bool:
    """Whether ``index`` is a range whose bounds are not known at translation time (:func:`_size`)."""
    if not isinstance(index, ir.Range):
        return False
    try:
        for bound in (index.start, index.stop, index.step or ir.IntLiteral(1)):
            _size(bound, shapes)
    except ValueError:
        return True
    return False


class _Refusal(Exception):
    """Something the C emission cannot translate faithfully: ``word`` locates it in ``scope``."""

    def __init__(self, message: str, scope: str, word: str, span: ir.Span | None = None) -> None:
        super().__init__(message)
        self.scope, self.word, self.span = scope, word, span


@dataclass
class CFunctions:
    """The C-translated functions of one program, before and after the model is flattened."""

    sources: Sources
    routines: dict[str, _Routine] = field(default_factory=dict)    # ident -> routine
    refusals: dict[str, ModelError] = field(default_factory=dict)  # a call name that stands for a refusal
    by_class: dict[str, _Routine | str] = field(default_factory=dict)
    index: dict[str, ir.Class] = field(default_factory=dict)

    def refuse(self, error: ModelError) -> str:
        """A call name standing for ``error``: raised only if the flat model calls it."""
        name = f"{PREFIX}refused_{len(self.refusals)}"
        self.refusals[name] = error
        return name

    def instance(self, routine: _Routine, call: ir.Call,
                 shape_of: Callable[[ir.Expr], tuple[int, ...] | None]) -> _Routine:
        """The routine ``call`` calls: ``routine`` specialized to its arguments' sizes (:meth:`_Routine.specialize`).

        Parameters
        ----------
        routine : _Routine
            The called function's routine, open sizes and all.
        call : modelica.ir.Call
            The call, in a model or in a C-translated body.
        shape_of : callable
            An argument -> its size (``()`` for a scalar, None if unknown).

        Returns
        -------
        _Routine
            Registered under its C name, which holds the sizes (one C function per set of sizes).

        Raises
        ------
        ValueError
            Arguments that do not fit, sizes not known at translation time, or more than
            :data:`SIZES_CAP` sets of sizes for one function.
        """
        if not routine.sized:
            return routine
        args = _arguments(routine, call)
        given = {n: shape_of(a) for n, a in zip(routine.inputs, args) if n in routine.sized}
        specialized = routine.specialize(given)
        if specialized.ident not in self.routines and sum(
                r.qualified == routine.qualified for r in self.routines.values()) >= SIZES_CAP:
            raise ValueError(f"{routine.qualified!r} would be translated to C for more than {SIZES_CAP} sets of "
                             f"argument sizes, one C function each (a recursion whose sizes never reach a base case "
                             f"known at translation time, such as 'if size(v, 1) == 1', or one on slices of an array "
                             f"of more than {SIZES_CAP} elements)")
        return self.routines.setdefault(specialized.ident, specialized)

    def used(self, flat_calls: set[str]) -> list[_Emitter]:
        """The routines a flat model calls and every routine they call, translated; refuses a refused call it makes.

        A routine's callees are those its translation calls (a branch known at translation time
        not to run calls nothing), so that a recursion on ever smaller sizes ends at its base case.
        """
        for name in sorted(flat_calls & set(self.refusals)):
            raise self.refusals[name]
        todo = [self.routines[n.rpartition("__o")[0]] for n in flat_calls if n.rpartition("__o")[0] in self.routines]
        seen: dict[str, _Emitter] = {}
        while todo:
            r = todo.pop()
            if r.ident in seen:
                continue
            seen[r.ident] = emitter = _Emitter(self, r)
            todo.extend(self.routines[i] for i in emitter.callees())
        return [seen[k] for k in sorted(seen)]


# --------------------------------------------------------------------------------------
# Which classes go to C, and the program with their calls renamed
# --------------------------------------------------------------------------------------


def walk_classes(classes: tuple[ir.Class, ...], prefix: str = ""):
    """Every class below ``classes`` with its qualified name, outermost first."""
    for c in classes:
        yield prefix + c.name, c
        yield from walk_classes(c.classes, prefix + c.name + ".")


def resolve_class(index: dict[str, ir.Class], scope: str, name: str, restriction: str = "function") -> str | None:
    """Qualified name of the function (or ``restriction``) ``name`` seen from ``scope``: lexical lookup, imports."""
    parts = scope.split(".")
    head, _, rest = name.partition(".")
    for k in range(len(parts), -1, -1):
        enclosing = ".".join(parts[:k])
        candidates = [f"{enclosing}.{name}" if enclosing else name]
        for imp in index[enclosing].imports if enclosing in index else ():
            if imp.wildcard:
                candidates.append(f"{imp.path}.{name}")
            elif imp.name == head:
                candidates.append(f"{imp.path}.{rest}" if rest else imp.path)
        for candidate in candidates:
            cls = index.get(candidate)
            if cls is not None:
                return candidate if cls.restriction == restriction else None
    return None


def _record(index: dict[str, ir.Class], scope: str, component: ir.Component) -> _Record | None:
    """The record type of ``component`` declared in class ``scope`` (None: not a record).

    Raises
    ------
    _Refusal
        A record that extends another, declares something else than Real, Integer and Boolean
        scalars and arrays of literal sizes and such records, or a component modifying its fields.
    """
    qualified = resolve_class(index, scope, component.type_name, "record")
    if qualified is None:
        return None
    dims = component.dimensions
    if component.modification.entries or len(dims) > 1 or (dims and not (isinstance(dims[0], ir.IntLiteral)
                                                                           and dims[0].value >= 1)):
        raise _Refusal(f"record {component.name!r}: a modification of its fields, or an array of records of more "
                       f"than one dimension or of a size other than an integer literal, is not supported in a "
                       f"function translated to C", scope, component.name, component.span)
    return _Record(qualified, tuple(_record_fields(index, qualified)), dims[0].value if dims else 0)


def _record_fields(index: dict[str, ir.Class], qualified: str) -> list[tuple[str, ir.Component, _Record | None]]:
    """The fields of record ``qualified`` for :class:`_Record`: those of the records it extends first."""
    cls = index[qualified]
    fields = []
    for e in cls.extends:
        base = resolve_class(index, qualified, e.type_name, "record")
        if base is None or e.modification.entries:
            raise _Refusal(f"record {qualified!r} extends {e.type_name!r}: in a function translated to C a record "
                           f"may extend another record only, unmodified", qualified, e.type_name.split(".")[-1])
        fields += _record_fields(index, base)
    for c in cls.components:
        nested = _record(index, qualified, c)
        if nested is None and (c.type_name not in _TYPES or c.variability == "constant" or c.modification.entries
                               or not all(isinstance(d, ir.IntLiteral) and d.value >= 1 for d in c.dimensions)):
            raise _Refusal(f"field {c.name!r} of record {qualified!r} is not supported in a function translated to "
                           f"C (Real, Integer and Boolean scalars, arrays of integer literal sizes and such records "
                           f"are)", qualified, c.name, c.span)
        if any(name == c.name for name, _, _ in fields):
            raise _Refusal(f"field {c.name!r} of record {qualified!r} is declared again (also in a record it "
                           f"extends): not supported in a function translated to C", qualified, c.name, c.span)
        fields.append((c.name, c, nested))
    return fields


def _recursive(index: dict[str, ir.Class], qualified: str) -> bool:
    """Whether function ``qualified`` calls itself, directly or through other functions."""
    todo, seen = [qualified], set()
    while todo:
        current = todo.pop()
        for node in nodes(index[current].algorithms):
            target = resolve_class(index, current, node.name) if isinstance(node, ir.Call) else None
            if target == qualified:
                return True
            if target is not None and target not in seen:
                seen.add(target)
                todo.append(target)
    return False


def _runtime_loop(section: tuple[ir.Statement, ...], scope: str) -> bool:
    """Whether the section holds a loop the unroller refuses because it needs values known only at run time."""
    try:
        unroll_whiles(section, scope)
    except LoopError as exc:
        return exc.runtime
    return False


def _assigns_element(algorithms: tuple[tuple[ir.Statement, ...], ...]) -> bool:
    """Whether a body assigns an array element (``w[2] := x``), which the front end's inlining drops silently."""
    return any(isinstance(n, ir.Assign) and isinstance(n.target, ir.Subscript) for n in nodes(algorithms))


def _span_in(node: object) -> ir.Span | None:
    """Where the first located reference inside ``node`` is written."""
    return next((n.span for n in nodes(node) if isinstance(n, ir.Ref) and n.span is not None), None)


def _spread_records(index: dict[str, ir.Class], qualified: str, cls: ir.Class) -> tuple[list[ir.Component],
                                                                                         dict[str, _Record]]:
    """The function's variables, a record one per leaf (its binding or defaults spread), and its records by name."""
    components, records = [], {}
    for c in cls.components:
        record = _record(index, qualified, c)
        if record is None:
            components.append(c)
            continue
        if record.size and c.causality == "output":
            raise _Refusal(f"function {qualified!r}: an array of records as an output is not supported in a function "
                           f"translated to C", qualified, c.name, c.span)
        # an array of records is its own only: its nested records' leaves are arrays, which they do not assign
        records.update({c.name: record} if record.size else record.nested(c.name))
        try:
            values = record.values(c.modification.value, repr(c.name))
        except ValueError as exc:
            raise _Refusal(f"function {qualified!r}: {exc}", qualified, c.name, c.span) from None
        size = (ir.IntLiteral(record.size),) if record.size else ()
        components += [dataclasses.replace(f, name=leaf, causality=c.causality, span=c.span,
                                           dimensions=size + tuple(f.dimensions),
                                           modification=dataclasses.replace(f.modification, value=v))
                       for (leaf, f), v in zip(record.leaves(c.name), values)]
    return components, records


_NONE = _Record("", ())
_ELEMENT = re.compile(r"^'(\w+)\[(.*)\]'$")  # 'p[k]' in 'p[k]'.a: fmus.source quotes a subscript on a non-last name


def _record_elements(node: object, records: dict[str, _Record], qualified: str) -> object:
    """``p[k].a`` of an array of records ``p`` as ``p.a[k]`` (``p[k].w[j]`` as ``p.w[k, j]``): its leaves' elements."""
    def element(ref: ir.Ref) -> tuple[ir.Ref, ir.Expr] | None:
        match = _ELEMENT.match(ref.parts[0])
        record = records.get(match.group(1)) if match else None
        if record is None or not record.size:
            return None
        try:
            index = parse_expression(match.group(2))
        except ModelicaSyntaxError:
            raise _Refusal(f"the subscript [{match.group(2)}] of array of records {match.group(1)!r} is not one "
                           f"index", qualified, match.group(1), ref.span) from None
        return ir.Ref((match.group(1), *ref.parts[1:]), ref.span), index

    def visit(n: object) -> object | None:
        if isinstance(n, ir.Subscript) and isinstance(n.base, ir.Ref) and (found := element(n.base)):
            return ir.Subscript(found[0], (found[1], *map_tree(n.indices, visit)))
        if isinstance(n, ir.Ref) and (found := element(n)):
            return ir.Subscript(*found[:1], (found[1],))
        if isinstance(n, ir.Subscript) and isinstance(n.base, ir.Ref) and records.get(n.base.name, _NONE).size:
            raise _Refusal(f"{n.base.name}[...]: an element of an array of records is read and assigned field by "
                           f"field ({n.base.name}[k].{records[n.base.name].fields[0][0]}) in a function translated "
                           f"to C", qualified, n.base.name, n.base.span)
        return None
    return map_tree(node, visit)


def _function_routine(sources: Sources, index: dict[str, ir.Class], qualified: str, cls: ir.Class) -> _Routine:
    if cls.extends:
        raise _Refusal(f"function {qualified!r} extends another class: not supported for a function translated "
                       f"to C (recursive, or with a loop whose trip count is known only during the simulation)",
                       qualified, "extends")
    if len(cls.algorithms) != 1:
        raise _Refusal(f"function {qualified!r} needs exactly one algorithm section", qualified, cls.name)
    events = cls.annotation.entries.get("GenerateEvents") if cls.annotation is not None else None
    if events is not None and not (isinstance(events.value, ir.BoolLiteral) and not events.value.value):
        # its relations would have to generate events, which the C code cannot
        raise _Refusal(f"function {qualified!r} has annotation GenerateEvents: its relations cannot generate events "
                       f"from a function translated to C (recursive, or with a loop whose trip count is known only "
                       f"during the simulation)", qualified, "GenerateEvents")
    inputs, outputs, local, defaults, shapes, sized = [], [], [], {}, {}, {}
    components, records = _spread_records(index, qualified, cls)
    ranks = {c.name: (1,) * len(c.dimensions) for c in components if c.dimensions}  # any sizes of those ranks
    for c in components:
        if c.type_name not in _TYPES:
            raise _Refusal(f"function {qualified!r}: {c.type_name} {c.name!r} is not supported in a function "
                           f"translated to C (Real, Integer and Boolean scalars and arrays, and records of them, "
                           f"are)",
                           qualified, c.name, c.span)
        if all(isinstance(d, ir.IntLiteral) and d.value >= 1 for d in c.dimensions):
            if c.dimensions:
                shapes[c.name] = tuple(d.value for d in c.dimensions)
        else:
            sized[c.name] = tuple(c.dimensions)
            try:  # only the form is checked here: each call gives the sizes (specialize)
                for d in c.dimensions:
                    if not (isinstance(d, ir.Colon) and c.causality == "input"):
                        _size(d, ranks)
            except ValueError:
                raise _Refusal(f"function {qualified!r}: the size of array {c.name!r} is not known at translation "
                               f"time: a function translated to C takes only sizes known at translation time "
                               f"(integer literals, ':' for an input, size(a, k) of an array and + - * of them)",
                               qualified, c.name, c.span) from None
        if c.causality == "input":
            inputs.append(c.name)
            if c.modification.value is not None:
                defaults[c.name] = c.modification.value
        else:
            local.append((c.name, c.modification.value))
            if c.causality == "output":
                outputs.append(c.name)
    if not outputs:
        raise _Refusal(f"function {qualified!r} declares no output", qualified, cls.name)
    body = _record_elements(cls.algorithms[0], records, qualified)
    return _Routine(qualified, inputs, outputs, local, body, sources.locate(cls.name, qualified),
                    qualified, defaults, shapes, sized, records,
                    *(tuple(c.name for c in cls.components if c.causality == k) for k in ("input", "output")))


def _external_routine(sources: Sources, qualified: str, cls: ir.Class, external: External) -> _Routine:
    """The routine of an external function: its body is the call of the C function (:mod:`fmus.externals`)."""
    inputs = [c for c in cls.components if c.causality == "input"]
    output = next(c.name for c in cls.components if c.causality == "output")
    return _Routine(qualified, [c.name for c in inputs], [output], [(output, None)], (), external.where, qualified,
                    {c.name: c.modification.value for c in inputs if c.modification.value is not None},
                    signature=tuple(c.name for c in inputs), returns=(output,), external=external)


def _section_routine(sources: Sources, qualified: str, cls: ir.Class, k: int) -> _Routine:
    section = cls.algorithms[k]
    declared = {c.name: c for c in cls.components}
    assigned: list[str] = []
    for s in nodes(section):
        if isinstance(s, ir.Assign | ir.CallStatement):
            targets = [s.target] if isinstance(s, ir.Assign) else [t for t in s.targets if t is not None]
            for t in targets:
                name = t.name if isinstance(t, ir.Ref) else t.base.name
                c = declared.get(name)
                if c is None or c.type_name != "Real" or c.dimensions or c.variability != "continuous":
                    raise _Refusal(f"the algorithm section of {qualified!r} assigns {name!r}, which is not a "
                                   f"continuous Real scalar of the class: not supported in an algorithm section "
                                   f"translated to C", qualified, name.split(".")[0])
                if name not in assigned:
                    assigned.append(name)
    indices = {s.index for s in nodes(section) if isinstance(s, ir.ForStatement)}
    read = [n.name for n in nodes(section) if isinstance(n, ir.Ref)]
    inputs = list(dict.fromkeys(n for n in read if n not in assigned and n not in indices))
    file, line = sources.locate("algorithm", qualified)
    return _Routine(f"{qualified}.algorithm{k + 1}" if k else f"{qualified}.algorithm", inputs, assigned,
                    [(n, None) for n in assigned], section, (file, line), qualified,
                    signature=tuple(inputs), returns=tuple(assigned))


def _arguments(routine: _Routine, call: ir.Call) -> tuple[ir.Expr, ...]:
    """The call's arguments in input order: positional, then named, then the inputs' literal defaults.

    A record argument is spread over the record's leaves (:meth:`_Record.values`).
    """
    if len(call.args) > len(routine.signature):
        raise ValueError(f"{len(call.args)} arguments for the {len(routine.signature)} inputs of "
                         f"{routine.qualified!r}")

    def spread(name: str, value: ir.Expr) -> list[tuple[str, ir.Expr | None]]:
        if name not in routine.records:
            return [(name, value)]
        values = routine.records[name].values(value, f"input {name!r} of {routine.qualified!r}")
        return list(zip(routine.leaves(name), values))

    given = [p for name, a in zip(routine.signature, call.args) for p in spread(name, a)]
    named = {k: v for name, a in call.named for k, v in spread(name, a) if v is not None}  # None: the default
    missing = next((n for n, v in given if v is None), None)  # a constructor leaving out a field without a default
    if missing is not None:
        raise ValueError(f"no value for input {missing!r} of {routine.qualified!r}")
    unknown = set(named) - set(routine.inputs)
    if unknown:
        raise ValueError(f"{routine.qualified!r} has no input named {sorted(unknown)[0]!r}")
    out = [v for _, v in given]
    for name in routine.inputs[len(out):]:
        value = named.get(name, routine.defaults.get(name))
        if value is None or (name not in named and any(isinstance(n, ir.Ref) for n in subexpressions(value))):
            raise ValueError(f"no value for input {name!r} of {routine.qualified!r} (a default that reads other "
                             f"inputs is not supported for a function translated to C)")
        out.append(value)
    return tuple(out)


class _Renamer:
    """Rewrites the calls of C-translated functions in one class (its scope)."""

    def __init__(self, found: CFunctions, index: dict[str, ir.Class], by_class: dict[str, _Routine | str],
                 scope: str) -> None:
        self.found, self.index, self.by_class, self.scope = found, index, by_class, scope

    def routine(self, call: ir.Call) -> _Routine | str | None:
        """The routine ``call`` calls, for its arguments' sizes, or the call name of its refusal (None: not C)."""
        target = resolve_class(self.index, self.scope, call.name)
        routine = self.by_class.get(target) if target is not None else None
        if not isinstance(routine, _Routine):
            return routine
        try:
            return self.found.instance(routine, call, lambda a: _shape(a, self.declared))
        except ValueError as exc:
            return self.refusal(call, str(exc))

    def declared(self, ref: ir.Ref) -> tuple[int, ...] | None:
        """Size of a variable the class declares with integer literals (checked on the flat model: _check_sizes)."""
        c = next((c for c in self.index[self.scope].components if c.name == ref.name), None)
        if c is None or not all(isinstance(d, ir.IntLiteral) for d in c.dimensions):
            return None
        return tuple(d.value for d in c.dimensions)

    def refusal(self, call: ir.Call, message: str, span: ir.Span | None = None) -> str:
        """A call name standing for a refusal at ``span`` or ``call``'s line (raised if the flat model keeps it)."""
        span = span or _span_in(call)
        where = (span.file, span.line) if span else self.found.sources.locate(call.name.split(".")[-1], self.scope)
        return self.found.refuse(ModelError(message, *where))

    def refused(self, call: ir.Call, message: str, args: tuple[ir.Expr, ...] = (),
                span: ir.Span | None = None) -> ir.Call:
        """A call of :meth:`refusal`'s name with ``args``, in place of ``call``."""
        return ir.Call(self.refusal(call, message, span), args)

    def call(self, call: ir.Call, slot: int = 0) -> ir.Call:
        routine = self.routine(call)
        args = tuple(self.expr(a) for a in call.args)
        named = tuple((k, self.expr(v)) for k, v in call.named)
        if routine is None:
            return dataclasses.replace(call, args=args, named=named)
        if isinstance(routine, str):  # a function we refuse: its calls carry the refusal
            return ir.Call(routine, args)
        whole = next((a for name, a in (*zip(routine.signature, args), *named) if isinstance(a, ir.Ref)
                      and routine.records.get(name, _NONE).size), None)
        if whole is not None:  # the front end cannot address its elements' fields in an equation
            return self.refused(call, f"{whole.name}: an array of records of the model is passed to "
                                      f"{routine.qualified!r}, which is translated to C: pass an array literal "
                                      f"of constructor calls {{R(...), ...}}", args)
        try:
            return ir.Call(routine.call_name(slot),
                           routine.spread(_arguments(routine, dataclasses.replace(call, args=args, named=named))))
        except ValueError as exc:
            return self.refused(call, str(exc), args)

    def scalar(self, call: ir.Call) -> ir.Expr:
        """A call inside an expression, which reads the first output: a scalar, or an array of its elements."""
        routine = self.routine(call)
        if isinstance(routine, _Routine) and routine.returns[0] in routine.records:
            return self.refused(call, f"the first output of {routine.qualified!r} is a record, used in an "
                                      f"expression: a function translated to C gives it only to equations "
                                      f"'v = f(...)' and '(..., v, ...) = f(...)' with v a variable")
        if isinstance(routine, _Routine) and not routine.scalar():  # an array: the array literal of its elements
            calls = iter(self.call(call, k) for k in range(routine.width(routine.returns[0])))

            def literal(shape: tuple[int, ...]) -> ir.Expr:
                return ir.Array(tuple(literal(shape[1:]) for _ in range(shape[0]))) if shape else next(calls)
            return literal(routine.shapes[routine.returns[0]])
        return self.call(call)

    def expr(self, node: object) -> object:
        return map_tree(node, lambda n: self.scalar(n) if isinstance(n, ir.Call) else None)

    def equation(self, eq: ir.Equation) -> tuple[ir.Equation, ...]:
        if isinstance(eq, ir.CallEquation):
            call, targets = eq.call, eq.targets
        elif isinstance(eq, ir.Equal) and isinstance(eq.rhs, ir.Call):  # 'v = f(x)': v may take an array output
            call, targets = eq.rhs, (eq.lhs,)
        else:
            return (self.expr(eq),)
        routine = self.routine(call)
        if routine is None or (isinstance(eq, ir.Equal) and not (isinstance(routine, _Routine)
                                                                and not routine.scalar())):
            return (self.expr(eq),)
        if isinstance(routine, str):
            return tuple(ir.Equal(t, self.call(call), eq.span) for t in targets if t is not None)
        if len(targets) > len(routine.returns):
            refusal = self.refused(call, f"{len(targets)} results of {routine.qualified!r}, which has "
                                         f"{len(routine.returns)} outputs", span=eq.span)
            return (ir.Equal(ir.IntLiteral(0), refusal),)
        out = []
        for output, t in zip(routine.returns, targets):
            if t is None:
                continue
            try:
                if output in routine.records and not isinstance(t, ir.Ref):
                    raise ValueError(f"output {output!r} of {routine.qualified!r} is a record: it takes a variable")
                for leaf in routine.leaves(output):  # a record's fields: the target's of the same names
                    k = routine.outputs.index(leaf)
                    given = ir.Ref((*t.parts, *leaf.split(".")[1:])) if output in routine.records else t
                    scalars = _elements(given, routine.shapes.get(leaf, ()),
                                        f"output {leaf!r} of {routine.qualified!r}")
                    out += [ir.Equal(e, self.call(call, routine.slot(k) + j), eq.span) for j, e in enumerate(scalars)]
            except ValueError as exc:
                return (ir.Equal(ir.IntLiteral(0), self.refused(call, str(exc), span=eq.span)),)
        return tuple(out)


def extract(program: ir.Program, sources: Sources) -> tuple[ir.Program, CFunctions]:
    """The program with C-translated functions' calls renamed and runtime-loop algorithm sections replaced.

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed program (after our earlier passes).
    sources : Sources
        To locate refusals.

    Returns
    -------
    program : modelica.ir.Program
        Calls of C-translated functions renamed (see the module docstring); each model
        algorithm section with a runtime loop replaced by its equations.
    found : CFunctions
        The routines, for :func:`c_source` once the model is flattened.
    """
    found = CFunctions(sources)
    index = dict(walk_classes(program.classes))
    by_class: dict[str, _Routine | str] = {}  # a function's routine, or the call name of its refusal
    sections: dict[tuple[str, int], _Routine | str] = {}  # a model's section's routine, or its refusal
    for qualified, cls in index.items():
        if cls.restriction == "function":
            try:
                external = external_call(sources, qualified, cls)
            except ModelError as exc:
                by_class[qualified] = found.refuse(exc)
                continue
            if external is not None:
                by_class[qualified] = _external_routine(sources, qualified, cls, external)
                continue
            try:
                if (_recursive(index, qualified) or any(_runtime_loop(s, qualified) for s in cls.algorithms)
                        or _assigns_element(cls.algorithms)):
                    by_class[qualified] = _function_routine(sources, index, qualified, cls)
            except _Refusal as exc:
                by_class[qualified] = found.refuse(_located(sources, exc))
            continue
        for k, section in enumerate(cls.algorithms):
            if _runtime_loop(section, qualified):
                try:
                    sections[(qualified, k)] = _section_routine(sources, qualified, cls, k)
                except _Refusal as exc:
                    sections[(qualified, k)] = found.refuse(_located(sources, exc))
    # the front end inlines calls in equations only: one in a modification (a parameter's binding, a start
    # value, a modifier's equation; declarations.py moved the others) or a when clause is of a C function
    for qualified, cls in index.items():
        whens = tuple(e for e in (*cls.equations, *cls.initial_equations) if isinstance(e, ir.When))
        for node in nodes((tuple(c.modification for c in cls.components), whens)):
            target = resolve_class(index, qualified, node.name) if isinstance(node, ir.Call) else None
            if target is not None and target not in by_class:
                try:
                    by_class[target] = _function_routine(sources, index, target, index[target])
                except _Refusal as exc:
                    by_class[target] = found.refuse(_located(sources, exc))
    # a function taking a record from a C function is C too: inlined, the call would give one scalar
    # (records.py's copy 'f__a' of a record-returning 'f', whose record output became a local)
    def takes_record(qualified: str) -> bool:
        called = (by_class.get(resolve_class(index, qualified, n.name) or "") for n in nodes(index[qualified].algorithms)
                  if isinstance(n, ir.Call))
        return any(isinstance(r, _Routine) and set(r.returns) & set(r.records) for r in called)

    while more := [q for q, cls in index.items() if cls.restriction == "function" and q not in by_class
                   and takes_record(q)]:
        for qualified in more:
            try:
                by_class[qualified] = _function_routine(sources, index, qualified, index[qualified])
            except _Refusal as exc:
                by_class[qualified] = found.refuse(_located(sources, exc))
    # the functions C functions call are C functions too (their bodies call them directly)
    todo = [r for r in (*by_class.values(), *sections.values()) if isinstance(r, _Routine)]
    while todo:
        routine = todo.pop()
        for node in nodes((routine.body, routine.locals)):
            target = resolve_class(index, routine.scope, node.name) if isinstance(node, ir.Call) else None
            if target is not None and target not in by_class:
                try:
                    by_class[target] = _function_routine(sources, index, target, index[target])
                    todo.append(by_class[target])
                except _Refusal as exc:
                    by_class[target] = found.refuse(_located(sources, exc))
    found.routines = {r.ident: r for r in (*by_class.values(), *sections.values())
                      if isinstance(r, _Routine) and not r.sized}  # the others by their calls' sizes
    found.by_class, found.index = by_class, index

    def rebuild(cls: ir.Class, qualified: str) -> ir.Class:
        rename = _Renamer(found, index, by_class, qualified)
        equations = [e for eq in cls.equations for e in rename.equation(eq)]
        algorithms = []
        for k, section in enumerate(cls.algorithms):
            routine = sections.get((qualified, k))
            if routine is None:
                algorithms.append(rename.expr(section))
                continue
            if isinstance(routine, str):  # refused, if the model uses the class
                equations.append(ir.Equal(ir.IntLiteral(0), ir.Call(routine, ())))
                continue
            args = tuple(ir.Ref(tuple(n.split("."))) for n in routine.inputs)
            equations += [ir.Equal(ir.Ref((name,)), ir.Call(routine.call_name(j), args))
                          for j, name in enumerate(routine.outputs)]
        return dataclasses.replace(
            cls, equations=tuple(equations), algorithms=tuple(algorithms),
            initial_equations=tuple(e for eq in cls.initial_equations for e in rename.equation(eq)),
            components=rename.expr(cls.components),
            classes=tuple(rebuild(c, f"{qualified}.{c.name}") for c in cls.classes))

    return ir.Program(tuple(rebuild(c, c.name) for c in program.classes)), found


def _located(sources: Sources, exc: _Refusal) -> ModelError:
    where = (exc.span.file, exc.span.line) if exc.span is not None else sources.locate(exc.word, exc.scope)
    return ModelError(str(exc), *where)


# --------------------------------------------------------------------------------------
# Statements and expressions -> C
# --------------------------------------------------------------------------------------


def _c_text(text: str) -> str:
    return json.dumps(text)  # a JSON string is a C string literal (escapes and \u names alike)


class _Emitter:
    """The C of one routine: a scalar is a C double, an array a C array of doubles (row-major).

    Reading a scalar before every path assigns it is refused. An array that is not an input
    carries a mask of the elements assigned so far, checked where it is read (which elements a
    loop assigns is known only at run time): reading an unassigned element fails the call.
    """

    def __init__(self, found: CFunctions, routine: _Routine) -> None:
        self.found, self.r = found, routine
        self.names = {n: f"v{k}_{re.sub(r'\W', '_', n)}" for k, n in
                      enumerate(dict.fromkeys([*routine.inputs, *(n for n, _ in routine.locals)]))}
        self.counter = 0
        self.returns = False
        self.called: set[str] = set()  # idents of the routines the translation calls

    def refuse(self, message: str, node: object, word: str) -> _Refusal:
        return _Refusal(f"{message} (in {self.r.qualified}, which is translated to C: see docs/fmus.md)",
                        self.r.scope, word, _span_in(node))

    def callee(self, call: ir.Call) -> _Routine | None:
        target = resolve_class(self.found.index, self.r.scope, call.name)
        if target is None:
            return None
        routine = self.found.by_class[target]
        if isinstance(routine, str):
            raise self.found.refusals[routine]
        try:  # the sizes pass along: an own array's (or a slice's) size is known here
            instance = self.found.instance(routine, call, self.shape)
        except ValueError as exc:
            raise self.refuse(str(exc), call, call.name.split(".")[-1]) from None
        self.called.add(instance.ident)
        return instance

    def callees(self) -> set[str]:
        """Idents of the routines this one's translation calls (none in a branch known not to run)."""
        _ = self.definition  # translating the body finds them
        return self.called

    def temp(self, stem: str) -> str:
        self.counter += 1
        return f"gm_{stem}{self.counter}"

    def mask(self, name: str) -> str | None:
        """C name of array ``name``'s mask of assigned elements (None for a scalar or an input: always assigned)."""
        return "m" + self.names[name][1:] if name in self.r.shapes and name not in self.r.inputs else None

    # expressions ---------------------------------------------------------------------

    def expr(self, node: ir.Expr, defined: set[str]) -> str:
        match node:
            case ir.RealLiteral(value=v) | ir.IntLiteral(value=v):
                return repr(float(v))
            case ir.BoolLiteral(value=v):
                return "1.0" if v else "0.0"
            case ir.Ref(name=name) if name in self.r.shapes:
                raise self.refuse(f"uses the array {name!r} where a scalar is needed", node, name)
            case ir.Ref(name=name):
                if name not in self.names:
                    raise self.refuse(f"reads {name!r}, which is not an input, output or local of the function",
                                      node, name)
                if name not in defined:
                    raise self.refuse(f"reads {name!r} before assigning it", node, name)
                return self.names[name]
            case ir.Subscript(base=ir.Ref(name=name)) if not self.shape(node):
                return self.read(name, *self.offset(node, defined), node)
            case ir.Subscript(base=ir.Ref(name=name)):
                raise self.refuse(f"uses a slice of {name!r} where a scalar is needed", node, name)
            case ir.Call(name="size", args=(ir.Ref(name=name), ir.IntLiteral(value=k)), named=()) if (
                    0 < k <= len(self.r.shapes.get(name, ()))):
                return repr(float(self.r.shapes[name][k - 1]))  # sizes are known at translation time
            case ir.Binary(op="*", lhs=a, rhs=b) if self.shape(a) and self.shape(b):
                if self.shape(node):
                    raise self.refuse("uses a matrix product where a scalar is needed", node, _word(node))
                return self.product(a, b, defined)[0]  # the scalar product of two vectors
            case ir.Call(name=name, args=(ir.Comprehension(body=body, iterators=((index, ir.Range() as over),)),),
                         named=()) if name in _REDUCTIONS:
                init, step = _REDUCTIONS[name]
                total = self.temp("r")
                opening, value = self.ranged(index, over, defined, name, lambda known: self.expr(body, known))
                return (f"({{ double {total} = {init}; {{ {' '.join(opening)} {total} = {step.format(total, value)}; "
                        f"}} }} {total}; }})")
            case ir.Call(name=name, args=(a,), named=()) if name in _REDUCTIONS and self.shape(a):
                return functools.reduce(_REDUCTIONS[name][1].format, self.values(a, self.shape(a), defined))
            case ir.Binary(op="^" | ".^", lhs=a, rhs=b):
                return f"pow({self.expr(a, defined)}, {self.expr(b, defined)})"
            case ir.Binary(op=op, lhs=a, rhs=b) if op.lstrip(".") in _C_BINARY:
                return f"({self.expr(a, defined)} {_C_BINARY[op.lstrip('.')]} {self.expr(b, defined)})"
            case ir.Unary(op="not", operand=a):
                return f"(!{self.expr(a, defined)})"
            case ir.Unary(op=op, operand=a) if op in "+-":
                return f"({op}{self.expr(a, defined)})"
            case ir.IfExpr(condition=c, then=a, otherwise=b) if _known(c, self.r.shapes) is not None:
                return self.expr(a if _known(c, self.r.shapes) else b, defined)  # the other may not translate
            case ir.IfExpr(condition=c, then=a, otherwise=b):
                return f"({self.expr(c, defined)} ? {self.expr(a, defined)} : {self.expr(b, defined)})"
            case ir.Call(name="noEvent", args=(a,)) | ir.Call(name="smooth", args=(_, a)):
                return self.expr(a, defined)
            case ir.Call(name=name, args=args, named=()) if (name in _C_CALLS and self.callee(node) is None
                                                              and len(args) == _C_ARITY.get(name, 1)):
                return f"{_C_CALLS[name]}({', '.join(self.expr(a, defined) for a in args)})"
            case ir.Call() if self.callee(node) is not None:
                return self.call(node, defined, [None])
            case _:
                what = node.name if isinstance(node, ir.Call) else type(node).__name__
                raise self.refuse(f"'{what}' is not supported in a function translated to C", node, what)

    def offset(self, node: ir.Subscript, defined: set[str]) -> tuple[str, str]:
        """C statements checking the indices of ``node`` (out of range the call fails), and the element's offset."""
        name = node.base.name
        shape = self.r.shapes.get(name)
        if shape is None:
            raise self.refuse(f"subscripts {name!r}, which is not an array of the function", node, name)
        if len(node.indices) != len(shape):  # fewer are a slice (expand), never here
            raise self.refuse(f"{name!r} has {len(shape)} dimension(s), subscripted with {len(node.indices)} "
                              f"indices", node, name)
        where = _c_text(f"{self.where(node, name)}: {name} in {self.r.qualified}")
        head, failed, at = [], [], ""
        for j, (index, n) in enumerate(zip(node.indices, shape)):
            if isinstance(index, ir.IntLiteral):
                if not 0 < index.value <= n:
                    raise self.refuse(f"index {index.value} of {name!r} is out of range 1:{n}", node, name)
                k = str(index.value - 1)
            elif isinstance(index, _SliceIndex):
                k = self.temp("k")
                over = index.over
                bounds = (over.start, over.step or ir.IntLiteral(1), over.stop)
                head.append(f"long {k} = gm_slice({', '.join(self.expr(b, defined) for b in bounds)}, "
                            f"{index.length}, {index.k}, {n}, {where});")
                failed.append(f"{k} < 0")
            else:
                k = self.temp("k")
                head.append(f"long {k} = gm_at({self.expr(index, defined)}, {n}, {where});")
                failed.append(f"{k} < 0")
            at = k if j == 0 else (str(int(at) * n + int(k)) if (at + k).isdigit() else f"({at}) * {n} + {k}")
        if failed:
            head.append(f"if ({' || '.join(failed)}) return 1;")
        return " ".join(head), at

    def read(self, name: str, head: str, at: str, node: object) -> str:
        """Element ``at`` of array ``name``, after the statements ``head``; the call fails if it is unassigned."""
        mask = self.mask(name)
        if mask is not None:
            unset = _c_text(f"{self.where(node, name)}: {self.r.qualified} reads an element of {name!r} before "
                            f"assigning it")
            head = f"{head} if (!{mask}[{at}]) return gm_fail({unset});"
        return f"({{ {head} {self.names[name]}[{at}]; }})" if head else f"{self.names[name]}[{at}]"

    def shape(self, node: ir.Expr) -> tuple[int, ...]:
        """Size of the value of ``node`` (``()`` for a scalar), as :meth:`values` translates it."""
        match node:
            case ir.Ref(name=name):
                return self.r.shapes.get(name, ())
            case ir.Subscript():
                return self.expand(node)[0]
            case ir.Array(elements=(first, *_) as entries):
                return len(entries), *self.shape(first)
            case ir.Matrix(rows=rows) if rows:
                return len(rows), len(rows[0])
            case ir.Unary(operand=a):
                return self.shape(a)
            case ir.Binary(op=op, lhs=a, rhs=b) if op in _ELEMENTWISE:
                x, y = self.shape(a), self.shape(b)  # once each: expressions nest deep
                if op != "*" or not (x and y):
                    return x or y
                if len(x) > 2 or len(y) > 2 or x[-1] != y[0]:
                    raise self.refuse(f"sizes {list(x)} and {list(y)} do not fit a product (the last size of the "
                                      f"left must equal the first of the right)", node, _word(node))
                return *x[:-1], *y[1:]
        return ()

    def run_time(self, node: ir.Expr) -> bool:
        """Whether ``node`` is a slice of an array of the function with a range known only at run time."""
        return (isinstance(node, ir.Subscript) and isinstance(node.base, ir.Ref) and node.base.name in self.r.shapes
                and any(_run_time_range(i, self.r.shapes) for i in node.indices))

    def expand(self, node: ir.Subscript,
               given: tuple[int, ...] | None = None) -> tuple[tuple[int, ...], list[ir.Subscript]]:
        """Size of the subscripted ``node`` and its elements (row-major), each subscripted with one index per dimension.

        A slice's ranges (``a:b``, ``a:s:b``, ``:``, missing trailing indices) have bounds known
        at translation time, or a range's are known only at run time (:meth:`run_time`) and its
        size is the one its use needs, ``given`` (the sizes of the result): each element's
        index checks at run time that the range has that many elements (:class:`_SliceIndex`).
        A scalar index may be known only at run time (it stays in every element, where
        :meth:`offset` checks it).
        """
        name = node.base.name
        shape = self.r.shapes.get(name)
        if shape is None or len(node.indices) > len(shape):
            return (), [node]  # not an array's slice: offset refuses it where it is read
        size, picks = [], []
        for index, n in itertools.zip_longest(node.indices, shape, fillvalue=ir.Colon()):
            if isinstance(index, ir.Colon):
                bounds = (ir.IntLiteral(1), ir.IntLiteral(n), ir.IntLiteral(1))
            elif isinstance(index, ir.Range):
                bounds = (index.start, index.stop, index.step or ir.IntLiteral(1))
            else:
                picks.append([index])
                continue
            if _run_time_range(index, self.r.shapes):
                if given is None or len(given) <= len(size):
                    raise self.refuse(f"a slice of {name!r} whose bounds are not known at translation time, where "
                                      f"its size is not known either (it is read as a value of an array of known "
                                      f"size, or assigned one)", node, name)
                length = given[len(size)]
                size.append(length)
                picks.append([_SliceIndex(index, length, k) for k in range(length)])
                continue
            a, b, by = (_size(e, self.r.shapes) for e in bounds)
            indices = range(a, b + (1 if by > 0 else -1), by) if by else range(0)
            if not indices:
                raise self.refuse(f"an empty slice of {name!r} (a function translated to C takes sizes of at least 1)",
                                  node, name)
            size.append(len(indices))
            picks.append([ir.IntLiteral(k) for k in indices])
        if given is not None and tuple(size) != tuple(given):
            raise self.refuse(f"a slice of {name!r} of size {size} where size {list(given)} is needed", node, name)
        return tuple(size), [ir.Subscript(node.base, tuple(p)) for p in itertools.product(*picks)]

    def array(self, node: ir.Expr) -> bool:
        """Whether ``node`` is an array value (a slice of run-time bounds is, its size given where it is used)."""
        match node:
            case ir.Subscript() if self.run_time(node):
                return True
            case ir.Unary(operand=a):
                return self.array(a)
            case ir.Binary(op=op, lhs=a, rhs=b) if op in _ELEMENTWISE:
                x, y = self.array(a), self.array(b)
                if op != "*" or not (x and y):  # a product of two arrays may be a scalar
                    return x or y
        return bool(self.shape(node))

    def product(self, a: ir.Expr, b: ir.Expr, defined: set[str]) -> list[str]:
        """C of the elements of ``a * b``, a matrix or vector product (of :meth:`shape`'s sizes)."""
        x, y = self.shape(a), self.shape(b)
        left, right = self.values(a, x, defined), self.values(b, y, defined)
        n = y[0]
        columns = math.prod(y[1:])  # 1 for a vector on the right
        return [f"({' + '.join(f'{left[i * n + k]} * {right[k * columns + j]}' for k in range(n))})"
                for i in range(math.prod(x[:-1])) for j in range(columns)]

    def values(self, node: ir.Expr, shape: tuple[int, ...], defined: set[str]) -> list[str]:
        """C expressions of the elements (row-major) of ``node``, an array value of ``shape``."""
        if not shape:
            return [self.expr(node, defined)]
        match node:
            case ir.Array(elements=entries) if len(entries) == shape[0]:
                return [v for e in entries for v in self.values(e, shape[1:], defined)]
            case ir.Matrix(rows=rows) if len(shape) == 2 and len(rows) == shape[0]:
                return [v for row in rows for v in self.values(ir.Array(row), shape[1:], defined)]
            case ir.Ref(name=name) if self.r.shapes.get(name) == shape:
                return [self.read(name, "", str(k), node) for k in range(math.prod(shape))]
            case ir.Subscript() if self.run_time(node):
                return [self.expr(e, defined) for e in self.expand(node, shape)[1]]
            case ir.Subscript() if self.shape(node) == shape:
                return [self.expr(e, defined) for e in self.expand(node)[1]]
            case ir.Unary(op="-" | "+" as op, operand=a):
                return [f"({op}{v})" for v in self.values(a, shape, defined)]
            case ir.Binary(op="*", lhs=a, rhs=b) if self.array(a) and self.array(b) and self.shape(node) == shape:
                return self.product(a, b, defined)
            case ir.Binary(op=op, lhs=a, rhs=b) if op in _ELEMENTWISE:
                c = _C_BINARY[op.lstrip(".")]
                match self.array(a), self.array(b):
                    case True, True if op not in ("*", "/"):  # '*' of two arrays is a matrix product
                        return [f"({x} {c} {y})" for x, y in zip(self.values(a, shape, defined),
                                                                 self.values(b, shape, defined))]
                    case True, False:
                        y = self.expr(b, defined)
                        return [f"({x} {c} {y})" for x in self.values(a, shape, defined)]
                    case False, True if op != "/":  # a scalar divided by an array is './'
                        x = self.expr(a, defined)
                        return [f"({x} {c} {y})" for y in self.values(b, shape, defined)]
        raise self.refuse(f"not translated as an array of size {list(shape)} (supported: array literals, arrays and "
                          f"slices of that size, their element-wise +, -, .*, ./, + - * / with a scalar, and matrix "
                          f"and vector products)", node, _word(node))

    def call(self, call: ir.Call, defined: set[str], targets: list[str | None]) -> str:
        """A call of a C routine as GNU C (a failure returns from the caller); ``[None]``: its first output's value."""
        routine = self.callee(call)
        try:
            args = _arguments(routine, call)
        except ValueError as exc:
            raise self.refuse(str(exc), call, call.name.split(".")[-1]) from None
        if len(targets) > len(routine.returns):
            raise self.refuse(f"{len(targets)} results of {routine.qualified!r}, which has {len(routine.returns)} "
                              f"outputs", call, call.name.split(".")[-1])
        head, passed = [], []
        for name, a in zip(routine.inputs, args):
            if name in routine.shapes:
                array = self.temp("a")
                head.append(f"double {array}[{routine.width(name)}] = "
                            f"{{{', '.join(self.values(a, routine.shapes[name], defined))}}};")
                passed.append(array)
            else:
                passed.append(self.expr(a, defined))
        outs = [f"&gm_o[{routine.slot(k)}]" for k in range(len(routine.outputs))]
        head.append(f"double gm_o[{routine.slot(len(routine.outputs))}]; "
                    f"if ({routine.ident}_body({', '.join([*passed, *outs])}, depth + 1)) return 1;")
        if targets == [None]:
            if not routine.scalar():
                raise self.refuse(f"the first output of {routine.qualified!r} is an array or a record, used where a "
                                  f"scalar is needed", call, call.name.split(".")[-1])
            return f"({{ {' '.join(head)} gm_o[0]; }})"
        for output, target in zip(routine.returns, targets):
            if target is None:
                continue
            ours, theirs = self.r.leaves(target), routine.leaves(output)  # a record's leaves pair by their names
            if [n[len(target):] for n in ours] != [n[len(output):] for n in theirs]:
                raise self.refuse(f"output {output!r} of {routine.qualified!r} and {target!r} differ in their "
                                  f"fields", call, target)
            for mine, leaf in zip(ours, theirs):
                slot = routine.slot(routine.outputs.index(leaf))
                if routine.shapes.get(leaf) != self.r.shapes.get(mine):
                    raise self.refuse(f"output {leaf!r} of {routine.qualified!r} and {mine!r} differ in size",
                                      call, target)
                if mine in self.r.shapes:
                    head.append(f"for (long gm_j = 0; gm_j < {routine.width(leaf)}; gm_j++) {{ "
                                f"{self.names[mine]}[gm_j] = gm_o[{slot} + gm_j]; {self.mask(mine)}[gm_j] = 1; }}")
                else:
                    head.append(f"{self.names[mine]} = gm_o[{slot}];")
        return f"{{ {' '.join(head)} }}"

    # statements ----------------------------------------------------------------------

    def where(self, node: object, word: str) -> str:
        span = _span_in(node)
        file, line = (span.file, span.line) if span else self.found.sources.locate(word, self.r.scope)
        return f"{file}:{line}"

    def target(self, node: ir.Expr) -> str:
        name = node.name if isinstance(node, ir.Ref) else None
        if name is None or set(self.r.leaves(name)) & set(self.r.inputs) or not set(self.r.leaves(name)) <= set(
                self.names):  # a record stands for its leaves
            what = name or type(node).__name__
            raise self.refuse(f"assignment to {what!r} is not supported (only to outputs and locals)", node, what)
        return name

    def record(self, name: str, value: ir.Expr, defined: set[str]) -> str:
        """C assigning record ``name`` from a record variable or a constructor; every field is computed first."""
        try:
            values = self.r.records[name].values(value, repr(name))
        except ValueError as exc:
            raise self.refuse(str(exc), value, name) from None
        head, tail = [], []
        for leaf, v in zip(self.r.leaves(name), values):
            if v is None:
                raise self.refuse(f"the constructor gives no value to {leaf!r}", value, name)
            shape = self.r.shapes.get(leaf, ())
            new = self.temp("t")
            head.append(f"double {new}[{math.prod(shape)}] = {{{', '.join(self.values(v, shape, defined))}}};")
            tail.append(f"for (long gm_j = 0; gm_j < {math.prod(shape)}; gm_j++) {{ {self.names[leaf]}[gm_j] = "
                        f"{new}[gm_j]; {self.mask(leaf)}[gm_j] = 1; }}" if shape else f"{self.names[leaf]} = {new}[0];")
        return f"{{ {' '.join(head + tail)} }}"

    def store(self, name: str, values: list[str]) -> str:
        """C assigning a whole array; every value is computed first (``a := {a[2], a[1]}`` swaps)."""
        new = self.temp("t")
        return (f"{{ double {new}[{len(values)}] = {{{', '.join(values)}}}; "
                f"for (long gm_j = 0; gm_j < {len(values)}; gm_j++) {{ {self.names[name]}[gm_j] = {new}[gm_j]; "
                f"{self.mask(name)}[gm_j] = 1; }} }}")

    def block(self, statements: tuple[ir.Statement, ...], defined: set[str],
              indent: str) -> tuple[list[str], set[str] | None]:
        """C lines of the statements, and the variables assigned after them (None: they never fall through)."""
        lines: list[str] = []
        for s in statements:
            if defined is None:
                break  # after a break or return: never runs
            match s:
                case ir.Assign(target=ir.Subscript(base=base) as target, value=value) if self.array(target):
                    self.target(base)
                    size, elements = self.expand(target, self.shape(value) if self.run_time(target) else None)
                    new = self.temp("t")  # every value is computed first ('v[1:2] := v[2:3]' shifts)
                    lines.append(f"{indent}{{ double {new}[{len(elements)}] = "
                                 f"{{{', '.join(self.values(value, size, defined))}}}; "
                                 + " ".join(self.put(e, f"{new}[{k}]", defined) for k, e in enumerate(elements)) + " }")
                case ir.Assign(target=ir.Subscript(base=base) as target, value=value):
                    self.target(base)
                    lines.append(indent + self.put(target, self.expr(value, defined), defined))
                case ir.Assign(target=ir.Ref(name=name) as target, value=ir.Call() as call) if (
                        (name in self.r.shapes or name in self.r.records) and self.callee(call) is not None):
                    lines.append(indent + self.call(call, defined, [self.target(target)]))  # 'a := f(x)', 'r := f(x)'
                    defined = defined | set(self.r.leaves(name))
                case ir.Assign(target=ir.Ref(name=name) as target, value=value) if name in self.r.records:
                    lines.append(indent + self.record(self.target(target), value, defined))
                    defined = defined | set(self.r.leaves(name))
                case ir.Assign(target=target, value=value):
                    name = self.target(target)
                    if name in self.r.shapes:
                        lines.append(indent + self.store(name, self.values(value, self.r.shapes[name], defined)))
                    else:
                        lines.append(f"{indent}{self.names[name]} = {self.expr(value, defined)};")
                        defined = defined | {name}
                case ir.CallStatement(targets=targets, call=call) if self.callee(call) is not None:
                    names = [self.target(t) if t is not None else None for t in targets]
                    lines.append(indent + self.call(call, defined, names))
                    defined = defined | {leaf for n in names if n for leaf in self.r.leaves(n)}
                case ir.Assert(condition=condition, message=message, level=level):
                    if not isinstance(message, ir.StringLiteral):
                        raise self.refuse("an assert message that is not a string literal is not supported", s,
                                          "assert")
                    kind = level.parts[-1] if isinstance(level, ir.Ref) else "error" if level is None else None
                    if kind not in ("error", "warning"):
                        raise self.refuse("an assert level other than AssertionLevel.error or AssertionLevel.warning "
                                          "is not supported", s, "assert")
                    text = _c_text(f"{self.where(condition, 'assert')}: assert failed in {self.r.qualified}: "
                                   f"{message.value}")
                    # a warning goes on: the runtime logs it, once per site (its string)
                    act = f"return gm_fail({text});" if kind == "error" else f"rt_fn_warning({text});"
                    lines.append(f"{indent}if (!{self.expr(condition, defined)}) {act}")
                case ir.IfStatement(branches=branches, otherwise=otherwise):
                    branches, otherwise = self.live(branches, otherwise)
                    if not branches:  # known at translation time
                        body, defined = self.block(otherwise, defined, indent)
                        lines += body
                        continue
                    after: list[set[str] | None] = []
                    for k, b in enumerate(branches):
                        lines.append(f"{indent}{'if' if k == 0 else '} else if'} ({self.expr(b.condition, defined)}) {{")
                        body, out = self.block(b.body, defined, indent + "    ")
                        lines += body
                        after.append(out)
                    body, out = self.block(otherwise, defined, indent + "    ")
                    lines += [f"{indent}}} else {{", *body, f"{indent}}}"]
                    after.append(out)
                    reached = [a for a in after if a is not None]
                    defined = set.intersection(*reached) if reached else None
                case ir.WhileStatement(condition=condition, body=body):
                    test = self.expr(condition, defined)
                    inner, _ = self.block(body, defined, indent + "        ")
                    message = _c_text(f"{self.where(condition, 'while')}: 'while' loop in {self.r.qualified} did "
                                      f"not end within {WHILE_CAP} iterations")
                    lines += [f"{indent}{{", f"{indent}    long gm_n = 0;",
                              f"{indent}    while ({test}) {{",
                              f"{indent}        if (++gm_n > GM_WHILE_CAP) return gm_fail({message});",
                              *inner, f"{indent}    }}", f"{indent}}}"]
                case ir.ForStatement(index=index, over=ir.Range() as over, body=body):
                    opening, inner = self.ranged(index, over, defined, "for",
                                                 lambda known: self.block(body, known, indent + "        ")[0])
                    lines += [f"{indent}{{", *(f"{indent}    {o}" for o in opening), *inner, f"{indent}    }}",
                              f"{indent}}}"]
                case ir.Break():
                    lines.append(f"{indent}break;")
                    defined = None
                case ir.Return():
                    self.returned(defined, s)
                    lines.append(f"{indent}goto gm_done;")
                    self.returns, defined = True, None
                case _:
                    kind = type(s).__name__
                    raise self.refuse(f"statement {kind} is not supported", s, {"When": "when",
                                                                                "Reinit": "reinit"}.get(kind, kind))
        return lines, defined

    def put(self, element: ir.Subscript, value: str, defined: set[str]) -> str:
        """C assigning the C expression ``value`` to one element of an array (its indices checked)."""
        name = element.base.name
        head, at = self.offset(element, defined)
        return f"{{ {head} {self.names[name]}[{at}] = {value}; {self.mask(name)}[{at}] = 1; }}"

    def live(self, branches: tuple[ir.StatementBranch, ...],
             otherwise: tuple[ir.Statement, ...]) -> tuple[list[ir.StatementBranch], tuple[ir.Statement, ...]]:
        """The branches of an if-statement that may run, and its else part (a branch known to run becomes it)."""
        kept = []
        for b in branches:
            known = _known(b.condition, self.r.shapes)
            if known:
                return kept, b.body
            if known is None:
                kept.append(b)
        return kept, otherwise

    def ranged[T](self, index: str, over: ir.Range, defined: set[str], word: str,
                  inside: Callable[[set[str]], T]) -> tuple[list[str], T]:
        """C opening a loop of ``index`` over ``over`` (a step 0 fails the call), and ``inside`` translated in it.

        ``inside`` gets the variables assigned, the index among them; the caller closes the
        loop's two braces.
        """
        self.counter += 1
        var = f"i{self.counter}_{index}"
        start, stop = self.expr(over.start, defined), self.expr(over.stop, defined)
        by = self.expr(over.step, defined) if over.step is not None else "1.0"
        saved = self.names.get(index)
        self.names[index] = var
        try:
            inner = inside(defined | {index})
        finally:
            self.names.pop(index) if saved is None else self.names.update({index: saved})
        message = _c_text(f"{self.where(over, word)}: '{word}' range with step 0 in {self.r.qualified}")
        return [f"double gm_a = {start}, gm_b = {stop}, gm_s = {by};", f"if (gm_s == 0) return gm_fail({message});",
                f"for (double {var} = gm_a; gm_s > 0 ? {var} <= gm_b : {var} >= gm_b; {var} += gm_s) {{"], inner

    def returned(self, defined: set[str], node: object) -> None:
        missing = [n for n in self.r.outputs if n not in defined and n not in self.r.shapes]  # arrays: masks
        if missing:
            raise self.refuse(f"may end without assigning {missing[0]!r}", node, missing[0])

    @functools.cached_property
    def definition(self) -> str:
        """The C definition of the routine (its body, and the CasADi calling convention)."""
        r = self.r
        depth = _c_text(f"{r.where[0]}:{r.where[1]}: {r.qualified} called deeper than {DEPTH_CAP} levels "
                        f"(recursion that does not end?)")
        lines = [f"static int {r.ident}_body({', '.join([*self.parameters(), 'int depth'])}) {{"]
        lines += [f"    const double *{self.names[n]} = in{k};" if n in r.shapes else f"    double {self.names[n]} = in{k};"
                  for k, n in enumerate(r.inputs)]
        lines += [f"    double {self.names[n]}[{r.width(n)}]; unsigned char {self.mask(n)}[{r.width(n)}] = {{0}};"
                  if n in r.shapes else f"    double {self.names[n]} = NAN;" for n, _ in r.locals]
        lines.append(f"    if (depth > GM_DEPTH_CAP) return gm_fail({depth});")
        defined = set(r.inputs)
        for name, binding in r.locals:
            if binding is not None and name in r.shapes:
                lines.append("    " + self.store(name, self.values(binding, r.shapes[name], defined)))
            elif binding is not None:
                lines.append(f"    {self.names[name]} = {self.expr(binding, defined)};")
                defined.add(name)
        if r.external is not None:
            args = ", ".join(f"({t}){self.names[a]}" for a, t in r.external.args)
            lines.append(f"    {self.names[r.outputs[0]]} = (double){r.external.function}({args});")
        else:
            body, after = self.block(r.body, defined, "    ")
            lines += body
            if after is not None:
                self.returned(after, r.body)
        if self.returns:
            lines.append("gm_done:")
        for k, n in enumerate(r.outputs):
            if n in r.shapes:
                file, line = self.found.sources.locate(n, r.scope)
                unset = _c_text(f"{file}:{line}: {r.qualified} ended without assigning every element of {n!r}")
                lines.append(f"    for (long gm_j = 0; gm_j < {r.width(n)}; gm_j++) {{ if (!{self.mask(n)}[gm_j]) "
                             f"return gm_fail({unset}); out{k}[gm_j] = {self.names[n]}[gm_j]; }}")
            else:
                lines.append(f"    *out{k} = {self.names[n]};")
        lines += ["    return 0;", "}", ""]
        # the external's arguments and results are the scalars, arrays element by element
        unpack, passed, at = [], [], 0
        for k, n in enumerate(r.inputs):
            if n in r.shapes:
                unpack += [f"    double a{k}[{r.width(n)}];",
                           f"    for (int j = 0; j < {r.width(n)}; j++) a{k}[j] = arg[{at} + j] ? arg[{at} + j][0] : 0.0;"]
                passed.append(f"a{k}")
            else:
                passed.append(f"arg[{at}] ? arg[{at}][0] : 0.0")
            at += r.width(n)
        results = r.slot(len(r.outputs))
        passed += [f"&o[{r.slot(k)}]" for k in range(len(r.outputs))]
        lines += [f"int {r.ident}(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem) {{",
                  f"    double o[{results}];",
                  "    (void)iw; (void)w; (void)mem;",
                  *unpack,
                  f"    if ({r.ident}_body({', '.join([*passed, '0'])})) return 1;",
                  f"    for (int k = 0; k < {results}; k++) if (res[k]) res[k][0] = o[k];",
                  "    return 0;", "}",
                  "#ifdef GM_EXPORT",
                  f"casadi_int {r.ident}_n_in(void) {{ return {at}; }}",
                  f"casadi_int {r.ident}_n_out(void) {{ return {results}; }}",
                  "#endif", ""]
        return "\n".join(lines)

    def parameters(self) -> list[str]:
        """The C parameters of the body: inputs (an array as a pointer to its elements), then the outputs."""
        r = self.r
        return ([f"const double *in{k}" if n in r.shapes else f"double in{k}" for k, n in enumerate(r.inputs)]
                + [f"double *out{k}" for k in range(len(r.outputs))])

    def declaration(self) -> str:
        return f"static int {self.r.ident}_body({', '.join([*self.parameters(), 'int depth'])});"


def _word(node: object) -> str:
    """A name written in ``node`` (to locate a refusal when no reference in it has a position)."""
    return next((n.name for n in nodes(node) if isinstance(n, ir.Ref | ir.Call)), type(node).__name__)


# every symbol defined: an external C function nobody defines fails the link, not the load
_GCC = ["gcc", "-shared", "-fPIC", "-O2", "-std=gnu99", "-DGM_EXPORT", "-Wl,--no-undefined"]


def _library(text: str) -> Path:
    """The compiler's own shared library of ``text`` (cached by content and flags, for ``casadi.external``)."""
    folder = Path(tempfile.gettempdir()) / "fmus-cfunctions"
    folder.mkdir(exist_ok=True)
    target = folder / (hashlib.sha1((repr(_GCC) + text).encode()).hexdigest()[:16] + ".so")
    if target.exists():
        return target
    source = folder / f"{target.stem}-{os.getpid()}.c"
    source.write_text(text)
    partial = target.with_suffix(f".{os.getpid()}.part")
    done = subprocess.run([*_GCC, str(source), "-o", str(partial), "-lm"], capture_output=True, text=True,
                          check=False)
    source.unlink()
    if done.returncode != 0:
        raise BuildError(f"C compilation of the functions translated to C failed:\n{done.stderr[-4000:]}")
    os.replace(partial, target)
    return target


def _check_sizes(sources: Sources, routines: list[_Routine], flat: FlatModel) -> None:
    """Refuses a variable given for an array input or output of a C function that is larger than it.

    Before flattening, a variable ``x`` given for an array of size ``n`` became ``x[1]``, ...,
    ``x[n]`` (:func:`_elements`); a missing element is an unknown name to the flattener, but an
    element beyond (``x[n + 1]``, along any dimension) would be dropped without a word: refused.
    An array literal whose last entry is ``x[n]`` of a larger ``x`` is refused too (never wrong).
    """
    names = {v.name for v in flat.variables}
    by_ident = {r.ident: r for r in routines}

    def check(given: ir.Expr, shape: tuple[int, ...], what: str, span: ir.Span | None) -> None:
        last = re.fullmatch(r"(.+)\[([\d,]+)\]", given.name) if isinstance(given, ir.Ref) else None
        if last is None or tuple(int(i) for i in last[2].split(",")) != shape:
            return
        for j in range(len(shape)):
            beyond = ",".join(str(n + (i == j)) for i, n in enumerate(shape))
            if f"{last[1]}[{beyond}]" in names:
                where = (span.file, span.line) if span else sources.locate(last[1], None)
                raise ModelError(f"{last[1]!r} is larger than {what}, of size {list(shape)}", *where)

    bindings = (ir.Equal(ir.Ref((v.name,)), v.binding) for v in flat.variables if v.binding is not None)
    for eq in (*flat.equations, *flat.initial_equations, *bindings):
        for call in (n for n in nodes(eq) if isinstance(n, ir.Call)):
            ident, _, slot = call.name.rpartition("__o")
            r = by_ident.get(ident)
            if r is None:
                continue
            at = 0
            for name in r.inputs:
                at += r.width(name)
                if name in r.shapes:
                    check(call.args[at - 1], r.shapes[name], f"input {name!r} of {r.qualified}", eq.span)
            if isinstance(eq, ir.Equal) and eq.rhs is call:
                k = next(k for k in range(len(r.outputs)) if int(slot) <= r.slot(k + 1))
                if r.outputs[k] in r.shapes and int(slot) == r.slot(k + 1):
                    check(eq.lhs, r.shapes[r.outputs[k]], f"output {r.outputs[k]!r} of {r.qualified}", eq.span)


def c_source(found: CFunctions, flat: FlatModel) -> str:
    """C of every C-translated function the flat model calls; registers their calls for :mod:`fmus.symbolic`.

    Parameters
    ----------
    found : CFunctions
        From :func:`extract`.
    flat : FlatModel
        The flattened model (its equations, bindings, ``when`` clauses and asserts are searched for calls).

    Returns
    -------
    str
        The C source for the FMU (empty when the model calls none).

    Raises
    ------
    ModelError
        A called function (or one it calls) the C emission cannot translate faithfully.
    """
    calls = {n.name for n in nodes((flat.equations, flat.initial_equations, tuple(flat.variables), flat.whens,
                                    flat.asserts)) if isinstance(n, ir.Call)}
    try:
        emitters = found.used(calls)
    except _Refusal as exc:
        raise _located(found.sources, exc) from None
    routines = [e.r for e in emitters]
    if not routines:
        return ""
    _check_sizes(found.sources, routines, flat)
    externals = [r.external for r in routines if r.external is not None]
    user = [*dict.fromkeys(x.code for x in externals if x.code), *dict.fromkeys(x.prototype() for x in externals)]
    text = "\n".join([_PRELUDE, *user, *(e.declaration() for e in emitters), "", *(e.definition for e in emitters)])
    try:
        library = str(_library(text))
    except BuildError as exc:
        for x in externals:
            if re.search(rf"undefined reference to `{re.escape(x.function)}'", str(exc)):
                raise ModelError(f"external C function {x.function!r} is defined nowhere: give its code in "
                                 f"annotation(Include = ...) (the FMU links the C math library only)", *x.where) from None
        raise
    for r in routines:
        function = ca.external(r.ident, library, {"enable_fd": True, "fd_method": "central"})
        for k in range(r.slot(len(r.outputs))):
            register_external(r.call_name(k), function, k)
    return text
