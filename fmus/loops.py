"""``while`` loops whose trip count is known at compile time, unrolled; what is left explained.

The front end turns a function body or an algorithm section into expressions by symbolic
execution, which has no loops. A ``while`` loop whose condition can be evaluated when the
model is compiled (it reads only values the statements before it set from literals, as in
``k := 0; while k < 3 loop k := k + 1; ... end while``) is written out here, iteration by
iteration, ``break`` included. A loop whose condition reads an input, a parameter or a
model variable has a trip count known only during the simulation: :mod:`fmus.cfunctions`
translates its function or section to C. A loop whose condition is known at compile time
and still holds after :data:`LIMIT` iterations does not end: it is refused.

A loop that cannot be unrolled is left to the front end (the class may not be used), and
its refusal is then restated by :func:`explain`. So is the front end's refusal of a recursive
function after 16 levels of inlining, which :mod:`fmus.cfunctions` leaves only where it could
not resolve the recursive call (a name reached through an inherited class, say).
"""

from __future__ import annotations

import math
import re

from modelica.ir import nodes as ir
from modelica.ir.evaluate import EvaluationError, evaluate
from modelica.lang import unparse_expr

__all__ = ["LIMIT", "LoopError", "explain", "unroll_whiles"]

LIMIT = 1000
"""Iterations a ``while`` loop may take before it is refused as not ending."""


class LoopError(ValueError):
    """A loop that cannot be unrolled: ``scope`` is the class it is in, ``word`` what to locate.

    ``runtime`` is true when its trip count depends on values known only during the simulation
    (such a loop can be translated to C, :mod:`fmus.cfunctions`), false when it does not end.
    """

    def __init__(self, message: str, scope: str, word: str, runtime: bool = True) -> None:
        super().__init__(message)
        self.scope, self.word, self.runtime = scope, word, runtime


def _value(expr: ir.Expr, env: dict[str, float]) -> float | bool | None:
    """The value of ``expr`` from the known values, None when it reads anything else."""
    try:
        value = evaluate(expr, env)
    except (EvaluationError, ArithmeticError, ValueError, TypeError):
        return None
    if isinstance(value, str) or (isinstance(value, float) and not math.isfinite(value)):
        return None
    return value


def _assigned(statements: tuple[ir.Statement, ...]) -> set[str]:
    out: set[str] = set()
    for s in statements:
        match s:
            case ir.Assign(target=ir.Ref(name=name)):
                out.add(name)
            case ir.Assign(target=ir.Subscript(base=base)):
                out.add(base.name)
            case ir.CallStatement(targets=targets):
                out |= {t.name for t in targets if t is not None}
            case ir.IfStatement(branches=branches, otherwise=otherwise):
                out |= _assigned(otherwise).union(*(_assigned(b.body) for b in branches))
            case ir.ForStatement(body=body) | ir.WhileStatement(body=body):
                out |= _assigned(body)
    return out


def _has_while(statements: tuple[ir.Statement, ...]) -> bool:
    for s in statements:
        match s:
            case ir.WhileStatement():
                return True
            case ir.IfStatement(branches=branches, otherwise=otherwise):
                if _has_while(otherwise) or any(_has_while(b.body) for b in branches):
                    return True
            case ir.ForStatement(body=body):
                if _has_while(body):
                    return True
    return False


class _Unroller:
    def __init__(self, scope: str) -> None:
        self.scope = scope

    def block(self, statements: tuple[ir.Statement, ...], env: dict[str, float],
              in_while: bool) -> tuple[list[ir.Statement], dict[str, float], bool]:
        """Statements with their loops unrolled, the known values after them, and whether a ``break`` ended them."""
        out: list[ir.Statement] = []
        for s in statements:
            match s:
                case ir.Assign(target=ir.Ref(name=name), value=value):
                    known = _value(value, env)
                    env = {k: v for k, v in env.items() if k != name}
                    if known is not None:
                        env[name] = known
                    out.append(s)
                case ir.IfStatement():
                    body, env, broke = self.branch(s, env, in_while)
                    out.extend(body)
                    if broke:
                        return out, env, True
                case ir.WhileStatement(condition=condition, body=body):
                    unrolled, env = self.loop(condition, body, env)
                    out.extend(unrolled)
                case ir.Break() if in_while:
                    return out, env, True
                case _:
                    if isinstance(s, ir.ForStatement) and _has_while(s.body):
                        raise LoopError(f"'while' loop inside a 'for' loop whose range is not known when the model "
                                        f"is compiled ({self.scope})", self.scope, "while")
                    env = {k: v for k, v in env.items() if k not in _assigned((s,))}
                    out.append(s)
        return out, env, False

    def branch(self, s: ir.IfStatement, env: dict[str, float],
               in_while: bool) -> tuple[list[ir.Statement], dict[str, float], bool]:
        """An ``if``: the branch taken when its conditions are known, else every branch kept."""
        for b in s.branches:
            taken = _value(b.condition, env)
            if taken is None:
                break
            if taken:
                return self.block(b.body, env, in_while)
        else:
            return self.block(s.otherwise, env, in_while)
        arms = [self.block(b.body, dict(env), in_while) for b in s.branches]
        other = self.block(s.otherwise, dict(env), in_while)
        if any(broke for _, _, broke in (*arms, other)):
            raise LoopError(f"'break' under a condition known only during the simulation ({self.scope}): the loop's "
                            f"trip count must be known when the model is compiled", self.scope, "break")
        kept = {k: v for k, v in env.items() if all(e.get(k) == v for _, e, _ in (*arms, other))}
        branches = tuple(ir.StatementBranch(b.condition, tuple(body)) for b, (body, _, _) in zip(s.branches, arms))
        return [ir.IfStatement(branches, tuple(other[0]))], kept, False

    def loop(self, condition: ir.Expr, body: tuple[ir.Statement, ...],
             env: dict[str, float]) -> tuple[list[ir.Statement], dict[str, float]]:
        """The iterations of one ``while`` loop, and the known values after it."""
        out: list[ir.Statement] = []
        for _ in range(LIMIT):
            go = _value(condition, env)
            if go is None:
                raise LoopError(f"'while' loop in {self.scope}: its condition '{unparse_expr(condition)[:60]}' reads "
                                f"values known only during the simulation; only a loop whose trip count is known when "
                                f"the model is compiled can be translated", self.scope, "while")
            if not go:
                return out, env
            statements, env, broke = self.block(body, env, True)
            out.extend(statements)
            if broke:
                return out, env
        raise LoopError(f"'while' loop in {self.scope} does not end within {LIMIT} iterations", self.scope, "while",
                        runtime=False)


def unroll_whiles(statements: tuple[ir.Statement, ...], scope: str) -> tuple[ir.Statement, ...]:
    """The statements with every ``while`` loop written out iteration by iteration.

    Parameters
    ----------
    statements : tuple of modelica.ir statements
        A function body or an algorithm section.
    scope : str
        Name of the class they are in (for messages).

    Raises
    ------
    LoopError
        A loop whose trip count depends on values known only during the simulation, or
        that does not end within :data:`LIMIT` iterations.
    """
    if not _has_while(statements):
        return statements
    out, _, _ = _Unroller(scope).block(statements, {}, False)
    return tuple(out)


def _calls(node: object) -> set[str]:
    """Names of the functions called anywhere in an expression or statement."""
    found: set[str] = set()
    if isinstance(node, ir.Call):
        found.add(node.name.split(".")[-1])
    if isinstance(node, tuple):
        for n in node:
            found |= _calls(n)
    elif hasattr(node, "__dataclass_fields__") and not isinstance(node, ir.Span | ir.Class):
        for name in node.__dataclass_fields__:
            found |= _calls(getattr(node, name))
    return found


def _classes(program: ir.Program) -> dict[str, ir.Class]:
    """Every class by its short name (the first of a name wins)."""
    found: dict[str, ir.Class] = {}

    def collect(classes: tuple[ir.Class, ...]) -> None:
        for c in classes:
            found.setdefault(c.name, c)
            collect(c.classes)

    collect(program.classes)
    return found


def _recursive(classes: dict[str, ir.Class], name: str) -> bool:
    """Whether function ``name`` calls itself, directly or through other functions."""
    todo, seen = [name], set()
    while todo:
        current = classes.get(todo.pop())
        if current is None or current.restriction != "function":
            continue
        for called in _calls(current.algorithms) | _calls(current.components):
            if called == name:
                return True
            if called not in seen:
                seen.add(called)
                todo.append(called)
    return False


def explain(program: ir.Program, message: str, model: str) -> LoopError | None:
    """A clearer error for the front end's refusal of a loop or of deep inlining, if it is one of ours.

    :func:`unroll_whiles` leaves a loop it cannot unroll to the front end (the class may be
    unused); when the front end then refuses it, this says why it could not be unrolled.

    Parameters
    ----------
    program : modelica.ir.Program
    message : str
        The front end's refusal.
    model : str
        The model being built (where a function's refusal is located: at its call).

    Returns
    -------
    LoopError or None
        The clearer error, with what to locate; None when the message is not about a loop
        or a recursive function.
    """
    classes = _classes(program)
    loop = re.match(r"(function|the algorithm section of) '([\w.]+)' uses a 'while' loop", message)
    if loop:
        name = loop.group(2).split(".")[-1]
        cls = classes.get(name)
        try:
            for section in cls.algorithms if cls is not None else ():
                unroll_whiles(section, name)
        except LoopError as exc:
            return exc if loop.group(1) != "function" else LoopError(str(exc), model, name)
        return None
    deep = re.match(r"'([\w.]+)' is called more than \d+ deep", message)
    if deep and _recursive(classes, deep.group(1).split(".")[-1]):
        return LoopError(f"function {deep.group(1)!r} calls itself (directly or through other functions) by a name "
                         f"the compiler does not resolve: recursion is translated to C only where the call names the "
                         f"function from an enclosing package or through an import", model,
                         deep.group(1).split(".")[-1])
    return None
