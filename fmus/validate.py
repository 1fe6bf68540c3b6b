"""Rules the front end does not enforce, checked on the flat model before anything uses it.

``modelica`` 0.0.205 flattens some invalid models without a word: a reference to a member
a connector does not have, a Boolean equated to a Real, an equation that only constrains
parameters, a String where a number belongs. Each would become a wrong FMU or a Python
traceback further down; here each is refused with ``file:line``.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterator

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel
from modelica.lang import unparse_expr

from fmus.arrays import integer, integer_constants
from fmus.calls import check_calls, check_function_body
from fmus.errors import ModelError
from fmus.protected import ProtectedLines, check_access
from fmus.exprs import nodes, subexpressions
from fmus.source import Sources, shipped_msl_hint
from fmus.symbolic import SUPPORTED_CALLS, is_external

__all__ = ["expression_type", "validate"]

_NUMERIC = frozenset({"Real", "Integer"})
_ARITHMETIC = frozenset({"+", "-", "*", "/", "^", ".*", "./", ".^"})
_RELATIONS = frozenset({"<", "<=", ">", ">=", "==", "<>"})
_REAL_CALLS = frozenset({"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp",
                         "log", "log10", "sqrt", "der", "floor", "ceil", "delay", "homotopy",
                         "semiLinear"})
_BOOLEAN_CALLS = frozenset({"edge", "change", "initial", "terminal", "sample"})
_PASS_CALLS = frozenset({"noEvent", "pre", "abs", "sign", "min", "max", "smooth"})
_INTEGER_CALLS = frozenset({"integer", "div", "mod", "rem"})


# Built-in operators and functions with a fixed number of arguments (min, max arguments).
_ARITY = {name: (1, 1) for name in ("der", "pre", "edge", "change", "noEvent", "sin", "cos", "tan", "asin", "acos",
                                     "atan", "sinh", "cosh", "tanh", "exp", "log", "log10", "sqrt", "abs", "sign",
                                     "floor", "ceil", "integer")}
_ARITY.update({"initial": (0, 0), "terminal": (0, 0), "atan2": (2, 2), "div": (2, 2), "mod": (2, 2), "rem": (2, 2),
               "smooth": (2, 2), "homotopy": (2, 2), "sample": (2, 2), "delay": (2, 3), "min": (1, 2),
               "max": (1, 2), "semiLinear": (3, 3)})


# What may be left of calls after flattening: operators we translate (symbolic.py) and event operators.
_KNOWN_CALLS = SUPPORTED_CALLS | {"pre", "edge", "change", "initial", "terminal", "sample", "delay"}


class _Located(Exception):
    def __init__(self, message: str) -> None:
        super().__init__(message)


def _refs(node: ir.Expr) -> Iterator[ir.Ref]:
    return (n for n in subexpressions(node) if isinstance(n, ir.Ref))


def _calls(node: ir.Expr) -> Iterator[ir.Call]:
    return (n for n in subexpressions(node) if isinstance(n, ir.Call))


def _type(node: ir.Expr, types: dict[str, str]) -> str | None:
    """Base type of an expression (Real, Integer, Boolean, String), None when we cannot tell.

    Raises :class:`_Located` on a type error, with a sentence naming the sub-expression.
    """
    def numeric(part: ir.Expr, what: str) -> str | None:
        kind = _type(part, types)
        if kind is not None and kind not in _NUMERIC:
            raise _Located(f"type error: {what} needs a number, but '{unparse_expr(part)[:80]}' is {kind}")
        return kind

    def boolean(part: ir.Expr, what: str) -> None:
        kind = _type(part, types)
        if kind is not None and kind != "Boolean":
            raise _Located(f"type error: {what} needs a Boolean, but '{unparse_expr(part)[:80]}' is {kind}")

    if isinstance(node, ir.Call) and node.name in _ARITY:
        low, high = _ARITY[node.name]
        if not low <= len(node.args) <= high:
            wanted = str(low) if low == high else f"{low} to {high}"
            raise _Located(f"{node.name}() takes {wanted} argument(s), not {len(node.args)}: "
                           f"'{unparse_expr(node)[:80]}'")
    if isinstance(node, ir.Call) and node.name == "der" and node.args:
        kind = _type(node.args[0], types)
        if kind in ("Integer", "Boolean", "String"):
            raise _Located(f"type error: der() of the {kind} '{unparse_expr(node.args[0])[:60]}'; only a Real has a "
                           f"derivative")
    match node:
        case ir.Ref():
            return "Real" if node.name == "time" else types.get(node.name)
        case ir.RealLiteral():
            return "Real"
        case ir.IntLiteral():
            return "Integer"
        case ir.BoolLiteral():
            return "Boolean"
        case ir.StringLiteral():
            return "String"
        case ir.Binary(op=op, lhs=a, rhs=b) if op in _ARITHMETIC:
            ka, kb = numeric(a, f"'{op}'"), numeric(b, f"'{op}'")
            if ka == kb == "Integer" and op not in ("/", "./", "^", ".^"):
                return "Integer"
            return "Real"
        case ir.Binary(op=op, lhs=a, rhs=b) if op in _RELATIONS:
            ka, kb = _type(a, types), _type(b, types)
            if ka and kb and (ka in _NUMERIC) != (kb in _NUMERIC):
                raise _Located(f"type error: '{op}' compares {ka} '{unparse_expr(a)[:60]}' with {kb} "
                               f"'{unparse_expr(b)[:60]}'")
            return "Boolean"
        case ir.Binary(op=op, lhs=a, rhs=b):  # and, or
            boolean(a, f"'{op}'")
            boolean(b, f"'{op}'")
            return "Boolean"
        case ir.Unary(op="not", operand=a):
            boolean(a, "'not'")
            return "Boolean"
        case ir.Unary(operand=a):
            return numeric(a, "a sign")
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            boolean(c, "the condition of an if-expression")
            ka, kb = _type(a, types), _type(b, types)
            if ka and kb and (ka in _NUMERIC) != (kb in _NUMERIC):
                raise _Located(f"type error: the branches of an if-expression are {ka} and {kb}")
            return "Real" if "Real" in (ka, kb) else ka or kb
        case ir.Call(name=name, args=args) if name in _REAL_CALLS:
            for a in args:
                numeric(a, f"{name}()")
            return "Real"
        case ir.Call(name=name, args=args) if name in _INTEGER_CALLS:
            kinds = [numeric(a, f"{name}()") for a in args]
            return "Integer" if name == "integer" or all(k == "Integer" for k in kinds) else "Real"
        case ir.Call(name=name) if name in _BOOLEAN_CALLS:
            return "Boolean"
        case ir.Call(name=name, args=args) if name in _PASS_CALLS and args:
            kinds = [_type(a, types) for a in args]
            return "Real" if "Real" in kinds else kinds[0]
        case _:
            return None


def expression_type(node: ir.Expr, types: dict[str, str]) -> str | None:
    """``Real``, ``Integer``, ``Boolean`` or ``String`` of a flat expression (variable name -> type), None if unknown."""
    try:
        return _type(node, types)
    except _Located:
        return None


def _compatible(a: str | None, b: str | None) -> bool:
    return a is None or b is None or a == b or (a in _NUMERIC and b in _NUMERIC)


def _nearest(name: str, known: list[str]) -> str:
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def validate(flat: FlatModel, sources: Sources, model: str) -> None:
    """Refuse what the front end let through: unknown names, type errors, equations on parameters.

    Raises
    ------
    ModelError
        With the ``file:line`` of the equation or declaration at fault.
    """
    types = {v.name: v.base_type for v in flat.variables}
    constant = {v.name for v in flat.variables if v.is_constant}
    known = sorted(types) + ["time"]

    def where(node: object, word: str) -> tuple[str, int]:
        span = getattr(node, "span", None)
        return (span.file, span.line) if span is not None else sources.locate(word, model)

    for v in flat.variables:
        if v.variability == "constant" and v.binding is None:
            raise ModelError(f"constant {v.name!r} has no value: a constant must be given one where it is declared "
                             f"or modified", *sources.locate(v.name, model))
        for attribute, expr in (("binding", v.binding), ("start", v.start)):
            if expr is None:
                continue
            kind = _type(expr, types) if not isinstance(expr, ir.Array) else None
            if not _compatible(v.base_type, kind) or (v.base_type == "Integer" and kind == "Real"):
                file, line = sources.locate(v.name, model)
                what = "is bound to" if attribute == "binding" else "has a start value"
                raise ModelError(f"type error: {v.base_type} {v.name!r} {what} {kind} "
                                 f"'{unparse_expr(expr)[:80]}'", file, line)

    for eq in (*flat.equations, *flat.initial_equations):
        for call in (*_calls(eq.lhs), *_calls(eq.rhs)):
            if call.name == "delay" and any(eq is e for e in flat.initial_equations):
                raise ModelError("delay() in an initial equation is not supported", *where(eq, call.name))
            if call.name not in _KNOWN_CALLS and not is_external(call.name):
                file, line = where(eq, call.name)
                raise ModelError(f"function {call.name!r} is not supported (the front end neither knows nor "
                                 f"inlines it){shipped_msl_hint(call.name)}", file, line)
        for ref in (*_refs(eq.lhs), *_refs(eq.rhs)):
            if ref.name not in types and ref.name != "time":
                file, line = where(eq, ref.name)
                raise ModelError(f"unknown name {ref.name!r} in an equation{_nearest(ref.name, known)}", file, line)
        try:
            ka, kb = _type(eq.lhs, types), _type(eq.rhs, types)
        except _Located as exc:
            file, line = where(eq, next((r.name for r in _refs(eq.lhs)), model))
            raise ModelError(str(exc), file, line) from None
        # `k = 2.5` with an Integer k; `y = k` with a Real y is Integer-to-Real conversion, legal
        integer_from_real = isinstance(eq.lhs, ir.Ref) and types.get(eq.lhs.name) == "Integer" and kb == "Real"
        if not _compatible(ka, kb) or integer_from_real:
            file, line = where(eq, next((r.name for r in _refs(eq.lhs)), model))
            raise ModelError(f"type error: the equation '{unparse_expr(eq.lhs)[:60]} = {unparse_expr(eq.rhs)[:60]}' "
                             f"equates {ka} with {kb}", file, line)

    for a in flat.asserts:
        try:
            kind = _type(a.condition, types)
        except _Located as exc:
            raise ModelError(str(exc), *where(a, "assert")) from None
        if kind is not None and kind != "Boolean":
            raise ModelError(f"type error: the condition of an assert must be Boolean, but "
                             f"'{unparse_expr(a.condition)[:80]}' is {kind}", *where(a, "assert"))

    given = {v.name for v in flat.variables if v.causality == "input" and not v.is_constant}
    for eq in flat.equations:
        read = {r.name for r in (*_refs(eq.lhs), *_refs(eq.rhs))} - {"time"}
        if read and read <= constant:
            file, line = where(eq, sorted(read)[0])
            raise ModelError(f"the equation '{unparse_expr(eq.lhs)[:60]} = {unparse_expr(eq.rhs)[:60]}' has only "
                             f"parameters and constants in it: a parameter cannot be given an equation "
                             f"(set its value in the declaration)", file, line)
        if read and read <= constant | given and read & given:
            file, line = where(eq, sorted(read & given)[0])
            raise ModelError(f"the equation '{unparse_expr(eq.lhs)[:60]} = {unparse_expr(eq.rhs)[:60]}' has no "
                             f"unknown: {sorted(read & given)[0]!r} is an input, given from outside, not computed",
                             file, line)


# Which restrictions a class may extend (specification 7.1.3).
_MAY_EXTEND = {
    "model": {"model", "block", "record"}, "block": {"block", "record"}, "record": {"record"},
    "connector": {"connector", "record", "type"}, "type": {"type"}, "function": {"function"},
    "package": {"package"},
}


def check_classes(program: ir.Program, sources: Sources, model: str) -> set[int]:
    """Rules on the class definitions ``model`` uses: duplicate names, legal ``extends``, prefixes,
    partial classes instantiated, protected elements reached from outside, calls that do not fit
    their function, functions assigning their inputs, array values longer than declared (the front end refuses shorter ones).

    Walks the model, the classes of its components and its base classes, transitively;
    functions with an equation section are refused wherever they are in the sources.
    Returns the ``id()`` of every class walked.

    Raises
    ------
    ModelError
        With the ``file:line`` of the declaration at fault.
    """
    from modelica.ir.flatten import FlattenError, Found, Scope, effective

    def modified(target: Found, scope: Scope, mod: ir.Modification, what: str, where: tuple[str, int]) -> None:
        """Every name a modification sets must be an element of the class it modifies."""
        if target.cls.restriction == "type" or not mod.entries:
            return
        try:
            declared = effective(target, scope).members
        except (FlattenError, RecursionError):
            return
        members = set(declared)
        for name, entry in mod.entries.items():
            if name in declared and final(declared[name].component):
                raise ModelError(f"{what} modifies {name!r}, which {target.cls.name} declares final", *where)
            if name not in members and not isinstance(entry.redeclare, ir.Class):
                raise ModelError(f"{what} modifies {name!r}, which {target.cls.name} does not have"
                                 f"{_nearest(name, sorted(members))}", *where)

    def final(component: ir.Component) -> bool:
        """Whether the declaration is written ``final`` (the parser drops the prefix: read the line)."""
        span = component.span
        text = sources.texts.get(span.file, "") if span is not None else ""
        lines = text.splitlines()
        if span is None or not 0 < span.line <= len(lines):
            return False
        head = lines[span.line - 1][: max(span.column - 1, 0)]
        return bool(re.search(r"\bfinal\b", head))

    def at(component: ir.Component, qualified: str) -> tuple[str, int]:
        span = getattr(component, "span", None)
        return (span.file, span.line) if span is not None else sources.locate(component.name, qualified)

    def function(scope: Scope, name: str) -> ir.Class | None:
        """The function a call names, its body checked the first time (only the functions the model calls)."""
        found = resolve(scope, name)
        if found is None or found.cls.restriction != "function":
            return None
        if id(found.cls) not in bodies:
            bodies.add(id(found.cls))
            qualified = ".".join(c.name for c in reversed(found.chain))
            check_function_body(found.cls, qualified, lambda word: sources.search(
                re.compile(rf"(?<![\w.]){re.escape(word)}\b[^;=]*:="), qualified) or sources.locate(word, qualified))
        return found.cls

    def members(scope: Scope, component: ir.Component) -> dict[str, ir.Component] | None:
        used = resolve(scope, component.type_name)
        try:
            return {n: m.component for n, m in effective(used, scope).members.items()} if used else None
        except (FlattenError, RecursionError):
            return None

    def resolve(scope: Scope, name: str) -> Found | None:
        try:
            found = scope.resolve(name)
        except (FlattenError, RecursionError):
            return None  # the front end reports failed lookups with their own message
        return found if isinstance(found, Found) else None

    def check(found: Found, qualified: str) -> list[tuple[Found, str]]:
        cls, scope = found.cls, Scope(program, found.chain)
        seen: set[str] = set()
        for component in cls.components:
            if component.name in seen or any(c.name == component.name for c in cls.classes):
                raise ModelError(f"{qualified} declares {component.name!r} twice", *at(component, qualified))
            seen.add(component.name)
            if component.connector != "none" and cls.restriction != "connector":
                raise ModelError(f"'{component.connector}' is a prefix for connector members only, and "
                                 f"{qualified} is a {cls.restriction}", *at(component, qualified))
            if cls.restriction == "record" and (component.causality != "none" or component.scoping != "none"):
                prefix = component.causality if component.causality != "none" else component.scoping
                raise ModelError(f"a record component cannot be '{prefix}' ({qualified}.{component.name})",
                                 *at(component, qualified))
        reached = []
        for base in cls.extends:
            parent = resolve(scope, base.type_name)
            if parent is None:
                continue
            allowed = _MAY_EXTEND.get(cls.restriction)
            if allowed is not None and parent.cls.restriction not in allowed:
                raise ModelError(f"a {cls.restriction} cannot extend the {parent.cls.restriction} "
                                 f"{base.type_name!r} ({qualified})", *sources.locate(base.type_name, qualified))
            for name, entry in base.modification.entries.items():
                if isinstance(entry.redeclare, ir.Class) and not any(c.name == name and c.replaceable
                                                                      for c in parent.cls.classes):
                    raise ModelError(f"'redeclare {entry.redeclare.restriction} {name}': {base.type_name} has no "
                                     f"replaceable class {name!r}", *sources.locate(base.type_name, qualified))
                if isinstance(entry.redeclare, ir.Class):  # not restated by fmus.redeclare: the base class would stay
                    raise ModelError(f"'redeclare {entry.redeclare.restriction} {name}' in an extends modifier is not "
                                     f"supported yet (the front end would keep the original class); redeclare it "
                                     f"on a component instead", *sources.locate(base.type_name, qualified))
            modified(parent, scope, base.modification, f"extends {base.type_name}",
                     sources.locate(base.type_name, qualified))
            reached.append((parent, base.type_name))
        check_access(cls, qualified, lambda component: members(scope, component), protected)
        check_calls(cls, lambda name: function(scope, name),
                    lambda item, word: at(item, qualified) if isinstance(item, ir.Component) else
                    (item.span.file, item.span.line) if getattr(item, "span", None) else sources.locate(word, qualified))
        ints = integer_constants(cls, qualified == model)
        for eq in (*cls.equations, *cls.initial_equations):  # not inside a when: a when's body is its own node
            if isinstance(eq, ir.CallEquation) and eq.call.name in ("reinit", "terminate") and not eq.targets:
                raise ModelError(f"{eq.call.name}() is allowed only in the body of a 'when'",
                                 *sources.locate(eq.call.name, qualified))
        for component in cls.components:
            used = resolve(scope, component.type_name)
            if used is not None:
                if used.cls.restriction in ("package", "function"):
                    raise ModelError(f"{qualified}.{component.name} is declared of the {used.cls.restriction} "
                                     f"{component.type_name!r}, which is not a class of components",
                                     *at(component, qualified))
                if used.cls.partial and not component.replaceable:
                    raise ModelError(f"{qualified}.{component.name} is of the partial class {component.type_name!r}, "
                                     f"which cannot be instantiated", *at(component, qualified))
                modified(used, scope, component.modification, f"{qualified}.{component.name}", at(component, qualified))
                reached.append((used, component.type_name))
            value = component.modification.value
            if component.dimensions and isinstance(value, ir.Array):
                declared = integer(component.dimensions[0], ints)
                if declared is not None and len(value.elements) > declared:
                    raise ModelError(f"{qualified}.{component.name} is declared with {declared} elements and its value "
                                     f"lists {len(value.elements)}", *at(component, qualified))
        return reached

    def functions(classes: tuple[ir.Class, ...], prefix: str) -> None:
        for cls in classes:
            qualified = f"{prefix}{cls.name}"
            if cls.restriction == "function" and (cls.equations or cls.initial_equations):
                raise ModelError(f"function {qualified} has an equation section: a function's body is an "
                                 f"algorithm", *sources.locate("equation", qualified))
            functions(cls.classes, qualified + ".")

    functions(program.classes, "")
    protected, bodies = ProtectedLines(sources.texts), set()
    root = resolve(Scope(program), model)
    if root is None:
        return set()
    if root.cls.partial:
        raise ModelError(f"{model} is partial: a partial class cannot be simulated, only extended",
                         *sources.locate(root.cls.name, model))
    todo, done = [(root, model)], set()
    while todo:
        found, qualified = todo.pop()
        if id(found.cls) in done:
            continue
        done.add(id(found.cls))
        todo += check(found, qualified)
    return done
