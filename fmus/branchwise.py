"""Blocks coupled through an if-equation whose branches determine different variables, solved branch by branch.

:mod:`fmus.rewrite` states an if-equation with a time-varying condition as one equation per
position, ``0 = if c then l1 - r1 else l2 - r2`` where the left-hand sides differ. The front
end would tear such an equation by dividing by a coefficient that is zero in one branch
(``if c then 1 else 0``). When it does (or refuses such a block), :mod:`fmus.frontend` runs
this pass on the continuous part (:func:`fmus.events.split`) and causalizes again. It finds
the block of equations each such equation is coupled with (a maximum matching and the
strongly connected components of scipy's graph routines, over the equations' unknowns in all
branches together), and:

* for every mode (one branch chosen in each if-chain of the block), solves the block's
  equations with those branches for the block's unknowns: eliminating one unknown at a
  time where an equation is linear in it (with a coefficient that is not zero in that
  mode), the rest left as residuals for the Newton loop of the translator;
* replaces the block by ``v = if c then e1 else e2`` for each unknown solved explicitly in
  every mode, and ``0 = if c then v - e1 else g(v, ...)`` for the others, so that in every
  mode the equations say what that mode's branches say, and no branch divides by zero.

The conditions stay in the equations as they come: their time-varying relations are the
hidden Booleans of :mod:`fmus.events` by then (their values since the last event), those in
``noEvent`` are read as written. A block whose conditions read its own unknowns, or
whose system is singular in some mode, is refused at the if-equation's line. The self-check
verifies the compiled code against the flat equations as written before this pass.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, replace

import numpy as np
from modelica.ir import nodes as ir
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, maximum_bipartite_matching
from modelica.ir.derive import d_dx, div, neg, simplify, sub
from modelica.ir.evaluate import EvaluationError, evaluate
from modelica.ir.flat import FlatModel
from modelica.ir.rewrite import contains, names, substitute

from fmus.errors import ModelError
from fmus.piecewise import vanishes_in_a_branch
from fmus.rewrite import map_tree
from fmus.source import Sources

__all__ = ["Switch", "solve_branchwise"]

_MAX_MODES = 16  # branch combinations of one block; more is refused rather than expanded
_ZERO = ir.IntLiteral(0)
_HEADER = re.compile(r"\s*(?:else)?if\b")
_IF = re.compile(r"\bif\b")


@dataclass(frozen=True)
class _Equation:
    """One flat equation as residuals: one per branch of its if-chain (one when it has none), and whole."""

    span: ir.Span | None
    conditions: tuple[ir.Expr, ...]
    residuals: tuple[ir.Expr, ...]
    whole: ir.Expr


def _chain(expr: ir.Expr) -> tuple[list[ir.Expr], list[ir.Expr]]:
    """``if c1 then v1 elseif c2 then v2 else v3`` as ([c1, c2], [v1, v2, v3])."""
    conditions, values = [], []
    while isinstance(expr, ir.IfExpr):
        conditions.append(expr.condition)
        values.append(expr.then)
        expr = expr.otherwise
    return conditions, values + [expr]


def _equation(eq: ir.Equal) -> _Equation:
    conditions, values = _chain(eq.rhs)
    if conditions:
        residuals = [simplify(sub(eq.lhs, v)) for v in values]
    else:
        conditions, values = _chain(eq.lhs)
        residuals = [simplify(sub(v, eq.rhs)) for v in values]
    return _Equation(eq.span, tuple(conditions), tuple(residuals), simplify(sub(eq.lhs, eq.rhs)))


def _der_refs(node: ir.Expr, calls: dict[str, ir.Expr]) -> ir.Expr:
    """``der(x)`` as a variable named ``der(x)`` (an unknown like any other here), noted in ``calls``."""
    def visit(n: object) -> object | None:
        if isinstance(n, ir.Call) and n.name == "der" and len(n.args) == 1 and isinstance(n.args[0], ir.Ref):
            name = f"der({n.args[0].name})"
            calls[name] = n
            return ir.Ref((name,))
        return None
    return map_tree(node, visit)


def _refs(node: ir.Expr) -> list[ir.Ref]:
    found: list[ir.Ref] = []
    map_tree(node, lambda n: found.append(n) if isinstance(n, ir.Ref) else None)
    return found


def _originals(node: ir.Expr, refs: dict[str, ir.Expr]) -> ir.Expr:
    """``node`` with each variable (``der(x)`` included) written as in the flat equations."""
    return map_tree(node, lambda n: refs.get(n.name) if isinstance(n, ir.Ref) else None)


def _unknowns_in(node: ir.Expr, unknowns: set[str]) -> set[str]:
    return set(names(node)) & unknowns


def _switching(eq: _Equation, own: set[str]) -> bool:
    """Whether the branches of ``eq`` read different ones of the unknowns ``own``."""
    return len({frozenset(_unknowns_in(r, own)) for r in eq.residuals}) > 1


def _blocks(incidence: list[set[str]]) -> list[tuple[list[int], list[str]]]:
    """The blocks of the equations: (equations, the unknowns matched to them) of each strongly connected
    component of the dependency graph, under a maximum matching of equations to unknowns."""
    ordered = sorted(set().union(*incidence))
    columns = {name: j for j, name in enumerate(ordered)}
    rows = [k for k, found in enumerate(incidence) for _ in found]
    cols = [columns[name] for found in incidence for name in found]
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(incidence), len(columns)))
    matched = maximum_bipartite_matching(graph, perm_type="column")
    producer = {j: k for k, j in enumerate(matched) if j >= 0}
    produced = csr_matrix((np.ones(len(producer)), (list(producer), list(producer.values()))),
                          shape=(len(columns), len(incidence)))
    # equation k depends on equation m when it reads the unknown m is matched to
    _, labels = connected_components(graph @ produced, directed=True, connection="strong")
    groups: dict[int, list[int]] = {}
    for k in (k for k in range(len(incidence)) if matched[k] >= 0):
        groups.setdefault(int(labels[k]), []).append(k)
    return [(members, [ordered[matched[k]] for k in members]) for members in groups.values()]


def _generic(variables: set[str]) -> dict[str, float]:
    """Generic, distinct values: a coincidental zero is unlikely."""
    return {name: math.pi / (3 + k) + 0.1 * k for k, name in enumerate(sorted(variables))}


def _value(expr: ir.Expr, env: dict[str, float]) -> float | None:
    try:
        value = evaluate(expr, env)
    except (EvaluationError, ArithmeticError, ValueError, TypeError):
        return None
    return float(value) if isinstance(value, int | float) else None


class _Singular(Exception):
    pass


def _singular(residuals: list[ir.Expr], unknowns: list[str]) -> bool:
    """The Jacobian at a generic point is rank deficient (False when it cannot be evaluated)."""
    env = _generic(set().union(*(names(r) for r in residuals)) | set(unknowns))
    jac = [[_value(d_dx(r, u), env) for u in unknowns] for r in residuals]
    if any(v is None for row in jac for v in row):
        return False
    return np.linalg.matrix_rank(np.array(jac, float)) < len(unknowns)


def _pivot(residuals: list[ir.Expr], pending: list[str]) -> tuple[int, str, ir.Expr] | None:
    """An equation and an unknown it is linear in, with a coefficient free of the pending unknowns and
    not zero; a constant coefficient first, then the equation with the fewest pending unknowns."""
    candidates = []
    for k, r in enumerate(residuals):
        reads = [name for name in pending if contains(r, name)]
        for name in reads:
            slope = simplify(d_dx(r, name))
            if any(contains(slope, p) for p in pending) or vanishes_in_a_branch(slope):
                continue
            number = _value(slope, _generic(set(names(slope))))
            if number is not None and number != 0:
                candidates.append(((bool(list(names(slope))), len(reads)), k, name, slope))
    return min(candidates, key=lambda c: c[0])[1:] if candidates else None


def _solve(residuals: list[ir.Expr], unknowns: list[str]) -> tuple[dict[str, ir.Expr], list[ir.Expr], list[str]]:
    """Eliminate what comes out linearly: (explicit solutions, residuals left, their unknowns)."""
    if _singular(residuals, unknowns):
        raise _Singular
    residuals, pending, solved = list(residuals), list(unknowns), {}
    while (found := _pivot(residuals, pending)) is not None:
        k, name, slope = found
        value = simplify(neg(div(substitute(residuals[k], {name: _ZERO}), slope)))
        del residuals[k]
        pending.remove(name)
        residuals = [simplify(substitute(r, {name: value})) for r in residuals]
        solved = {n: simplify(substitute(e, {name: value})) for n, e in solved.items()}
        solved[name] = value
    return solved, residuals, pending


def _select(switches: list[tuple[ir.Expr, ...]], values: dict[tuple[int, ...], ir.Expr]) -> ir.Expr:
    """One expression choosing ``values[mode]`` by the switches' conditions."""
    distinct = list(dict.fromkeys(values.values()))
    if len(distinct) == 1:
        return distinct[0]
    conditions = switches[0]
    arms = [_select(switches[1:], {m[1:]: v for m, v in values.items() if m[0] == k})
            for k in range(len(conditions) + 1)]
    result = arms[-1]
    for condition, arm in zip(reversed(conditions), reversed(arms[:-1])):
        result = ir.IfExpr(condition, arm, result)
    return result


@dataclass(frozen=True)
class Switch:
    """The conditions of one if-chain solved branch by branch, and the line of its ``if``."""

    conditions: tuple[ir.Expr, ...]
    file: str
    line: int

    @property
    def branches(self) -> int:
        """How many branches the chain has (the last one the ``else``)."""
        return len(self.conditions) + 1


class _Locator:
    """Where an equation's if-equation begins: its ``if`` (or ``elseif``) line."""

    def __init__(self, sources: Sources, model: str) -> None:
        self.sources, self.model = sources, model

    def __call__(self, eq: _Equation) -> tuple[str, int]:
        if eq.span is None:
            return self.sources.locate(self.model.split(".")[-1])
        lines = self.sources.texts.get(eq.span.file, "").splitlines()[:eq.span.line]
        if len(lines) < eq.span.line or _IF.search(lines[-1]):  # an if-expression written in the equation
            return eq.span.file, eq.span.line
        # a restated if-equation carries the span of its first branch's equations: the header is above them
        header = next((k + 1 for k in range(len(lines) - 1, -1, -1) if _HEADER.match(lines[k])), eq.span.line)
        return eq.span.file, header

    def refuse(self, eq: _Equation, message: str) -> ModelError:
        return ModelError(message, *self(eq))


def _block(eqs: list[_Equation], unknowns: list[str],
           locate: _Locator) -> tuple[list[ir.Equal], list[tuple[tuple[ir.Expr, ...], tuple[str, int]]]]:
    """The block's equations restated, solved per mode (see the module docstring), and its switches
    (conditions and where they are)."""
    refuse = locate.refuse
    own = set(unknowns)
    first = next(e for e in eqs if _switching(e, own))
    forced = []  # the equations whose branch each mode chooses: their conditions do not read the block's unknowns
    for e in eqs:
        reads = set().union(*(_unknowns_in(c, own) for c in e.conditions))
        if reads and _switching(e, own):
            raise refuse(e, f"the condition of this 'if' reads {sorted(reads)[0]!r}, which the equations of "
                            f"its branches determine: only conditions that do not depend on the variables being "
                            f"solved can be translated when the branches determine different variables")
        forced.append(bool(e.conditions) and not reads)
    switches = list(dict.fromkeys(e.conditions for e, f in zip(eqs, forced) if f))
    modes = list(itertools.product(*(range(len(s) + 1) for s in switches)))
    if len(modes) > _MAX_MODES:
        raise refuse(first, f"{len(modes)} combinations of if-branches in one system of equations: at most "
                            f"{_MAX_MODES} are solved branch by branch")
    solutions = {}
    for mode in modes:
        chosen = [e.residuals[mode[switches.index(e.conditions)]] if f else e.whole for e, f in zip(eqs, forced)]
        try:
            solutions[mode] = _solve(chosen, unknowns)
        except _Singular:
            which = ", ".join(f"branch {k + 1}" for k in mode)
            raise refuse(first, f"the equations of this if-equation are singular in {which}: with the equations "
                                f"they are coupled with, they do not determine {', '.join(sorted(unknowns))}") from None
    newton = [u for u in unknowns if any(u in pending for _, _, pending in solutions.values())]
    out = [ir.Equal(ir.Ref((u,)), _select(switches, {m: s[0][u] for m, s in solutions.items()}), first.span)
           for u in unknowns if u not in newton]
    columns = {}  # per mode, one residual per Newton unknown: its explicit solution, else a residual left
    for mode, (solved, left, _) in solutions.items():
        rows = iter(left)
        columns[mode] = [simplify(sub(ir.Ref((v,)), solved[v])) if v in solved else next(rows) for v in newton]
    out += [ir.Equal(_ZERO, _select(switches, {m: c[k] for m, c in columns.items()}), first.span)
            for k in range(len(newton))]
    return out, [(c, locate(next(e for e in eqs if e.conditions == c))) for c in switches]


def solve_branchwise(flat: FlatModel, sources: Sources, model: str) -> tuple[FlatModel, tuple[Switch, ...]]:
    """``flat`` with each block coupled through an if-equation whose branches determine different
    variables solved branch by branch (see the module docstring); unchanged if there is none.

    Parameters
    ----------
    flat : FlatModel
        The continuous part of the model (:func:`fmus.events.split`).
    sources : Sources
        For locating refusals.
    model : str
        The model's qualified name.

    Returns
    -------
    FlatModel
        The model to causalize.
    tuple of Switch
        The if-chains solved branch by branch (the self-check verifies each of their branches).

    Raises
    ------
    ModelError
        A condition that reads the unknowns its branches determine, a mode in which the block
        is singular, or too many modes; at the if-equation's line.
    """
    states = set(flat.states)
    unknowns = {v.name for v in flat.unknowns if v.name not in states} | {f"der({s})" for s in states}
    refs: dict[str, ir.Expr] = {}
    eqs = [_equation(replace(e, lhs=_der_refs(e.lhs, refs), rhs=_der_refs(e.rhs, refs))) for e in flat.equations]
    if not any(_switching(e, unknowns) for e in eqs):
        return flat, ()
    incidence = [set().union(*(_unknowns_in(r, unknowns) for r in e.residuals),
                             *(_unknowns_in(c, unknowns) for c in e.conditions)) for e in eqs]
    refs.update({r.name: r for e in flat.equations for side in (e.lhs, e.rhs) for r in _refs(side)})
    locate = _Locator(sources, model)
    switches: dict[tuple[ir.Expr, ...], Switch] = {}
    equations = list(flat.equations)
    for members, own in _blocks(incidence):
        if not any(_switching(eqs[k], set(own)) for k in members):
            continue
        restated, found = _block([eqs[k] for k in members], own, locate)
        for k, new in zip(members, restated):
            equations[k] = replace(new, lhs=_originals(new.lhs, refs), rhs=_originals(new.rhs, refs))
        for conditions, where in found:
            switches.setdefault(conditions, Switch(tuple(_originals(c, refs) for c in conditions), *where))
    return replace(flat, equations=tuple(equations)), tuple(switches.values())
