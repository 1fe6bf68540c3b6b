"""CasADi functions of a model's discrete part (see :mod:`fmus.events`), run by the C runtime.

* ``gm_event(t, x, u, p, z, d, cpre, flags, m, mpre, ipre) → (d', x', c, stop)``: one event iteration. ``cpre``
  are the ``when`` conditions of the previous iteration, ``flags`` = (initial(), first
  iteration of initialization, terminal(), sample#0, sample#1, ...), ``m`` the values of the relations
  that have indicators, as written at the event (the runtime takes them from the indicators'
  signs, at zero true for ``>=`` and ``<=``; the continuous equations read them through the
  hidden ``_relation[k]`` until the next event);
  ``mpre`` their values after the previous event (``pre`` of a relation); ``ipre`` the Integer and
  Boolean inputs' values before this iteration (their ``pre``: ``d`` holds the values the importer
  set). A ``when`` branch fires on a rising condition (any element of a vector condition); at
  initialization only branches
  whose condition uses ``initial()`` or ``sample()`` fire, in the first iteration. Its
  statements run in order: assignments give ``d'``, ``reinit`` gives ``x'``, ``stop`` is 1 for each
  ``terminate()`` that runs (the simulation ends after this event); ``elsewhen``
  branches fire only if no earlier branch of their clause did. Equations ``v = expr`` of
  discrete variables are evaluated every iteration.
* ``gm_ind(t, x, u, p, z, d) → g``: event indicators, one per relation; the relation is
  true where ``g > 0`` (``a > b``: ``a - b``; ``a < b``: ``b - a``).
* ``gm_sample(p) → (start, interval)`` of every ``sample()``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

import casadi as ca
from modelica.ir import nodes as ir

from fmus.events import FIRST, INITIAL, TERMINAL, Discrete, event_operators, pre_name, rewrite, sample_name

__all__ = ["event_functions"]


class _Overlay(Mapping[str, ca.SX]):
    """Names set during the event iteration over the continuous environment."""

    def __init__(self, base: Mapping[str, ca.SX], top: dict[str, ca.SX]) -> None:
        self.base, self.top = base, top

    def __getitem__(self, name: str) -> ca.SX:
        return self.top[name] if name in self.top else self.base[name]

    def __iter__(self) -> Iterator[str]:
        return iter({**dict.fromkeys(self.base), **self.top})

    def __len__(self) -> int:
        return len(set(self.base) | set(self.top))


def _uses(node: ir.Expr, names: tuple[str, ...]) -> bool:
    match node:
        case ir.Call(name=name, args=args):
            return name in names or any(_uses(a, names) for a in args)
        case ir.Binary(lhs=a, rhs=b):
            return _uses(a, names) or _uses(b, names)
        case ir.Unary(operand=a):
            return _uses(a, names)
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            return _uses(c, names) or _uses(a, names) or _uses(b, names)
        case ir.Array(elements=items):
            return any(_uses(a, names) for a in items)
    return False


def event_functions(discrete: Discrete, env: Mapping[str, ca.SX], args: list[ca.SX], names: list[str],
                    states: list[str], sx: Callable[[ir.Expr, Mapping[str, ca.SX], object], ca.SX],
                    p: ca.SX, params: list[str]) -> tuple[dict[str, ca.Function], int, ca.SX,
                                                        list[ir.CallStatement]]:
    """``gm_event``, ``gm_ind`` and ``gm_sample``; the number of condition slots; the indicators; the
    ``terminate()`` calls, in the order of ``gm_event``'s ``stop``."""
    t, x, u, _, z, d = args
    samples = discrete.samples
    flags = ca.SX.sym("flags", 3 + len(samples))
    modes = ca.SX.sym("m", len(discrete.relations))
    modes_before = ca.SX.sym("mpre", len(discrete.relations))
    mode_names = {rel: f"$relation#{k}" for k, rel in enumerate(discrete.relations)}
    d_names = [v.name for v in discrete.variables]
    top: dict[str, ca.SX] = {INITIAL: flags[0], FIRST: flags[1], TERMINAL: flags[2]}
    top.update({sample_name(k): flags[3 + k] for k in range(len(samples))})
    top.update({pre_name(n): d[i] for i, n in enumerate(d_names)})
    inputs = [n for n, v in zip(d_names, discrete.variables) if v.causality == "input"]
    inputs_before = ca.SX.sym("ipre", len(inputs))
    top.update({pre_name(n): inputs_before[k] for k, n in enumerate(inputs)})
    top.update({pre_name(s): x[i] for i, s in enumerate(states)})
    top.update({mode_names[rel]: modes[k] for k, rel in enumerate(discrete.relations)})
    top.update({pre_name(mode_names[rel]): modes_before[k] for k, rel in enumerate(discrete.relations)})
    current = _Overlay(env, top)

    class Pre(Mapping[str, ca.SX]):  # pre(v) of a continuous variable is its value (left limit)
        def __getitem__(self, name: str) -> ca.SX:
            if name.startswith("pre(") and name not in top:
                return env[name[4:-1]]
            return current[name]

        def __iter__(self):
            return iter(current)

        def __len__(self):
            return len(current)

    scope = Pre()

    def value(expr: ir.Expr, origin: object) -> ca.SX:
        with_modes = rewrite(expr, lambda n: ir.Ref((mode_names[n],)) if n in mode_names else None)
        return sx(event_operators(with_modes, samples), scope, origin)

    for eq in discrete.equations:  # defined discrete variables: from the values at the iteration's start
        top[eq.lhs.name] = value(eq.rhs, eq)
    x_new = {s: x[i] for i, s in enumerate(states)}
    cpre_parts, c_parts = [], []
    stops: list[ca.SX] = []
    terminations: list[ir.CallStatement] = []

    def run(body: tuple[ir.Statement, ...], fire: ca.SX) -> None:
        for s in body:
            match s:
                case ir.Assign(target=ir.Ref(name=name), value=e):
                    top[name] = ca.if_else(fire, value(e, s), scope[name])
                case ir.Reinit(target=ir.Ref(name=name), value=e):
                    if name not in x_new:
                        raise ValueError(f"reinit({name}, ...): {name!r} is not a state")
                    x_new[name] = ca.if_else(fire, value(e, s), x_new[name])
                case ir.CallStatement(call=ir.Call(name="terminate", args=(_, *condition))):
                    stops.append(ca.logic_and(fire, value(condition[0], s)) if condition else fire)
                    terminations.append(s)
                case ir.IfStatement(branches=branches, otherwise=otherwise):
                    taken = ca.SX(0)
                    for b in branches:
                        c = ca.logic_and(value(b.condition, s), ca.logic_not(taken))
                        run(b.body, ca.logic_and(fire, c))
                        taken = ca.logic_or(taken, c)
                    run(otherwise, ca.logic_and(fire, ca.logic_not(taken)))

    for when in discrete.whens:
        fired_before = ca.SX(0)
        for branch in when.branches:
            elements = branch.condition.elements if isinstance(branch.condition, ir.Array) else (branch.condition,)
            rising = ca.SX(0)
            now_any = ca.SX(0)
            for e in elements:
                now = value(e, branch)
                before = ca.SX.sym(f"c{len(c_parts)}")
                cpre_parts.append(before)
                c_parts.append(now)
                rising = ca.logic_or(rising, ca.logic_and(now, ca.logic_not(before)))
                now_any = ca.logic_or(now_any, now)
            special = _uses(branch.condition, ("initial", "sample"))
            at_init = ca.logic_and(flags[1], now_any) if special else ca.SX(0)
            fire = ca.if_else(flags[0], at_init, rising)
            fire = ca.logic_and(fire, ca.logic_not(fired_before))
            run(branch.body, fire)
            fired_before = ca.logic_or(fired_before, fire)

    cpre = ca.vertcat(*cpre_parts) if cpre_parts else ca.SX(0, 1)
    d_new = ca.vertcat(*[top.get(n, d[i]) for i, n in enumerate(d_names)]) if d_names else ca.SX(0, 1)
    x_out = ca.vertcat(*[x_new[s] for s in states]) if states else ca.SX(0, 1)
    c_out = ca.vertcat(*c_parts) if c_parts else ca.SX(0, 1)
    stop = ca.vertcat(*stops) if stops else ca.SX(0, 1)
    event = ca.Function("gm_event", [*args, cpre, flags, modes, modes_before, inputs_before],
                        [d_new, x_out, c_out, stop], [*names, "cpre", "flags", "m", "mpre", "ipre"],
                        ["d_next", "x_next", "c", "stop"])

    g = []
    for rel in discrete.relations:
        a, b = (sx(event_operators(side, None), env, rel) for side in (rel.lhs, rel.rhs))
        g.append(a - b if rel.op in (">", ">=") else b - a)
    g = ca.vertcat(*g) if g else ca.SX(0, 1)
    ind = ca.Function("gm_ind", args, [g], names, ["g"])

    penv = {n: p[i] for i, n in enumerate(params)}
    starts = [sx(s.args[0], penv, s) for s in samples]
    intervals = [sx(s.args[1], penv, s) for s in samples]
    sample = ca.Function("gm_sample", [p], [ca.vertcat(*starts) if starts else ca.SX(0, 1),
                                            ca.vertcat(*intervals) if intervals else ca.SX(0, 1)],
                         ["p"], ["start", "interval"])
    return {"event": event, "ind": ind, "sample": sample}, len(c_parts), g, terminations
