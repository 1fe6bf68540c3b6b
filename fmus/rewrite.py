"""Our own passes on the parsed program, before the front end flattens it.

``modelica`` 0.0.205 refuses two common constructs whose meaning can be stated with what
it does accept, so we restate them:

* an ``if``-equation whose condition varies with time (the front end evaluates every
  condition when it flattens): when all branches hold the same number of plain
  equations, it becomes one equation per position with an ``if``-expression, ``lhs = if c
  then r1 else r2`` when the branches share the left-hand side, else the residual form
  ``0 = if c then l1 - r1 else l2 - r2``. Branches that solve the same variables in
  different orders become one explicit ``v = if c then e1 else e2`` per variable, the
  branch's other variables substituted in each ``e``. In every branch the set of equations
  that holds is unchanged (or equivalent by substitution), so the system is the same; the
  self-check verifies the result against the flat equations like everything else.
* a ``for`` loop in a function body or an algorithm section (the front end turns both
  into expressions by symbolic execution, which has no loops): a loop whose range is made
  of integer literals is unrolled, the index replaced by each value in turn.
* a ``while`` loop whose trip count is known at compile time (:mod:`fmus.loops`).
* ``return`` in a function: the statements after an ``if`` that may return move into its
  branches (``if c then return; end if; rest`` becomes ``if c then else rest end if``).
* array built-ins and concatenation the front end does not know (:mod:`fmus.arrays`), and the
  order of the iterators of an array constructor ``{e for i in I, j in J}``.
* ``when`` statements of an algorithm section: ``when`` equations (:mod:`fmus.whenstatements`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping

from modelica.ir import nodes as ir
from modelica.ir.evaluate import EvaluationError, evaluate
from modelica.lang import unparse_expr

from fmus.arrays import expand_arrays, integer, integer_constants
from fmus.loops import LoopError, unroll_whiles
from fmus.whenstatements import lift_whens

__all__ = ["map_tree", "restate"]


def map_tree(node: object, visit: Callable[[object], object | None]) -> object:
    """Rebuild ``node`` bottom-up; ``visit`` returns a replacement or None to keep recursing."""
    replaced = visit(node)
    if replaced is not None:
        return replaced
    if isinstance(node, tuple):
        new = tuple(map_tree(n, visit) for n in node)
        return node if all(a is b for a, b in zip(new, node)) else new
    if isinstance(node, ir.Modification):  # its entries are a dict
        value = map_tree(node.value, visit)
        entries = {k: map_tree(v, visit) for k, v in node.entries.items()}
        if value is node.value and all(entries[k] is node.entries[k] for k in entries):
            return node
        return dataclasses.replace(node, value=value, entries=entries)
    if dataclasses.is_dataclass(node) and not isinstance(node, type | ir.Span | ir.Class):
        changes = {}
        for f in dataclasses.fields(node):
            value = getattr(node, f.name)
            new = map_tree(value, visit)
            if new is not value:
                changes[f.name] = new
        return dataclasses.replace(node, **changes) if changes else node
    return node


def _substitute(node: object, index: str, value: int) -> object:
    literal = ir.IntLiteral(value)
    return map_tree(node, lambda n: literal if isinstance(n, ir.Ref) and n.parts == (index,) else None)


def _literal_range(over: ir.Expr, ints: Mapping[str, int]) -> range | None:
    """The values of a range of Integer literals and known Integer parameters (``ints``), or None."""
    if not isinstance(over, ir.Range):
        return None
    start, stop = integer(over.start, ints), integer(over.stop, ints)
    step = 1 if over.step is None else integer(over.step, ints)
    if start is None or stop is None or not step:
        return None
    return range(start, stop + (1 if step > 0 else -1), step)


def _unroll(statements: tuple[ir.Statement, ...], ints: Mapping[str, int]) -> tuple[ir.Statement, ...]:
    """``for`` loops over known ranges written out; a ``break`` in one leaves its remaining iterations out.

    ``ints``: the Integer parameters known here (the model built's, :func:`fmus.arrays.integer_constants`).
    """
    out: list[ir.Statement] = []
    for s in statements:
        match s:
            case ir.ForStatement(index=index, over=over, body=body) if _literal_range(over, ints) is not None:
                iterations = [x for value in _literal_range(over, ints)
                              for x in _unroll(tuple(_substitute(b, index, value) for b in body), ints)]
                out.extend(_cut(tuple(iterations), ir.Break))  # the loop's own breaks: inner ones are gone
            case ir.IfStatement(branches=branches, otherwise=otherwise):
                out.extend(_decided(tuple(ir.StatementBranch(b.condition, _unroll(b.body, ints)) for b in branches),
                                    _unroll(otherwise, ints)))
            case _:
                out.append(s)
    return tuple(out)


def _decided(branches: tuple[ir.StatementBranch, ...], otherwise: tuple[ir.Statement, ...]) -> tuple[ir.Statement, ...]:
    """An ``if`` statement without its branches whose condition is a constant (``2 > 1`` once a loop is unrolled).

    Folding them here keeps an unrolled loop with a ``break`` flat, instead of nested once per iteration.
    """
    kept = []
    for b in branches:
        try:
            value = evaluate(b.condition, {})
        except (EvaluationError, TypeError, ValueError):
            value = None
        if not isinstance(value, bool):  # not a constant, or not a Boolean (refused later, as written)
            kept.append(b)
        elif value:
            return (ir.IfStatement(tuple(kept), b.body),) if kept else b.body
    return (ir.IfStatement(tuple(kept), otherwise),) if kept else otherwise


def _has(s: ir.Statement, kind: type) -> bool:
    """Whether ``s`` is, or holds in its branches, a ``kind`` statement (not inside a loop)."""
    match s:
        case ir.IfStatement(branches=branches, otherwise=otherwise):
            return any(_has(x, kind) for b in branches for x in b.body) or any(_has(x, kind) for x in otherwise)
    return isinstance(s, kind)


def _cut(statements: tuple[ir.Statement, ...], kind: type) -> tuple[ir.Statement, ...]:
    """The statements without ``kind`` (``Return`` of a function, ``Break`` of an unrolled loop).

    What follows the statement is skipped; what follows an ``if`` that may reach one moves into
    its branches, so each branch runs the rest only if it did not stop.
    """
    out: list[ir.Statement] = []
    for i, s in enumerate(statements):
        if isinstance(s, kind):
            return tuple(out)
        if isinstance(s, ir.IfStatement) and _has(s, kind):
            rest = statements[i + 1:]
            branches = tuple(ir.StatementBranch(b.condition, _cut(b.body + rest, kind)) for b in s.branches)
            out.append(ir.IfStatement(branches, _cut(s.otherwise + rest, kind)))
            return tuple(out)
        out.append(s)
    return tuple(out)


def _plain(body: tuple[ir.Equation, ...]) -> bool:
    return all(isinstance(e, ir.Equal) for e in body)


def _choose(conditions: list[ir.Expr], values: list[ir.Expr]) -> ir.Expr:
    """``if c1 then v1 elseif c2 then v2 ... else vn`` (values has one more than conditions)."""
    result = values[-1]
    for condition, value in zip(reversed(conditions), reversed(values[:-1])):
        result = ir.IfExpr(condition, value, result)
    return result


def _mentions(node: object, target: ir.Expr) -> bool:
    found = []
    map_tree(node, lambda n: found.append(n) if n == target else None)
    return bool(found)


def _solved(body: tuple[ir.Equal, ...]) -> dict[str, ir.Expr] | None:
    """``lhs → rhs`` (keyed by the written lhs) of a branch whose equations are ``v = expr`` in an order
    where each reads only earlier ones' ``v``, each rhs with the earlier ones substituted; None if
    there is no such order."""
    pending, out, done = list(body), {}, []
    while pending:
        ready = next((e for e in pending if not any(_mentions(e.rhs, o.lhs) for o in pending)), None)
        if ready is None:
            return None
        out[unparse_expr(ready.lhs)] = map_tree(ready.rhs, lambda n: next((v for k, v in done if k == n), None))
        done.append((ready.lhs, out[unparse_expr(ready.lhs)]))
        pending.remove(ready)
    return out


def _solved_branches(conditions: list[ir.Expr], bodies: list[tuple[ir.Equal, ...]]) -> tuple[ir.Equal, ...] | None:
    """Branches that solve the same variables, each in its own order (``a = 1; b = a + t`` against
    ``b = 2; a = b - t``): one ``v = if c then e1 else e2`` per variable, each ``e`` with the branch's
    other variables substituted, so that no equation reads another's variable (pairing them by
    position would make a loop the front end tears by dividing by a coefficient that is zero in
    one branch). None unless every branch is such a sequence over the same variables."""
    solutions = [_solved(b) for b in bodies]
    if any(s is None for s in solutions) or len({frozenset(s) for s in solutions}) != 1 \
            or len(solutions[0]) != len(bodies[0]):
        return None
    targets = [e.lhs for e in bodies[0]]
    if not any(_mentions(e.rhs, t) for body in bodies for e in body for t in targets):
        return None  # nothing to substitute: the pairing below keeps the equations as written
    return tuple(ir.Equal(e.lhs, _choose(conditions, [s[unparse_expr(e.lhs)] for s in solutions]), e.span)
                 for e in bodies[0])


def _if_equation(eq: ir.IfEquation) -> tuple[ir.Equation, ...] | None:
    """The if-equation as equations with if-expressions, or None to leave it to the front end."""
    bodies = [b.body for b in eq.branches] + [eq.otherwise]
    if not all(_plain(b) for b in bodies) or len({len(b) for b in bodies}) != 1 or not bodies[0]:
        return None
    conditions = [b.condition for b in eq.branches]
    solved = _solved_branches(conditions, bodies)
    if solved is not None:
        return solved
    # pair the equations of the other branches with the first branch's by left-hand side where they match
    first, rest = list(bodies[0]), [list(b) for b in bodies[1:]]
    ordered = []
    for body in rest:
        pool, row = list(body), []
        for e in first:
            same = next((o for o in pool if o.lhs == e.lhs), None)
            row.append(same)
            if same is not None:
                pool.remove(same)
        row = [o if o is not None else pool.pop(0) for o in row]
        ordered.append(row)
    out = []
    for k, e in enumerate(first):
        column = [e] + [row[k] for row in ordered]
        if all(c.lhs == e.lhs for c in column):
            out.append(ir.Equal(e.lhs, _choose(conditions, [c.rhs for c in column]), e.span))
        else:
            residuals = [ir.Binary("-", c.lhs, c.rhs) for c in column]
            out.append(ir.Equal(ir.IntLiteral(0), _choose(conditions, residuals), e.span))
    return tuple(out)


def _equations(equations: tuple[ir.Equation, ...]) -> tuple[ir.Equation, ...]:
    out: list[ir.Equation] = []
    for e in equations:
        match e:
            case ir.IfEquation():
                nested = ir.IfEquation(tuple(ir.IfBranch(b.condition, _equations(b.body)) for b in e.branches),
                                       _equations(e.otherwise))
                out.extend(_if_equation(nested) or (nested,))
            case ir.ForEquation():
                out.append(dataclasses.replace(e, body=_equations(e.body)))
            case _:
                out.append(e)
    return tuple(out)


def _whiles(section: tuple[ir.Statement, ...], name: str) -> tuple[ir.Statement, ...]:
    """``while`` loops unrolled; one that cannot be is left to the front end (:func:`fmus.loops.explain`)."""
    try:
        return unroll_whiles(section, name)
    except LoopError:
        return section


def _iterators_in_order(cls: ir.Class) -> ir.Class:
    """``{e for i in I, j in J}`` as the front end reads ``{e for j in J, i in I}``.

    Specification 10.4.1: the first iterator varies fastest, ``{{e for i in I} for j in J}``, of
    size ``[size(J), size(I)]``; the front end nests the first iterator outermost.
    """
    def visit(node: object) -> object | None:
        if isinstance(node, ir.Comprehension) and len(node.iterators) > 1:
            return ir.Comprehension(map_tree(node.body, visit), node.iterators[::-1])
        return None

    return dataclasses.replace(cls, **{f: map_tree(getattr(cls, f), visit) for f in
                                       ("components", "equations", "initial_equations", "algorithms")})


def _class(cls: ir.Class, if_equations: bool, model: str) -> ir.Class:
    head, _, rest = model.partition(".")
    inner = rest if head == cls.name else "\0"
    cls = lift_whens(expand_arrays(_iterators_in_order(cls), root=model == cls.name))
    ints = integer_constants(cls, root=model == cls.name)
    changes: dict[str, object] = {"classes": tuple(_class(c, if_equations, inner) for c in cls.classes),
                                  "algorithms": tuple(_cut(_unroll(_whiles(section, cls.name), ints), ir.Return)
                                                      if cls.restriction == "function"
                                                      else _unroll(_whiles(section, cls.name), ints)
                                                      for section in cls.algorithms)}
    if cls.restriction != "function" and if_equations:
        changes["equations"] = _equations(cls.equations)
        changes["initial_equations"] = _equations(cls.initial_equations)
    return dataclasses.replace(cls, **changes)


def restate(program: ir.Program, *, if_equations: bool, model: str = "") -> ir.Program:
    """The program with literal-range function loops unrolled, and if-equations restated.

    ``if_equations`` is False on the first attempt: the front end evaluates parameter
    conditions itself (and may then drop a branch's variables from the structure); we
    restate if-equations only when it refused a condition it could not evaluate.
    """
    return ir.Program(tuple(_class(c, if_equations, model) for c in program.classes))
