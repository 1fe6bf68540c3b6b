"""Record constructors and record equations, restated field by field before flattening.

``modelica`` 0.0.205 flattens a record component into its fields but knows no record
equation: ``r = R(time, 3)`` reaches it as a call of an unknown function, ``r2 = r1`` as
an equation between two names no variable has, and ``r = f(x)`` with a function returning
a record fails because the function's output is assigned field by field. Here, in every
model class:

* ``r = R(a, b = ...)`` becomes ``r.a = a; r.b = ...`` (positional, then named arguments,
  then the fields' defaults);
* ``r2 = r1`` becomes ``r2.a = r1.a; r2.b = r1.b``;
* ``r = f(x)`` becomes ``r.a = f__a(x); r.b = f__b(x)``, where ``f__a`` is a copy of ``f``
  beside it whose record output is a protected local and whose one output is ``r.a`` (a nested
  record's leaves likewise: ``r.w.b = f__w__b(x)``).

Nested records are split recursively. Names resolve as the front end resolves them. A
constructor with an unknown field or too many arguments is refused, in the model being built.
"""

from __future__ import annotations

import dataclasses

from modelica.ir import nodes as ir
from modelica.ir.flatten import FlattenError, Found, Scope, effective

from fmus.errors import ModelError
from fmus.exprs import subexpressions
from fmus.function_records import record_leaves

__all__ = ["split_records"]

Path = tuple[str, ...]
_BUILTIN = frozenset({"Real", "Integer", "Boolean", "String"})


def _found(scope: Scope, name: str) -> Found | None:
    try:
        found = scope.resolve(name)
    except (FlattenError, RecursionError):
        return None
    return found if isinstance(found, Found) else None


def _fields(record: Found, program: ir.Program) -> list[tuple[str, ir.Component]] | None:
    """The record's fields in declaration order (inherited first), or None if it cannot be read."""
    try:
        members = effective(record, Scope(program, record.chain)).members
    except (FlattenError, RecursionError):
        return None
    return [(name, m.component) for name, m in members.items() if m.component.variability != "constant"]


class _Splitter:
    """Splits the record equations of one class."""

    def __init__(self, program: ir.Program, chain: tuple[ir.Class, ...], strict: bool,
                 functions: dict[tuple[Path, str], ir.Class]) -> None:
        self.program, self.scope, self.strict, self.functions = program, Scope(program, chain), strict, functions
        self.chain = chain

    def record_of(self, ref: ir.Expr) -> Found | None:
        """The record class of a reference to a record component, else None."""
        if not isinstance(ref, ir.Ref):
            return None
        found, scope = Found(self.chain[0], self.chain), self.scope
        for part in ref.parts:
            try:
                members = effective(found, Scope(self.program, found.chain)).members
            except (FlattenError, RecursionError):
                return None
            member = members.get(part)
            if member is None or member.component.dimensions or member.component.type_name in _BUILTIN:
                return None
            found = _found(member.scope, member.component.type_name)
            if found is None:
                return None
        return found if found.cls.restriction == "record" else None

    def split(self, eq: ir.Equal) -> list[ir.Equal]:
        lhs, rhs = eq.lhs, eq.rhs
        if self.record_of(rhs) is not None and self.record_of(lhs) is None and isinstance(lhs, ir.Call):
            lhs, rhs = rhs, lhs
        record = self.record_of(lhs)
        if record is None:
            return [eq]
        fields = _fields(record, self.program)
        if fields is None:
            return [eq]
        if isinstance(rhs, ir.Ref) and self.record_of(rhs) is not None:
            values = {name: ir.Ref((*rhs.parts, name)) for name, _ in fields}
        elif isinstance(rhs, ir.Call) and (made := _found(self.scope, rhs.name)) is not None:
            if made.cls.restriction == "record":
                values = self.constructor(rhs, made, fields, eq)
            elif made.cls.restriction == "function":
                leaves = self.leaf_calls(rhs, made, record)
                return [eq] if leaves is None else [ir.Equal(ir.Ref((*lhs.parts, *path)), call, eq.span)
                                                    for path, call in leaves]
            else:
                return [eq]
            if values is None:
                return [eq]
        else:
            return [eq]
        out: list[ir.Equal] = []
        for name, _ in fields:
            out.extend(self.split(ir.Equal(ir.Ref((*lhs.parts, name)), values[name], eq.span)))
        return out

    def constructor(self, call: ir.Call, record: Found, fields, eq: ir.Equal) -> dict[str, ir.Expr] | None:
        names = [name for name, _ in fields]
        values: dict[str, ir.Expr] = {}
        if len(call.args) > len(names):
            return self.refuse(f"record constructor {call.name}() takes {len(names)} argument(s), not "
                               f"{len(call.args)}", eq)
        values.update(zip(names, call.args))
        for name, value in call.named:
            if name not in names:
                return self.refuse(f"record constructor {call.name}() has no field named {name!r} (its fields: "
                                   f"{', '.join(names)})", eq)
            values[name] = value
        for name, component in fields:
            if name not in values:
                default = component.modification.value
                if default is None or any(isinstance(n, ir.Ref) for n in subexpressions(default)):
                    return self.refuse(f"record constructor {call.name}() gives no value to field {name!r}", eq)
                values[name] = default
        return values

    def leaf_calls(self, call: ir.Call, function: Found, record: Found) -> list[tuple[Path, ir.Call]] | None:
        """``call`` of a function returning a record, as a call per leaf (path below the record) of a copy."""
        outputs = [c for c in function.cls.components if c.causality == "output"]
        if len(outputs) != 1 or function.cls.extends:
            return None
        out = outputs[0]
        package = tuple(c.name for c in reversed(function.chain[1:]))
        head = call.name.rsplit(".", 1)
        calls = []
        for path, component in record_leaves(self.program, record):
            name = "__".join(path)
            copy_name = f"{function.cls.name}__{name}"
            if (package, copy_name) not in self.functions:
                local = dataclasses.replace(out, causality="none", scoping="protected")
                result = dataclasses.replace(component, name=f"{name}__", causality="output",
                                             modification=ir.Modification())
                body = tuple(section for section in function.cls.algorithms)
                last = (ir.Assign(ir.Ref((f"{name}__",)), ir.Ref((out.name, *path))),)
                self.functions[(package, copy_name)] = dataclasses.replace(
                    function.cls, name=copy_name,
                    components=tuple(local if c is out else c for c in function.cls.components) + (result,),
                    algorithms=(*body[:-1], (body[-1] if body else ()) + last))
            calls.append((path, ir.Call(f"{head[0]}.{copy_name}" if len(head) == 2 else copy_name, call.args,
                                        call.named)))
        return calls

    def refuse(self, message: str, eq: ir.Equal) -> None:
        if self.strict:
            span = eq.span
            raise ModelError(message, *((span.file, span.line) if span is not None else ("<unknown>", 0)))
        return None

    def equations(self, equations: tuple[ir.Equation, ...]) -> tuple[ir.Equation, ...]:
        out: list[ir.Equation] = []
        for eq in equations:
            match eq:
                case ir.Equal():
                    out.extend(self.split(eq))
                case ir.ForEquation(body=body):
                    out.append(dataclasses.replace(eq, body=self.equations(body)))
                case _:
                    out.append(eq)
        return tuple(out)


def split_records(program: ir.Program, model: str) -> ir.Program:
    """The program with record constructors and record equations written field by field.

    Parameters
    ----------
    program : modelica.ir.Program
        The parsed sources.
    model : str
        The model being built: only there is a bad constructor refused (elsewhere it is left
        to the front end, which refuses it if the class is used).

    Raises
    ------
    ModelError
        A record constructor with an unknown field, too many arguments, or a field left
        without a value; at the equation's line.
    """
    functions: dict[tuple[Path, str], ir.Class] = {}

    def visit(cls: ir.Class, chain: tuple[ir.Class, ...], path: Path) -> ir.Class:
        classes = tuple(visit(c, (c, *chain), (*path, c.name)) for c in cls.classes)
        if cls.restriction in ("function", "record", "package", "type", "connector"):
            return dataclasses.replace(cls, classes=classes)
        splitter = _Splitter(program, chain, ".".join(path) == model, functions)
        return dataclasses.replace(cls, classes=classes, equations=splitter.equations(cls.equations))

    top = tuple(visit(c, (c,), (c.name,)) for c in program.classes)
    if not functions:
        return ir.Program(top)

    def place(cls: ir.Class, path: Path) -> ir.Class:
        extra = tuple(f for (package, _), f in functions.items() if package == path)
        return dataclasses.replace(cls, classes=tuple(place(c, (*path, c.name)) for c in cls.classes) + extra)

    return ir.Program(tuple(place(c, (c.name,)) for c in top)
                      + tuple(f for (package, _), f in functions.items() if package == ()))
