"""``when`` statements of an algorithm section, restated as ``when`` equations.

The front end turns an algorithm section into equations by symbolic execution, which has no
``when``. A ``when`` statement may only stand at the top level of a section (MLS 11.2.7), and
what it assigns is discrete: at an event its body runs in order, between events its variables
keep their values (MLS 11.1.2), which is what the event machinery (:mod:`fmus.events`) does for
a ``when`` equation, running the body's statements in order too. So each such statement becomes
a ``when`` equation of the class, and the rest of the section stays an algorithm.

The statement reads the values the section's earlier statements left. That is the variable's
own value when every assignment to it comes before the ``when``; a variable the section also
assigns after it (or only after it) is refused, and so is one assigned both inside and outside
a ``when`` of the same section.

The front end flattens a ``when`` body of assignments, ``reinit`` and ``terminate`` only, so an
``if`` statement in the body of any ``when`` (equation or statement) is restated as assignments
of ``if``-expressions, each from the values before the ``if``; a ``terminate`` inside it gets the
condition under which it runs as a second argument, ``terminate(message, condition)``, which
only this pass writes (a user's ``terminate`` takes the message alone).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass, field

from modelica.ir import nodes as ir

from fmus.exprs import nodes

__all__ = ["WhenStatementError", "check_whens", "lift_whens"]


class WhenStatementError(Exception):
    """A ``when`` statement we cannot restate; ``word`` locates it in the model."""

    def __init__(self, message: str, word: str) -> None:
        super().__init__(message)
        self.word = word


def _assigned(statements: tuple[ir.Statement, ...]) -> Iterator[str]:
    for n in nodes(statements):
        match n:
            case ir.Assign(target=ir.Ref(name=name)) | ir.Assign(target=ir.Subscript(base=ir.Ref(name=name))):
                yield name
            case ir.CallStatement(targets=targets):
                yield from (t.name for t in targets if t is not None)
            case ir.ForStatement(index=index):
                yield index


def _read(when: ir.When) -> set[str]:
    return {n.name for n in nodes(when) if isinstance(n, ir.Ref)}


def _section(section: tuple[ir.Statement, ...], owner: str) -> tuple[tuple[ir.Statement, ...], list[ir.When]]:
    """The section without its ``when`` statements, and those as ``when`` equations."""
    whens = [s for s in section if isinstance(s, ir.When)]
    if not whens:
        return section, []
    inside = {n for w in whens for n in _assigned(tuple(s for b in w.branches for s in b.body))}
    outside = [(k, set(_assigned((s,)))) for k, s in enumerate(section) if not isinstance(s, ir.When)]
    both = inside & set().union(*(names for _, names in outside))
    if both:
        name = sorted(both)[0]
        raise WhenStatementError(f"the algorithm section of {owner!r} assigns {name!r} both in a 'when' statement "
                                 f"and outside one", "when")
    for k, s in enumerate(section):
        if isinstance(s, ir.When):
            later = _read(s) & set().union(*(names for j, names in outside if j > k))
            if later:
                name = sorted(later)[0]
                raise WhenStatementError(f"a 'when' statement of the algorithm section of {owner!r} reads {name!r}, "
                                         f"which the section assigns after it: move the assignment before the "
                                         f"'when'", "when")
    return tuple(s for s in section if not isinstance(s, ir.When)), whens


def _substitute(node: ir.Expr, values: dict[str, ir.Expr]) -> ir.Expr:
    """``node`` with the names in ``values`` replaced, but not inside ``pre()`` (the value before the event)."""
    match node:
        case ir.Ref(name=name):
            return values.get(name, node)
        case ir.Call(name="pre" | "edge" | "change"):
            return node
        case ir.Call(args=args):
            return dataclasses.replace(node, args=tuple(_substitute(a, values) for a in args))
        case ir.Binary(lhs=a, rhs=b):
            return dataclasses.replace(node, lhs=_substitute(a, values), rhs=_substitute(b, values))
        case ir.Unary(operand=a):
            return dataclasses.replace(node, operand=_substitute(a, values))
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            return ir.IfExpr(_substitute(c, values), _substitute(a, values), _substitute(b, values))
        case ir.Array(elements=items):
            return ir.Array(tuple(_substitute(a, values) for a in items))
    return node


@dataclass
class _Effects:
    """What a run of statements does, in terms of the values before it: a name's new value, a state's
    ``reinit`` value, and the condition (None: always) under which each ``terminate()`` runs."""

    values: dict[str, ir.Expr] = field(default_factory=dict)
    reinits: dict[str, ir.Expr] = field(default_factory=dict)
    stops: list[tuple[ir.CallStatement, ir.Expr | None]] = field(default_factory=list)

    def run(self, body: tuple[ir.Statement, ...], guard: ir.Expr | None) -> None:
        for s in body:
            match s:
                case ir.Assign(target=ir.Ref(name=name), value=e):
                    self.values[name] = _substitute(e, self.values)
                case ir.Reinit(target=ir.Ref(name=name), value=e):
                    self.reinits[name] = _substitute(e, self.values)
                case ir.CallStatement(call=ir.Call(name="terminate")):
                    self.stops.append((s, guard))
                case ir.IfStatement(branches=branches, otherwise=otherwise):
                    self.branch([(_substitute(b.condition, self.values), b.body) for b in branches], otherwise, guard)
                case _:
                    raise WhenStatementError(f"{type(s).__name__} inside an 'if' in a 'when' is not supported yet",
                                             "when")

    def branch(self, arms: list[tuple[ir.Expr, tuple[ir.Statement, ...]]], otherwise: tuple[ir.Statement, ...],
               guard: ir.Expr | None) -> None:
        outcomes, taken = [], None
        for condition, body in [*arms, (None, otherwise)]:
            here = guard
            for part in (None if taken is None else ir.Unary("not", taken), condition):
                here = part if here is None else here if part is None else ir.Binary("and", here, part)
            arm = _Effects(dict(self.values), dict(self.reinits), self.stops)
            arm.run(body, here)
            outcomes.append(arm)
            if condition is not None:
                taken = condition if taken is None else ir.Binary("or", taken, condition)
        for table in ("values", "reinits"):
            before = dict(getattr(self, table))
            for name in dict.fromkeys(n for arm in outcomes for n in getattr(arm, table)):
                unchanged = before.get(name, ir.Ref(tuple(name.split("."))))
                value = getattr(outcomes[-1], table).get(name, unchanged)
                for (condition, _), arm in zip(reversed(arms), reversed(outcomes[:-1])):
                    value = ir.IfExpr(condition, getattr(arm, table).get(name, unchanged), value)
                getattr(self, table)[name] = value


def _plain_body(body: tuple[ir.Statement, ...]) -> tuple[ir.Statement, ...]:
    """A ``when`` body with its ``if`` statements restated as assignments of ``if``-expressions, which is
    what the front end flattens: each ``if`` becomes one assignment per variable it assigns (from the
    values before it), a conditional ``reinit`` per state, and ``terminate(message, condition)``."""
    out: list[ir.Statement] = []
    for s in body:
        if not isinstance(s, ir.IfStatement):
            out.append(s)
            continue
        effects = _Effects()
        effects.run((s,), None)
        out += [ir.Reinit(ir.Ref(tuple(n.split("."))), v) for n, v in effects.reinits.items()]
        out += [dataclasses.replace(stop, call=dataclasses.replace(stop.call, args=(*stop.call.args, guard)))
                for stop, guard in effects.stops]
        out += _in_reading_order(effects.values)
    return tuple(out)


def _in_reading_order(values: dict[str, ir.Expr]) -> list[ir.Assign]:
    """``v := value`` for each entry, each value reading the variables before any of them is assigned:
    an assignment goes before those of the variables it reads. A cycle (``a`` and ``b`` each computed
    from the other) is refused."""
    reads = {name: {n.name for n in nodes(value) if isinstance(n, ir.Ref)} - {name} for name, value in values.items()}
    pending, tail = list(values), []
    while pending:
        last = next((n for n in reversed(pending) if not reads[n] & (set(pending) - {n})), None)
        if last is None:
            raise WhenStatementError(f"an 'if' in a 'when' assigns {pending[0]!r} from the value before it of a "
                                     f"variable it assigns too, and that one from {pending[0]!r}: not supported yet",
                                     "when")
        pending.remove(last)
        tail.insert(0, ir.Assign(ir.Ref(tuple(last.split("."))), values[last]))
    return tail


def _checked(when: ir.When) -> ir.When:
    """``when`` with plain bodies (:func:`_plain_body`); its ``terminate`` calls take one message."""
    for n in nodes(when):
        if isinstance(n, ir.CallStatement) and n.call.name == "terminate" and (
                len(n.call.args) != 1 or n.call.named or not isinstance(n.call.args[0], ir.StringLiteral)):
            raise WhenStatementError("terminate() takes one argument, the message (a string literal)", "terminate")
    return ir.When(tuple(ir.WhenBranch(b.condition, _plain_body(b.body)) for b in when.branches))


def lift_whens(cls: ir.Class) -> ir.Class:
    """``cls`` with the ``when`` statements of its algorithm sections made ``when`` equations.

    The bodies of all its ``when`` clauses are made plain (:func:`_plain_body`). A class this
    cannot restate is left as it is (it may be unused): :func:`check_whens` refuses it where a
    model uses it.
    """
    try:
        return _lifted(cls)
    except WhenStatementError:
        return cls


def check_whens(cls: ir.Class) -> None:
    """Refuse the ``when`` clauses of ``cls`` that :func:`lift_whens` cannot restate.

    Raises
    ------
    WhenStatementError
        A variable assigned both inside and outside a ``when`` of one section, or read by a
        ``when`` statement before the section assigns it; an ``if`` in a ``when`` body that
        we cannot restate; a ``terminate`` without exactly one message.
    """
    _lifted(cls)


def _lifted(cls: ir.Class) -> ir.Class:
    if cls.restriction == "function":
        return cls
    sections, equations = [], [_checked(e) if isinstance(e, ir.When) else e for e in cls.equations]
    for section in cls.algorithms:
        rest, whens = _section(section, cls.name)
        equations += [_checked(w) for w in whens]
        if rest:
            sections.append(rest)
    return dataclasses.replace(cls, algorithms=tuple(sections), equations=tuple(equations))
