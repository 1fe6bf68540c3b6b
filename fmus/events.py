"""The discrete part of a model: discrete variables, ``when``, event-generating relations.

The front end flattens ``when`` clauses and discrete variables but does not causalize
them. We split the flat model in two:

* the **continuous part**, handed to ``causalize``: the discrete variables are knowns in
  it (like inputs: they change only at events), ``pre(v)`` is ``v``, and ``edge``,
  ``change``, ``initial()``, ``terminal()``, ``sample()`` are false (their values between events);
* the **discrete part**, evaluated by the FMU at events (event iteration): equations that
  define a discrete variable (``k = integer(2*time)``), the ``when`` clauses, and the
  relations whose sign changes are events (the event indicators). ``floor()`` and the other
  event-generating built-ins become relations and hidden discrete variables first
  (:mod:`fmus.stepping`).

Integer and Boolean inputs are discrete variables the importer sets, at events only (FMI's
discrete inputs): nothing in the model may define them.

Between events a relation keeps the value it had after the last event (MLS 8.5): each
time-varying relation in a continuous equation is read there through a hidden discrete
Boolean ``_relation[k]``, set at events from the relation's indicator. The integrator thus
sees smooth equations up to and past a switch, and its event indicator makes it stop
there and iterate (``noEvent(...)`` relations have no indicator and are evaluated as written).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel, FlatVariable
from modelica.lang import unparse_expr

from fmus.delays import Delay, hide_delays
from fmus.errors import ModelError
from fmus.exprs import subexpressions
from fmus.rewrite import map_tree
from fmus.source import Sources
from fmus.stepping import discretize

__all__ = ["Discrete", "split", "event_operators", "rewrite_equations"]

_RELATIONS = frozenset({"<", "<=", ">", ">="})
_STEPPING = frozenset({"integer", "floor", "ceil", "div", "mod", "rem"})
INITIAL = "initial()"
TERMINAL = "terminal()"
FIRST = "$first"  # true in the first iteration of the initialization event only


def pre_name(name: str) -> str:
    return f"pre({name})"


def sample_name(k: int) -> str:
    return f"sample#{k}"


@dataclass(frozen=True)
class Discrete:
    """The discrete part of a model (see the module docstring)."""

    variables: tuple[FlatVariable, ...]
    equations: tuple[ir.Equal, ...]
    """``v = expr`` for a discrete ``v``, evaluated at every event iteration."""
    whens: tuple[ir.When, ...]
    relations: tuple[ir.Binary, ...]
    """Relations whose sign change is an event, in continuous equations, discrete equations
    and ``when`` conditions (``noEvent`` excluded)."""
    samples: tuple[ir.Call, ...]
    """Every distinct ``sample(start, interval)``; the k-th reads ``sample#k`` at events."""
    delays: tuple[Delay, ...] = ()
    """The ``delay()`` calls, each read through its hidden variable among ``variables`` (:mod:`fmus.delays`)."""
    modes: tuple[str | None, ...] = ()
    """Per relation: the hidden Boolean among ``variables`` that holds its value between events, or None
    (a relation of when conditions or discrete equations only, or of parameters and discrete variables)."""

    def __bool__(self) -> bool:
        return bool(self.variables or self.whens or self.relations)


def _walk(node: ir.Expr, skip_no_event: bool = True) -> Iterator[ir.Expr]:
    return subexpressions(node, into_no_event=not skip_no_event)


def _statements(body: tuple[ir.Statement, ...]) -> Iterator[ir.Statement]:
    for s in body:
        yield s
        if isinstance(s, ir.IfStatement):
            for b in s.branches:
                yield from _statements(b.body)
            yield from _statements(s.otherwise)


def rewrite(node: ir.Expr, fn) -> ir.Expr:
    """Bottom-up rewrite of an expression: ``fn(node)`` returns a replacement or None."""
    match node:
        case ir.Call(args=args):
            node = replace(node, args=tuple(rewrite(a, fn) for a in args))
        case ir.Binary(lhs=a, rhs=b):
            node = replace(node, lhs=rewrite(a, fn), rhs=rewrite(b, fn))
        case ir.Unary(operand=a):
            node = replace(node, operand=rewrite(a, fn))
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            node = ir.IfExpr(rewrite(c, fn), rewrite(a, fn), rewrite(b, fn))
        case ir.Array(elements=items):
            node = ir.Array(tuple(rewrite(a, fn) for a in items))
    new = fn(node)
    return node if new is None else new


def rewrite_equations(flat: FlatModel, fn) -> FlatModel:
    """``flat`` with :func:`rewrite` by ``fn`` applied to both sides of every plain (initial) equation."""
    def both(eq: ir.Equation) -> ir.Equation:
        return replace(eq, lhs=rewrite(eq.lhs, fn), rhs=rewrite(eq.rhs, fn)) if isinstance(eq, ir.Equal) else eq

    return replace(flat, equations=tuple(both(e) for e in flat.equations),
                   initial_equations=tuple(both(e) for e in flat.initial_equations))


def event_operators(node: ir.Expr, samples: tuple[ir.Call, ...] | None) -> ir.Expr:
    """``pre``, ``edge``, ``change``, ``initial()``, ``sample()`` made plain expressions.

    With ``samples`` None: their values between events (``pre(v)`` is ``v``, the others
    false). Otherwise their values during event iteration, reading the names
    ``pre(v)``, ``initial()`` and ``sample#k`` the event function provides.
    """
    def before(e: ir.Expr) -> ir.Expr:  # pre(f(a, b)) = f(pre(a), pre(b))
        return rewrite(e, lambda r: ir.Ref((pre_name(r.name),)) if isinstance(r, ir.Ref) else None)

    def fn(n: ir.Expr) -> ir.Expr | None:
        if not isinstance(n, ir.Call):
            return None
        arg = n.args[0] if n.args else None
        at_event = samples is not None
        match n.name:
            case "pre":
                return before(arg) if at_event else arg
            case "edge":
                return ir.Binary("and", arg, ir.Unary("not", before(arg))) if at_event else ir.BoolLiteral(False)
            case "change":
                return ir.Binary("<>", arg, before(arg)) if at_event else ir.BoolLiteral(False)
            case "initial":
                return ir.Ref((INITIAL,)) if at_event else ir.BoolLiteral(False)
            case "terminal":
                return ir.Ref((TERMINAL,)) if at_event else ir.BoolLiteral(False)
            case "sample":
                return ir.Ref((sample_name(samples.index(n)),)) if at_event else ir.BoolLiteral(False)
        return None
    return rewrite(node, fn)


def _pre_starts(flat: FlatModel) -> FlatModel:
    """``initial equation pre(k) = 3`` as the start value ``k(start = 3, fixed = true)`` it means.

    Only where the value is known before initialization (literals and parameters); anything else
    is left, and refused where ``pre()`` is read.
    """
    fixed = {v.name for v in flat.variables if v.is_constant}
    starts, kept = {}, []
    for eq in flat.initial_equations:
        match eq:
            case ir.Equal(lhs=ir.Call(name="pre", args=(ir.Ref() as target,)), rhs=value) \
                    if all(n.name in fixed for n in _walk(value) if isinstance(n, ir.Ref)) and target.name not in starts:
                starts[target.name] = value
            case _:
                kept.append(eq)
    if not starts:
        return flat
    variables = tuple(replace(v, start=starts[v.name], fixed=True) if v.name in starts else v
                      for v in flat.variables)
    return replace(flat, variables=variables, initial_equations=tuple(kept))


MODE_PREFIX = "_relation"


def _freeze(node: ir.Expr, modes: dict[ir.Binary, str]) -> ir.Expr:
    """``node`` with each relation of ``modes`` (outside ``noEvent``) read through its hidden Boolean."""
    def visit(n: object) -> object | None:
        if isinstance(n, ir.Binary) and n in modes:
            return ir.Ref((modes[n],))
        return n if isinstance(n, ir.Call) and n.name == "noEvent" else None

    return map_tree(node, visit)


def _modes(relations: list[ir.Binary], continuous: list[ir.Equal], steady: set[str]) -> dict[ir.Binary, str]:
    """A hidden Boolean for each time-varying relation of the continuous equations, in the order of ``relations``."""
    seen = {n for e in continuous for side in (e.lhs, e.rhs) for n in _walk(side)}
    varying = [r for r in relations if r in seen
               and any(isinstance(n, ir.Ref) and n.name not in steady for n in _walk(r))]
    return {r: f"{MODE_PREFIX}[{k + 1}]" for k, r in enumerate(varying)}


def _discrete_inputs(flat: FlatModel) -> set[str]:
    """Names of the Integer and Boolean inputs: discrete variables the importer sets (at events only)."""
    return {v.name for v in flat.variables
            if v.causality == "input" and not v.is_constant and v.base_type in ("Integer", "Boolean")}


def split(flat: FlatModel, sources: Sources, model: str) -> tuple[FlatModel, Discrete]:
    """The continuous part (for ``causalize``) and the discrete part of ``flat``.

    Raises
    ------
    ModelError
        For what the event machinery does not translate (loops or nested
        ``when`` in a ``when``, a discrete variable not defined by ``v = expr``, ``noEvent(integer())``
        of a time-varying expression defining a discrete variable), and an Integer or Boolean input
        given by an equation or a ``when``, at file:line.
    """
    def refuse(message: str, word: str) -> ModelError:
        return ModelError(message, *sources.locate(word, model))

    flat, delays = hide_delays(_pre_starts(flat))
    delayed = {d.name for d in delays}

    assigned = {s.target.name for w in flat.whens for b in w.branches for s in _statements(b.body)
                if isinstance(s, ir.Assign) and isinstance(s.target, ir.Ref)}
    for w in flat.whens:
        for b in w.branches:
            for s in _statements(b.body):
                if isinstance(s, ir.CallStatement) and s.call.name == "terminate":
                    if not (1 <= len(s.call.args) <= 2 and isinstance(s.call.args[0], ir.StringLiteral)):
                        raise refuse("terminate() takes one argument, the message (a string literal)", "terminate")
                    continue  # terminate(message[, condition]) (see fmus.whenstatements)
                if not isinstance(s, ir.Assign | ir.Reinit | ir.IfStatement):
                    raise refuse(f"{type(s).__name__} inside a 'when' is not supported yet", "when")
                if isinstance(s, ir.Assign) and not isinstance(s.target, ir.Ref):
                    raise refuse("a subscripted target in a 'when' is not supported yet", "when")
    discrete_names = []
    inputs = _discrete_inputs(flat)
    for v in flat.variables:
        if v.is_constant:
            continue
        if v.causality == "input" and v.base_type not in ("Real", "Integer", "Boolean"):
            raise refuse(f"{v.base_type} input {v.name!r} is not supported yet", v.name)
        if v.name in inputs and v.name in assigned:
            raise refuse(f"input {v.name!r} is assigned in a 'when': an input is set by the importer", v.name)
        if v.name in inputs or (v.causality != "input"
                                and (v.variability == "discrete" or v.base_type != "Real" or v.name in assigned)):
            if v.base_type == "String":
                raise refuse(f"String variable {v.name!r} is not supported", v.name)
            discrete_names.append(v.name)
    flat, floors, bounds = discretize(flat, set(discrete_names) - delayed)  # a delay moves between events
    hidden = {e.lhs.name for e in floors}
    names = set(discrete_names) | hidden

    continuous, defining = [], []
    user = set(discrete_names) - delayed  # the hidden floors and delays are defined by their own equations only
    written = {e.lhs.name for e in flat.equations if isinstance(e.lhs, ir.Ref) and e.lhs.name in user}
    for eq in flat.equations:
        lhs, rhs = eq.lhs, eq.rhs
        if (isinstance(rhs, ir.Ref) and rhs.name in user - written - assigned
                and not (isinstance(lhs, ir.Ref) and lhs.name in user)):  # `expr = k` defines k
            lhs, rhs = rhs, lhs
        if isinstance(lhs, ir.Ref) and lhs.name in user:
            if lhs.name in inputs:
                file, line = (eq.span.file, eq.span.line) if eq.span else sources.locate(lhs.name, model)
                raise ModelError(f"input {lhs.name!r} is given by an equation: an input is set by the importer",
                                 file, line)
            if lhs.name in assigned:
                file, line = (eq.span.file, eq.span.line) if eq.span else sources.locate(lhs.name, model)
                raise ModelError(f"{lhs.name!r} is given by a 'when' and by an equation", file, line)
            defining.append(ir.Equal(lhs, rhs, eq.span))
        else:
            continuous.append(eq)
    defining += floors
    constant = {v.name for v in flat.variables if v.is_constant}
    for eq in (*continuous, *defining):  # when bodies are discrete-time: pre() of anything is fine there
        for node in (*_walk(eq.lhs, skip_no_event=False), *_walk(eq.rhs, skip_no_event=False)):
            if isinstance(node, ir.Call) and node.name == "pre" and node.args and isinstance(node.args[0], ir.Ref) \
                    and node.args[0].name not in names | constant:
                file, line = (eq.span.file, eq.span.line) if eq.span else sources.locate(node.args[0].name, model)
                raise ModelError(f"pre({node.args[0].name}): {node.args[0].name!r} is a continuous-time variable; "
                                 f"pre() takes a discrete-time one (Integer, Boolean, discrete Real, or assigned "
                                 f"in a 'when')", file, line)
    for eq in (e for e in defining if e.lhs.name not in hidden):  # what noEvent kept from being an event
        for node in _walk(eq.rhs, skip_no_event=False):
            if isinstance(node, ir.Call) and node.name in _STEPPING:
                varying = {n.name for a in node.args for n in _walk(a) if isinstance(n, ir.Ref)} - names - constant
                if varying:
                    file, line = (eq.span.file, eq.span.line) if eq.span else sources.locate(eq.lhs.name, model)
                    raise ModelError(f"noEvent({node.name}()) of the time-varying {sorted(varying)[0]!r} defines the "
                                     f"discrete {eq.lhs.name!r}, which would then never change: drop the noEvent",
                                     file, line)
    undefined = names - assigned - {e.lhs.name for e in defining} - inputs
    for v in flat.variables:
        if v.name in undefined and v.variability != "discrete":
            raise refuse(f"discrete variable {v.name!r} must be defined by an equation 'v = expression' or in a "
                         f"'when' clause", v.name)

    samples: list[ir.Call] = []
    relations: list[ir.Binary] = list(bounds)
    conditions = [b.condition for w in flat.whens for b in w.branches]
    sources_of_events = ([e.lhs for e in continuous] + [e.rhs for e in continuous] + [e.rhs for e in defining]
                         + conditions)
    for expr in sources_of_events:
        for node in _walk(expr):
            if isinstance(node, ir.Call) and node.name == "sample" and node not in samples:
                samples.append(node)
            if isinstance(node, ir.Binary) and node.op in _RELATIONS and node not in relations:
                relations.append(node)
    for w in flat.whens:  # relations inside when bodies are evaluated at events only: no indicator
        for b in w.branches:
            for s in _statements(b.body):
                for node in _walk(s.value) if isinstance(s, ir.Assign | ir.Reinit) else ():
                    if isinstance(node, ir.Call) and node.name == "sample":
                        raise refuse(f"sample() in a 'when' body ({unparse_expr(node)})", "sample")

    modes = _modes(relations, continuous, names | constant)
    hidden_modes = tuple(FlatVariable(name=name, base_type="Boolean", variability="discrete",
                                      comment=f"value of '{unparse_expr(rel)}' since the last event")
                         for rel, name in modes.items())
    defining = [ir.Equal(ir.Ref((name,)), rel, None) for rel, name in modes.items()] + defining
    names |= set(modes.values())
    all_variables = flat.variables + hidden_modes
    variables = tuple(replace(v, causality="input", variability="continuous", base_type="Real", binding=None)
                      if v.name in names else v for v in all_variables)
    continuous_eqs = tuple(replace(e, lhs=event_operators(_freeze(e.lhs, modes), None),
                                   rhs=event_operators(_freeze(e.rhs, modes), None)) for e in continuous)
    part = replace(flat, variables=variables, equations=continuous_eqs, whens=())
    discrete = Discrete(tuple(v for v in all_variables if v.name in names), tuple(defining), flat.whens,
                        tuple(relations), tuple(samples), delays, tuple(modes.get(r) for r in relations))
    return part, discrete
