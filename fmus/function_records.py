"""Records inside the functions the front end inlines, restated field by field.

``modelica`` 0.0.205 inlines a function by symbolic execution of its body, keyed by whole
dotted names: a record input ``s`` bound to ``State(p = 1, v = 2)`` leaves ``s.p`` unknown, and
``r := State(...)`` assigns ``r`` but not the ``r.p`` read after it. Here, after
:mod:`fmus.cfunctions` (whose functions have their calls renamed and are left alone), every
function declaring a record component (not an array of records) is rewritten to scalars:

* a record input, output or local ``s`` becomes one component per leaf (``s__p``, nested
  ``s__w__b``), in place, with its binding spread over them; ``s.p`` in the body reads ``s__p``;
* ``r := R(a, b = ...)`` (positional, named, the fields' defaults), ``r := r2`` and ``r := g(x)``
  assign every leaf, the values computed first (through ``__new`` locals where one reads another);
* a call of such a function passes a record argument (a record variable, a constructor call or a
  call of such a function) as its leaves, wherever the call is (model equations, other bodies);
* a record ``g(x)`` returns (its first output) is one call per leaf, of a copy ``g__r__a`` beside
  ``g`` whose first output is that leaf (the front end reads a call's first output).

A record given otherwise, or a whole record in an expression, is refused at the call (only if the
flat model keeps it: :meth:`fmus.cfunctions.CFunctions.refuse`). ``r = f(x)`` in a model is
:mod:`fmus.records`' (one copy of ``f`` per field).
"""

from __future__ import annotations

import dataclasses

from modelica.ir import nodes as ir
from modelica.ir.flatten import FlattenError, Found, Scope, effective

from fmus.cfunctions import CFunctions
from fmus.errors import ModelError
from fmus.exprs import nodes, subexpressions
from fmus.rewrite import map_tree

__all__ = ["record_leaves", "split_function_records"]

Path = tuple[str, ...]
_BUILTIN = frozenset({"Real", "Integer", "Boolean", "String"})


class _Refused(Exception):
    """What cannot be restated, at the node it concerns."""

    def __init__(self, message: str, node: object) -> None:
        super().__init__(message)
        self.node = node


def _resolve(scope: Scope, name: str) -> Found | None:
    try:
        found = scope.resolve(name)
    except (FlattenError, RecursionError):
        return None
    return found if isinstance(found, Found) else None


def _record(scope: Scope, component: ir.Component) -> Found | None:
    """The record class of a scalar ``component`` declared in ``scope``, else None."""
    if component.dimensions or component.type_name in _BUILTIN:
        return None
    found = _resolve(scope, component.type_name)
    return found if found is not None and found.cls.restriction == "record" else None


def _fields(program: ir.Program, record: Found) -> list[tuple[str, ir.Component, Found | None]]:
    """The record's fields in order (inherited first): name, declaration, nested record class."""
    members = effective(record, Scope(program, record.chain)).members
    return [(name, m.component, _record(m.scope, m.component)) for name, m in members.items()
            if m.component.variability != "constant"]


def record_leaves(program: ir.Program, record: Found) -> list[tuple[Path, ir.Component]]:
    """The scalars and arrays a record stands for (nested records' too), in order.

    Parameters
    ----------
    program : modelica.ir.Program
        Where the record's field types are resolved.
    record : modelica.ir.flatten.Found
        The record class.

    Returns
    -------
    list of (tuple of str, modelica.ir.Component)
        Each leaf's path below the record (``("w", "b")`` for ``r.w.b``) and declaration.
    """
    return [(((name,) + path), leaf) for name, c, nested in _fields(program, record)
            for path, leaf in (record_leaves(program, nested) if nested else [((), c)])]


class _Restater:
    """Restates the records of the functions the front end inlines, and the calls of them."""

    def __init__(self, program: ir.Program, found: CFunctions) -> None:
        self.program, self.found = program, found
        self.records: dict[int, dict[str, Found]] = {}  # id(function class) -> its record inputs by name
        self.refusals: dict[int, str] = {}             # id(function class) -> refusal call name
        self.firsts: dict[int, list[str]] = {}         # id(function class) -> the leaves of its first output, a record
        self.copies: dict[tuple[int, str], Found] = {}  # (id(function class), leaf) -> the function, for its copy

    # values ------------------------------------------------------------------------------

    def values(self, value: ir.Expr, record: Found, scope: Scope) -> list[ir.Expr]:
        """``value`` of record type ``record``, one expression per leaf."""
        if isinstance(value, ir.Ref):
            return [ir.Ref((*value.parts, *path), value.span) for path, _ in record_leaves(self.program, record)]
        if isinstance(value, ir.IfExpr):  # a record chosen by a condition: each leaf chosen alike
            return [ir.IfExpr(value.condition, a, b) for a, b in
                    zip(self.values(value.then, record, scope), self.values(value.otherwise, record, scope))]
        made = _resolve(scope, value.name) if isinstance(value, ir.Call) else None
        if made is not None and id(made.cls) in self.refusals:
            return [ir.Call(self.refusals[id(made.cls)], ())] * len(record_leaves(self.program, record))
        if made is not None and id(made.cls) in self.firsts:  # a record a function returns: a copy per leaf
            spread, head = self.spread(value, scope), value.name.rpartition(".")[0]
            for leaf in self.firsts[id(made.cls)]:
                self.copies[(id(made.cls), leaf)] = made
            return [ir.Call(f"{head}.{made.cls.name}__{leaf}" if head else f"{made.cls.name}__{leaf}",
                            spread.args, spread.named) for leaf in self.firsts[id(made.cls)]]
        if made is None or made.cls.restriction != "record":
            raise _Refused(f"a record {record.cls.name} is given here by an expression other than a record "
                           f"variable, a constructor call {record.cls.name}(...), a call of a function the "
                           f"front end inlines or an if-expression of those", value)
        fields = _fields(self.program, made)
        names = [name for name, _, _ in fields]
        if len(value.args) > len(names) or set(dict(value.named)) - set(names):
            raise _Refused(f"record constructor {value.name}() does not fit the fields of {made.cls.name} "
                           f"({', '.join(names)})", value)
        given = {**dict(zip(names, value.args)), **dict(value.named)}
        out: list[ir.Expr] = []
        for name, component, nested in fields:
            v = given.get(name, component.modification.value)
            if v is None or (name not in given and any(isinstance(n, ir.Ref) for n in subexpressions(v))):
                raise _Refused(f"record constructor {value.name}() gives no value to field {name!r}", value)
            out += self.values(v, nested, scope) if nested else [v]
        return out

    # calls -------------------------------------------------------------------------------

    def function(self, scope: Scope, name: str) -> Found | None:
        found = _resolve(scope, name)
        return found if found is not None and found.cls.restriction == "function" else None

    def call(self, call: ir.Call, scope: Scope, where: str) -> ir.Call:
        """``call`` with the record arguments of a restated function given as their leaves (or refused)."""
        try:
            return self.spread(call, scope)
        except (FlattenError, RecursionError) as exc:  # a record the front end cannot read: refused with its words
            return ir.Call(self.refusal(_Refused(str(exc), call), where), ())
        except _Refused as exc:
            return ir.Call(self.refusal(exc, where), ())

    def spread(self, call: ir.Call, scope: Scope) -> ir.Call:
        target = self.function(scope, call.name)
        if target is None or (id(target.cls) not in self.records and id(target.cls) not in self.refusals):
            return call
        if id(target.cls) in self.refusals:
            return ir.Call(self.refusals[id(target.cls)], call.args)
        records = self.records[id(target.cls)]
        inputs = [c.name for c in target.cls.components if c.causality == "input"]
        args = [v for name, a in zip(inputs, call.args)
                for v in (self.values(a, records[name], scope) if name in records else [a])]
        named = []
        for name, a in call.named:
            if name in records:
                named += [("__".join((name, *path)), v) for (path, _), v in
                          zip(record_leaves(self.program, records[name]), self.values(a, records[name], scope))]
            else:
                named.append((name, a))
        return dataclasses.replace(call, args=tuple(args), named=tuple(named))

    def calls(self, node: object, scope: Scope, where: str, rename=lambda n: None) -> object:
        """``node`` with every call restated (:meth:`call`), then ``rename`` applied (innermost first)."""
        def visit(n: object) -> object | None:
            if isinstance(n, ir.Call):
                new = self.call(n, scope, where)
                return dataclasses.replace(new, args=self.calls(new.args, scope, where, rename),
                                           named=self.calls(new.named, scope, where, rename))
            return rename(n)
        return map_tree(node, visit)

    # functions ---------------------------------------------------------------------------

    def restate(self, function: Found, where: str) -> ir.Class:
        """The function with its record components as their leaves (raises _Refused)."""
        cls, scope = function.cls, Scope(self.program, function.chain)
        records = {c.name: r for c in cls.components if (r := _record(scope, c)) is not None}
        leaf_names: dict[Path, str] = {}
        components: list[ir.Component] = []
        for c in cls.components:
            record = records.get(c.name)
            if record is None:
                components.append(c)
                continue
            leaves = record_leaves(self.program, record)
            bound = self.values(c.modification.value, record, scope) if c.modification.value is not None else None
            for k, (path, leaf) in enumerate(leaves):
                leaf_names[(c.name, *path)] = name = "__".join((c.name, *path))
                components.append(dataclasses.replace(
                    leaf, name=name, causality=c.causality, scoping=c.scoping, span=c.span,
                    modification=ir.Modification(value=bound[k] if bound else None)))
        prefixes = {path[:k] for path in leaf_names for k in range(1, len(path))}
        shown = cls.name.split("__")[0]  # records.py's copy 'f__a' is the user's 'f'

        def rename(n: object) -> object | None:
            if not isinstance(n, ir.Ref) or n.parts[0] not in records:
                return None
            if n.parts in leaf_names:
                return ir.Ref((leaf_names[n.parts],), n.span)
            what = "a whole record" if n.parts in prefixes else "no field of the record"
            raise _Refused(f"{n.name} is {what} in an expression of function {shown}, which the front end "
                           f"inlines (a record is read field by field there)", n)

        def statements(body: tuple) -> tuple:
            out: list = []
            for s in body:
                match s:
                    case ir.Assign(target=ir.Ref(parts=parts) as target) if parts in prefixes or (
                            len(parts) == 1 and parts[0] in records):
                        out += assign(target, s.value)
                    case ir.IfStatement(branches=branches, otherwise=otherwise):
                        out.append(ir.IfStatement(
                            tuple(ir.StatementBranch(self.calls(b.condition, scope, where, rename), statements(b.body))
                                  for b in branches), statements(otherwise)))
                    case ir.ForStatement(over=over, body=inner) | ir.WhileStatement(condition=over, body=inner):
                        field = "over" if isinstance(s, ir.ForStatement) else "condition"
                        out.append(dataclasses.replace(s, **{field: self.calls(over, scope, where, rename),
                                                             "body": statements(inner)}))
                    case _:
                        out.append(self.calls(s, scope, where, rename))
            return tuple(out)

        def assign(target: ir.Ref, value: ir.Expr) -> list[ir.Statement]:
            record = records[target.parts[0]]
            for part in target.parts[1:]:
                record = next((nested for name, _, nested in _fields(self.program, record) if name == part), None)
                if record is None:
                    raise _Refused(f"{target.name} is no record of function {shown}", target)
            names = [leaf_names[(*target.parts, *path)] for path, _ in record_leaves(self.program, record)]
            values = [self.calls(v, scope, where, rename) for v in self.values(value, record, scope)]
            read = {n.parts[0] for v in values for n in nodes(v) if isinstance(n, ir.Ref) and len(n.parts) == 1}
            if not read & set(names):
                return [ir.Assign(ir.Ref((n,)), v) for n, v in zip(names, values)]
            # 'r := R(r.b, r.a)': every value first, through fresh locals
            declared = {c.name: c for c in components}
            components.extend(dataclasses.replace(declared[n], name=f"{n}__new", causality="none",
                                                  scoping="protected", modification=ir.Modification())
                              for n in names)
            return ([ir.Assign(ir.Ref((f"{n}__new",)), v) for n, v in zip(names, values)]
                    + [ir.Assign(ir.Ref((n,)), ir.Ref((f"{n}__new",))) for n in names])

        algorithms = tuple(statements(section) for section in cls.algorithms)
        unique = {c.name: c for c in components}
        return dataclasses.replace(cls, components=tuple(unique.values()), algorithms=algorithms)

    # the program -------------------------------------------------------------------------

    def refusal(self, exc: _Refused, scope: str) -> str:
        span = next((n.span for n in nodes(exc.node) if isinstance(n, ir.Ref) and n.span is not None), None)
        word = exc.node.name.split(".")[-1] if isinstance(exc.node, ir.Call | ir.Ref) else scope.split(".")[-1]
        where = (span.file, span.line) if span is not None else self.found.sources.locate(word, scope)
        return self.found.refuse(ModelError(str(exc), *where))


def split_function_records(program: ir.Program, found: CFunctions) -> ir.Program:
    """The program with the record components of inlined functions written as their fields.

    Parameters
    ----------
    program : modelica.ir.Program
        The program after :func:`fmus.cfunctions.extract` (the calls of C functions renamed).
    found : fmus.cfunctions.CFunctions
        For refusals raised only if the flat model calls what is refused.

    Returns
    -------
    modelica.ir.Program
        Each function the front end inlines with record components restated (see the module
        docstring), and the calls of them with their record arguments spread over the leaves.
    """
    restater = _Restater(program, found)
    functions: list[tuple[Found, str]] = []

    def collect(cls: ir.Class, chain: tuple[ir.Class, ...], path: str) -> None:
        for inner in cls.classes:
            collect(inner, (inner, *chain), f"{path}.{inner.name}")
        if cls.restriction == "function" and path not in found.by_class:
            scope = Scope(program, chain)
            records = {c.name: r for c in cls.components if (r := _record(scope, c)) is not None}
            try:
                leaves = {name: record_leaves(program, r) for name, r in records.items()}
            except (FlattenError, RecursionError):
                return  # left to the front end, which refuses it if the model uses it
            if records and not cls.extends:
                restater.records[id(cls)] = {c.name: records[c.name] for c in cls.components
                                             if c.name in records and c.causality == "input"}
                first = next((c for c in cls.components if c.causality == "output"), None)
                if first is not None and first.name in records:
                    restater.firsts[id(cls)] = ["__".join((first.name, *path)) for path, _ in leaves[first.name]]
                functions.append((Found(cls, chain), path))

    for c in program.classes:
        collect(c, (c,), c.name)
    restated: dict[int, ir.Class] = {}
    refused = -1
    while refused != len(restater.refusals):  # again once a refusal is known: its callers' bodies carry it
        refused, restated = len(restater.refusals), {}
        for function, path in functions:
            if id(function.cls) in restater.refusals:
                continue
            try:
                restated[id(function.cls)] = restater.restate(function, path)
            except (_Refused, FlattenError, RecursionError) as exc:
                del restater.records[id(function.cls)]
                restater.refusals[id(function.cls)] = restater.refusal(
                    exc if isinstance(exc, _Refused) else _Refused(str(exc), function.cls.components), path)
    if not restated and not restater.refusals:
        return program

    def rebuild(cls: ir.Class, chain: tuple[ir.Class, ...], path: str) -> ir.Class:
        classes = tuple(rebuild(c, (c, *chain), f"{path}.{c.name}") for c in cls.classes)
        scope = Scope(program, chain)
        if id(cls) in restated:  # its calls restated with its body
            return dataclasses.replace(restated[id(cls)], classes=classes)
        return dataclasses.replace(cls, classes=classes, equations=restater.calls(cls.equations, scope, path),
                                   algorithms=restater.calls(cls.algorithms, scope, path),
                                   initial_equations=restater.calls(cls.initial_equations, scope, path))

    top = tuple(rebuild(c, (c,), c.name) for c in program.classes)
    # the copies 'f__r__a' of a function whose first output is a record: its leaf 'r__a' first, the value of a call
    copies: dict[int | None, list[ir.Class]] = {}
    for (key, leaf), function in restater.copies.items():
        if key in restated:
            cls = restated[key]
            wanted = next(c for c in cls.components if c.name == leaf)
            copies.setdefault(id(function.chain[1]) if len(function.chain) > 1 else None, []).append(
                dataclasses.replace(cls, name=f"{cls.name}__{leaf}",
                                    components=(wanted, *(c for c in cls.components if c is not wanted))))

    def place(cls: ir.Class, original: ir.Class) -> ir.Class:
        classes = tuple(place(c, o) for c, o in zip(cls.classes, original.classes))
        return dataclasses.replace(cls, classes=classes + tuple(copies.get(id(original), ())))

    return ir.Program(tuple(place(c, o) for c, o in zip(top, program.classes)) + tuple(copies.get(None, ())))
