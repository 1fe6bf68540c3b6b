"""Causalized system → CasADi functions and the FMU's variable table.

The FMU keeps every value in one array ``v`` made of five segments, in this order, and a
variable's value reference is its index in ``v``:

=====  =====================================================================
``p``  parameters (independent, then computed from others) and constants
``x``  continuous states
``dx`` their derivatives, ``der(x)``
``u``  inputs
``w``  everything else a user may plot: outputs, locals, aliases
``d``  discrete variables (Real, Integer, Boolean): constant between events
=====  =====================================================================

The CasADi functions, all with inputs ``(t, x, u, p, z, d)`` where ``z`` are the unknowns
of the nonlinear algebraic loops (solved by Newton in the C runtime):

* ``resid  → (r, dr/dz)``: loop residuals and their Jacobian;
* ``eval   → (dx, w, dv)``: derivatives, every other variable, and the derivatives of
  non-state variables that the flat equations differentiate (for the self-check);
  ``deriv → dx`` the derivatives alone (integrator stages);
* ``init   → (R, dR/dy)``: initial equations plus loop residuals, Jacobian over
  ``y = (free states, z)``;
* ``bind(p) → p`` computes dependent parameters; ``start(p) → (x0, z0)`` state starts
  and loop guesses, from parameters.

Linear loops are solved symbolically (exact); nonlinear ones are left to Newton. The
event functions ``gm_event``, ``gm_ind``, ``gm_sample`` are in :mod:`fmus.eventcode`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import casadi as ca
from modelica.ir import nodes as ir
from modelica.ir.flat import FlatVariable
from modelica.lang import unparse_equation, unparse_expr

from fmus.branchwise import Switch
from fmus.errors import ModelError
from fmus.eventcode import event_functions
from fmus.exprs import subexpressions
from fmus.frontend import Frontend
from fmus.strings import StringParameter
from fmus.symbolic import UnsupportedExpression, to_sx

__all__ = ["Assertion", "Model", "Variable", "translate"]

_LINEAR_SOLVE_MAX = 8  # larger linear loops go to Newton, which solves them in one step


@dataclass
class Variable:
    """One FMU variable: ``vr`` is its index in the value array."""

    name: str
    vr: int
    segment: str
    causality: str
    variability: str
    initial: str | None
    start: float | None
    unit: str = ""
    description: str = ""
    minimum: float | None = None
    maximum: float | None = None
    nominal: float | None = None
    derivative_of: int | None = None
    type: str = "Real"
    """Real, Integer or Boolean (the last two for discrete variables and parameters; enumerations are Integer)."""


@dataclass(frozen=True)
class Assertion:
    """One ``assert(condition, message, level)``: ``gm_assert`` returns its condition (1 holds)."""

    message: str
    level: str        # "error" or "warning"
    file: str
    line: int


@dataclass
class Model:
    """What code generation and packaging need."""

    name: str
    description: str
    experiment: object
    variables: list[Variable]
    sizes: dict[str, int]
    functions: dict[str, ca.Function]
    z_names: list[str]
    x_free: list[int]
    """Indices of the states the initial equations determine (the first unknowns of ``gm_init``)."""
    param_start_states: list[int]
    check: ca.Function
    check_labels: list[str] = field(default_factory=list)
    origin: tuple[str, int] = ("", 0)
    """Where the model class is declared (file, line), for errors without a better place."""
    dependencies: dict[int, list[int]] = field(default_factory=dict)
    """vr of each output and derivative → vrs of the states and inputs it reads."""
    jac_rows: list[int] = field(default_factory=list)
    """vrs of the rows of ``gm_jac`` (derivatives, then outputs)."""
    asserts: list[Assertion] = field(default_factory=list)
    """The model's ``assert``s, in the order of ``gm_assert``'s outputs."""
    weak_relations: list[int] = field(default_factory=list)
    """Per event indicator: 1 for ``>=``/``<=`` (true at zero), 0 for ``>``/``<``."""
    c_functions: str = ""
    """C source of the functions translated to C, which CasADi's code calls (:mod:`fmus.cfunctions`)."""
    switches: list[Switch] = field(default_factory=list)
    """If-chains solved branch by branch, in the order of ``check``'s ``branch`` output."""
    boolean_parameters: list[int] = field(default_factory=list)
    """Indices in ``p`` of the Boolean parameters (the self-check takes both values)."""
    p_free: list[int] = field(default_factory=list)
    """Indices in ``p`` of the parameters with fixed=false, the next unknowns of ``gm_init`` (then the loops')."""
    terminations: list[str] = field(default_factory=list)
    """``file:line: message`` of each ``terminate()``, in the order of ``gm_event``'s ``stop``."""
    delay_slots: list[int] = field(default_factory=list)
    """Index in ``d`` of each ``delay()``'s hidden variable, in the order of ``gm_delay``'s outputs."""
    strings: list[StringParameter] = field(default_factory=list)
    """String parameters, value references ``len(variables) + 1 + k`` (after FMI 3's ``time``)."""
    relation_modes: list[int] = field(default_factory=list)
    """Per event indicator: index in ``d`` of the hidden Boolean holding its relation between events, or -1."""

    def string_vr(self, k: int) -> int:
        """Value reference of String parameter ``k``."""
        return len(self.variables) + 1 + k

    def offset(self, segment: str) -> int:
        order = ["p", "x", "dx", "u", "w", "d"]
        return sum(self.sizes[s] for s in order[: order.index(segment)])


class _Env(Mapping[str, ca.SX]):
    """Variable name → SX, resolving alias-eliminated names lazily (aliases may chain)."""

    def __init__(self, aliases: Mapping[str, ir.Expr]) -> None:
        self.values: dict[str, ca.SX] = {}
        self.aliases = aliases
        self._resolving: set[str] = set()

    def __getitem__(self, name: str) -> ca.SX:
        if name in self.values:
            return self.values[name]
        if name in self.aliases and name not in self._resolving:
            self._resolving.add(name)
            try:
                self.values[name] = to_sx(self.aliases[name], self)
            finally:
                self._resolving.discard(name)
            return self.values[name]
        raise KeyError(name)

    def __iter__(self) -> Iterator[str]:
        return iter({**dict.fromkeys(self.aliases), **self.values})

    def __len__(self) -> int:
        return len(set(self.values) | set(self.aliases))


def _where(fe: Frontend, node: object, word: str) -> tuple[str, int]:
    span = getattr(node, "span", None)
    if span is not None:
        return span.file, span.line
    return fe.sources.locate(word, fe.model)


def _sx(fe: Frontend, expr: ir.Expr, env: Mapping[str, ca.SX], origin: object, der=None) -> ca.SX:
    try:
        return to_sx(expr, env, der)
    except UnsupportedExpression as exc:
        file, line = _where(fe, origin, exc.name)
        raise ModelError(f"{exc} (in {unparse_expr(expr)[:120]})", file, line) from None


def _number(fn: ca.Function, *args) -> list[float]:
    return [float(v) for v in ca.DM(fn(*args)).full().ravel()]


def _literal(expr: ir.Expr | None) -> float | None:
    match expr:
        case ir.RealLiteral(value=v) | ir.IntLiteral(value=v):
            return float(v)
        case ir.BoolLiteral(value=v):
            return 1.0 if v else 0.0
        case ir.Unary(op="-", operand=ir.RealLiteral(value=v) | ir.IntLiteral(value=v)):
            return -float(v)
        case _:
            return None


def _parameters(fe: Frontend, params: list[FlatVariable]) -> tuple[ca.SX, ca.SX, list[bool]]:
    """Symbols ``p`` and the bound values (dependent parameters as expressions of others)."""
    p = ca.SX.sym("p", len(params))
    index = {v.name: i for i, v in enumerate(params)}
    bound: dict[str, ca.SX] = {}
    resolving: set[str] = set()
    for v in params:
        if isinstance(v.binding, ir.Array):  # the modifier sits on the component's declaration
            file, line = fe.sources.locate(v.name.split(".")[0], fe.model)
            raise ModelError(f"array modifier on {v.name!r}: the front end binds the whole array to each "
                             f"element; give the elements one by one or set the default in the class", file, line)
    independent = [_literal(v.binding) is not None or v.binding is None for v in params]

    class Bound(Mapping[str, ca.SX]):
        def __getitem__(self, name: str) -> ca.SX:
            i = index[name]
            if independent[i]:
                return p[i]
            if name not in bound:
                if name in resolving:
                    file, line = fe.sources.locate(name, fe.model)
                    raise ModelError(f"parameter {name!r} is defined in terms of itself", file, line)
                resolving.add(name)
                bound[name] = _sx(fe, params[i].binding, self, params[i], None)
            return bound[name]

        def __iter__(self):
            return iter(index)

        def __len__(self):
            return len(index)

    env = Bound()
    values = _column([env[v.name] for v in params])
    return p, values, independent


def _solve_blocks(fe: Frontend, env: _Env) -> tuple[ca.SX, list[str], ca.SX]:
    """Walk the sorted blocks, filling ``env``; return the nonlinear unknowns z, their names, residuals r.

    Assignments are substituted; linear loops (up to ``_LINEAR_SOLVE_MAX`` unknowns) are solved
    symbolically; the rest keep symbols z whose residuals r the runtime drives to zero.
    """
    z_parts, z_names, residuals = [], [], []
    for block in fe.system.blocks:
        if block.assignment is not None:
            env.values[block.unknowns[0]] = _sx(fe, block.assignment, env, block.equations[0])
            continue
        zb = ca.SX.sym(f"z{len(z_names)}", len(block.unknowns))
        saved = dict(env.values)
        env.values.update({n: zb[i] for i, n in enumerate(block.unknowns)})
        for name, expr in block.torn:
            env.values[name] = _sx(fe, expr, env, block.equations[0])
        r = ca.vertcat(*[_sx(fe, e.lhs, env, e) - _sx(fe, e.rhs, env, e) for e in block.equations])
        jac = ca.jacobian(r, zb)
        if not ca.depends_on(jac, zb) and zb.numel() <= _LINEAR_SOLVE_MAX:
            solution = ca.solve(jac, -ca.substitute(r, zb, ca.SX.zeros(zb.shape)))
            env.values = saved
            env.values.update({n: solution[i] for i, n in enumerate(block.unknowns)})
            for name, expr in block.torn:
                env.values[name] = _sx(fe, expr, env, block.equations[0])
        else:
            z_parts.append(zb)
            z_names.extend(block.unknowns)
            residuals.append(r)
    return _column(z_parts), z_names, _column(residuals)


def _column(parts: list[ca.SX]) -> ca.SX:
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)


def _nonstate_derivatives(fe: Frontend, names: list[str], value, inputs: list[FlatVariable],
                          t: ca.SX, x: ca.SX, u: ca.SX, z: ca.SX, r: ca.SX, dx: ca.SX) -> ca.SX:
    """der(v) of the non-states the flat equations differentiate, by the chain rule.

    Never from the front end's own der_ aliases: it silently drops der(input) terms there. An
    input's derivative is its companion input ``der(u)`` where the model has one; a variable
    that depends on an input without one is refused. Loop unknowns move with the states and
    inputs implicitly: dz/dt = -(dr/dz)^-1 (dr/dx dx/dt + dr/du du/dt + dr/dt).
    """
    position = {v.name: i for i, v in enumerate(inputs)}
    companion = {source: name for name, source in fe.input_derivatives.items()}
    du = _column([u[position[companion[v.name]]] if v.name in companion else ca.SX(0) for v in inputs])
    moving = ca.vertcat(x, u)
    rate = ca.vertcat(dx, du)

    def total(expr: ca.SX) -> ca.SX:
        return ca.mtimes(ca.jacobian(expr, moving), rate) + ca.jacobian(expr, t)

    dz = ca.solve(ca.jacobian(r, z), -total(r)) if z.numel() else z
    out = []
    for name in names:
        expr = value(name, None)
        used = [v.name for i, v in enumerate(inputs) if v.name not in companion and ca.depends_on(expr, u[i])]
        if used:
            file, line = fe.sources.locate(name, fe.model)
            raise ModelError(f"der({name}) needs the time derivative of input(s) {', '.join(used)}, which an FMU "
                             f"does not receive: write der() of the input itself in the equations (it becomes the "
                             f"input der(...)), or restate them", file, line)
        out.append(total(expr) + (ca.mtimes(ca.jacobian(expr, z), dz) if z.numel() else 0))
    return _column(out)


def _starts(fe: Frontend, params: list[FlatVariable], names: list[str], p: ca.SX) -> ca.SX:
    """Start values of ``names`` (states, loop unknowns) as expressions of the parameters."""
    penv = {v.name: p[i] for i, v in enumerate(params)}
    by_name = {v.name: v for v in fe.flat.variables}

    def start_of(name: str) -> ca.SX:
        var = by_name.get(name)
        if var is None or var.start is None:
            return ca.SX(0.0)
        try:
            return to_sx(var.start, penv)
        except UnsupportedExpression as exc:
            file, line = fe.sources.locate(name, fe.model)
            raise ModelError(f"start value of {name!r} must depend on parameters only ({exc})", file, line) from None

    return _column([start_of(n) for n in names])


def _initial_system(fe: Frontend, env: _Env, states: list[str], x: ca.SX, params: list[FlatVariable],
                    p: ca.SX, p_free: list[int], anchored: dict[int, ca.SX]) -> tuple[list[ca.SX], list[int]]:
    """Initial-equation residuals and the states they determine.

    The states are matched structurally among those without fixed=true; the others keep their
    start values (as Modelica tools do when initial conditions are under-specified). Every
    parameter with fixed=false (``p_free``, indices in ``p``) must be determined by them. A state
    with fixed=true whose start value reads such a parameter (``anchored``: index → start) is
    one more unknown, with the initial equation ``x = start``.
    """
    system = fe.system
    by_name = {v.name: v for v in fe.flat.variables}
    ie = [_sx(fe, e.lhs, env, e) - _sx(fe, e.rhs, env, e) for e in system.initial_equations]
    ie += [x[i] - start for i, start in anchored.items()]
    candidates = [i for i, s in enumerate(states) if by_name[s].fixed is not True or i in anchored] if ie else []
    matched = _match_initial(ie, [x[i] for i in candidates] + [p[j] for j in p_free])
    x_free = [candidates[k] for k in matched if k < len(candidates)]
    undetermined = [params[j].name for k, j in enumerate(p_free) if len(candidates) + k not in matched]
    if undetermined:
        file, line = fe.sources.locate(undetermined[0], fe.model)
        raise ModelError(f"parameter {undetermined[0]!r} has fixed=false but no initial equation determines it",
                         file, line)
    if len(matched) != len(ie):
        file, line = _where(fe, system.initial_equations[0], "initial")
        free = ", ".join([states[i] for i in candidates] + [params[j].name for j in p_free]) or "none"
        raise ModelError(f"initial system is over-determined: {len(ie)} initial equations can determine only "
                         f"{len(matched)} of the states without fixed=true and parameters with fixed=false "
                         f"({free})", file, line)
    return ie, x_free


def _variable_table(fe: Frontend, params, independent, p_free, states, inputs, local_vars, p_default, x_default,
                    x_free, discrete, d_default, n_indicators) -> list[Variable]:
    """The FMU's variables in value-reference order: p | x | dx | u | w | d."""
    by_name = {v.name: v for v in fe.flat.variables}
    variables: list[Variable] = []

    def add(var: FlatVariable | None, name: str, segment: str, causality: str, variability: str,
            initial: str | None, start: float | None, derivative_of: int | None = None, unit: str | None = None) -> None:
        variables.append(Variable(
            name=name.replace(", ", ","), vr=len(variables), segment=segment, causality=causality,
            variability=variability, initial=initial, start=start,
            unit=unit if unit is not None else (var.unit if var else ""), description=var.comment if var else "",
            minimum=_literal(var.minimum) if var else None, maximum=_literal(var.maximum) if var else None,
            nominal=_literal(var.nominal) if var else None, derivative_of=derivative_of))

    for i, v in enumerate(params):
        if v.variability == "constant" or v.name in fe.structural:
            add(v, v.name, "p", "local", "constant", "exact", p_default[i])
        elif i in p_free:  # computed by the initial equations; its start is Newton's guess (not declared)
            add(v, v.name, "p", "calculatedParameter", "fixed", "calculated", p_default[i])
        elif independent[i]:
            add(v, v.name, "p", "parameter", "fixed", "exact", p_default[i])
        else:
            add(v, v.name, "p", "calculatedParameter", "fixed", "calculated", None)
        variables[-1].type = v.base_type if v.base_type in ("Integer", "Boolean") else "Real"
    x_vr0 = len(variables)
    for i, s in enumerate(states):
        causality = "output" if by_name[s].causality == "output" else "local"
        add(by_name[s], s, "x", causality, "continuous", "approx" if i in x_free else "exact", float(x_default[i]))
    for i, s in enumerate(states):
        add(None, f"der({s})", "dx", "local", "continuous", "calculated", None, derivative_of=x_vr0 + i,
            unit=_der_unit(by_name[s].unit))
    for v in inputs:
        source = fe.input_derivatives.get(v.name)
        add(v, v.name, "u", "input", "continuous", None, _literal(v.start) or 0.0,
            derivative_of=next(w.vr for w in variables if w.name == source) if source else None)
    for v in local_vars:
        add(v, v.name, "w", "output" if v.causality == "output" else "local", "continuous", "calculated", None)
    for k in range(n_indicators):
        add(None, f"_eventIndicator[{k + 1}]", "w", "local", "continuous", "calculated", None)
    delayed = {dl.name for dl in fe.discrete.delays}
    for v, start in zip(discrete, d_default):
        if v.name in delayed:  # set by the runtime at every evaluation (fmus.delays)
            add(v, v.name, "d", "local", "continuous", "calculated", None)
            continue
        if v.causality == "input":  # set by the importer at events (fmus.events)
            if v.start is not None and _literal(v.start) is None:
                file, line = fe.sources.locate(v.name, fe.model)
                raise ModelError(f"the start value of input {v.name!r} must be a literal", file, line)
            add(v, v.name, "d", "input", "discrete", None, _literal(v.start) or 0.0)
        else:
            add(v, v.name, "d", "output" if v.causality == "output" else "local", "discrete", "exact", start)
        variables[-1].type = v.base_type
    return variables


def translate(fe: Frontend) -> Model:
    """Build the CasADi functions and variable table of a causalized model.

    Raises
    ------
    ModelError
        An expression we cannot translate, an initial system that does not balance,
        a start value that depends on something other than parameters.
    """
    flat, system = fe.flat, fe.system
    params = [v for v in flat.variables if v.is_constant]
    states = list(system.states)
    discrete = list(fe.discrete.variables)
    d_names = {v.name for v in discrete}
    inputs = [v for v in flat.variables if v.causality == "input" and not v.is_constant and v.name not in d_names]
    p_free = [i for i, v in enumerate(params) if v.fixed is False and v.variability != "constant"]
    for v in (params[i] for i in p_free):
        if v.binding is not None:
            file, line = fe.sources.locate(v.name, fe.model)
            raise ModelError(f"parameter {v.name!r} has fixed=false and a binding: give its value by an initial "
                             f"equation instead", file, line)

    t = ca.SX.sym("t")
    p, p_bound, independent = _parameters(fe, params)
    x = ca.SX.sym("x", len(states))
    u = ca.SX.sym("u", len(inputs))
    d = ca.SX.sym("d", len(discrete))
    env = _Env(system.aliases)
    env.values.update({v.name: d[i] for i, v in enumerate(discrete)})
    env.values["time"] = t
    env.values.update({v.name: p[i] for i, v in enumerate(params)})
    env.values.update({s: x[i] for i, s in enumerate(states)})
    env.values.update({v.name: u[i] for i, v in enumerate(inputs)})
    z, z_names, r = _solve_blocks(fe, env)

    def value(name: str, origin: object) -> ca.SX:
        try:
            return env[name]
        except KeyError:
            file, line = _where(fe, origin, name)
            raise ModelError(f"variable {name!r} is not determined by the causalized model", file, line) from None

    dx = _column([value(system.derivative[s], None) for s in states])
    local_vars = [v for v in flat.variables if not v.is_constant and v.causality != "input" and v.name not in set(states)]
    w = _column([value(v.name, None) for v in local_vars])
    der_names = sorted({n for e in flat.equations for n in _der_targets(e)} - set(states))
    dv = _nonstate_derivatives(fe, der_names, value, inputs, t, x, u, z, r, dx)

    x0, z0 = _starts(fe, params, states, p), _starts(fe, params, z_names, p)
    by_name = {v.name: v for v in flat.variables}
    param_start = [i for i, s in enumerate(states) if _literal(by_name[s].start) is None and by_name[s].start is not None]
    free_p = _column([p[j] for j in p_free])
    anchored = {k: x0[k] for k, s in enumerate(states)  # a start known only once those parameters are
                if p_free and by_name[s].fixed is True and ca.depends_on(ca.substitute(x0[k], p, p_bound), free_p)}
    ie, x_free = _initial_system(fe, env, states, x, params, p, p_free, anchored)
    y = ca.vertcat(*[x[i] for i in x_free], *[p[i] for i in p_free], z)
    # the parameters bound to a fixed=false one follow it while the initial equations are solved
    R = ca.vertcat(*ie, r) if ie else r
    R = ca.substitute(R, p, p_bound) if p_free else R
    d0 = _starts(fe, params, [v.name for v in discrete], p)
    for j in p_free:  # a discrete start is taken before the initial equations are solved
        late = [v.name for k, v in enumerate(discrete) if ca.depends_on(ca.substitute(d0[k], p, p_bound), p[j])]
        if late:
            file, line = fe.sources.locate(late[0], fe.model)
            raise ModelError(f"the start value of {late[0]!r} depends on {params[j].name!r}, a parameter with "
                             f"fixed=false: use an initial equation for {late[0]!r} instead", file, line)

    args = [t, x, u, p, z, d]
    names = ["t", "x", "u", "p", "z", "d"]
    asserts, conditions = _asserts(fe, env)
    try:
        events, n_conditions, indicators, stops = event_functions(fe.discrete, env, args, names, states,
                                               lambda e, scope, origin: _sx(fe, e, scope, origin), p,
                                               [v.name for v in params])
    except ValueError as exc:
        raise ModelError(str(exc), *fe.sources.locate("reinit", fe.model)) from None
    w = ca.vertcat(w, indicators)  # readable too: FMI 3 declares event indicators as variables
    delay_slots = [[v.name for v in discrete].index(dl.name) for dl in fe.discrete.delays]
    relation_modes = [-1 if m is None else [v.name for v in discrete].index(m) for m in fe.discrete.modes]
    events.update(_delay_functions(fe, env, args, names, p, params, [x[i] for i in x_free], delay_slots))
    functions = {
        "assert": ca.Function("gm_assert", args, [conditions], names, ["ok"]),
        "resid": ca.Function("gm_resid", args, [r, ca.densify(ca.jacobian(r, z))], names, ["r", "J"]),
        "eval": ca.Function("gm_eval", args, [dx, w, dv], names, ["dx", "w", "dv"]),
        # derivatives alone: what the integrator's stages need, without the readable locals
        "deriv": ca.Function("gm_deriv", args, [dx], names, ["dx"]),
        "init": ca.Function("gm_init", args, [R, ca.densify(ca.jacobian(R, y))], names, ["R", "J"]),
        "bind": ca.Function("gm_bind", [p], [p_bound], ["p"], ["pb"]),
        "start": ca.Function("gm_start", [p], [x0, z0], ["p"], ["x0", "z0"]),
        "d_start": ca.Function("gm_dstart", [p], [d0], ["p"], ["d0"]),
        **events,
    }
    for fn in functions.values():
        if fn.has_free():
            raise ModelError(f"internal: free symbols {fn.get_free()} in {fn.name()}", fe.model)

    # Default numbers: parameter values (bound), starts.
    p_default = [(_literal(v.binding) if v.binding is not None else (_literal(v.start) or 0.0)) for v in params]
    p_default = _number(functions["bind"], [0.0 if d is None else d for d in p_default])
    x_default, _ = (ca.DM(a).full().ravel() for a in functions["start"](p_default))
    d_default = _number(functions["d_start"], p_default)
    variables = _variable_table(fe, params, independent, p_free, states, inputs, local_vars, p_default, x_default,
                                x_free, discrete, d_default, indicators.numel())

    check, labels = _flat_check(fe, params, states, inputs, local_vars, der_names, discrete, indicators.numel())
    d_inputs = [i for i, v in enumerate(discrete) if v.causality == "input"]
    dependencies = _dependencies(variables, dx, w, x, u, z, r, _column([d[i] for i in d_inputs]))
    jac_rows = [v.vr for v in variables if v.segment == "dx" or v.causality == "output"]
    functions["jac"] = _jacobian(variables, jac_rows, args, names, dx, w, x, u, z, r)
    sizes = {"p": len(params), "x": len(states), "dx": len(states), "u": len(inputs), "w": len(local_vars) + indicators.numel(),
             "z": len(z_names), "dv": len(der_names), "y": len(x_free) + len(p_free) + len(z_names), "R": R.numel(),
             "d": len(discrete), "c": n_conditions, "delay": len(delay_slots), "g": len(fe.discrete.relations), "s": len(fe.discrete.samples)}
    return Model(fe.model.split(".")[-1], fe.description, fe.experiment, variables, sizes, functions,
                 z_names, x_free, param_start, check, labels, fe.sources.locate(fe.model.split(".")[-1]),
                 dependencies, jac_rows, asserts, [int(r.op in (">=", "<=")) for r in fe.discrete.relations],
                 fe.c_functions, list(fe.switches),
                 [i for i, v in enumerate(params) if v.base_type == "Boolean" and independent[i]],
                 p_free, [":".join(map(str, _where(fe, s, "terminate"))) + f": {s.call.args[0].value}" for s in stops],
                 delay_slots, list(fe.strings), relation_modes)


def _delay_functions(fe: Frontend, env: Mapping[str, ca.SX], args: list[ca.SX], names: list[str], p: ca.SX,
                     params: list[FlatVariable], free_states: list[ca.SX], slots: list[int]) -> dict[str, ca.Function]:
    """``gm_delay(t, x, u, p, z, d) → e``, the delayed expressions, and ``gm_delaytime(p) → (T, Tmax)``.

    Refuses what the runtime's history of states and discrete values cannot give (:mod:`fmus.delays`).
    """
    t, x, u, _, z, d = args
    penv = {v.name: p[i] for i, v in enumerate(params)}
    exprs, times, maxima = [], [], []
    for delay in fe.discrete.delays:
        file, line = fe.sources.locate("delay", fe.model)
        e = _sx(fe, delay.expr, env, delay.call)
        for what, symbols in (("an unknown of a nonlinear loop", z),
                              ("another delay()", ca.vertcat(*[d[k] for k in slots]) if slots else ca.SX(0, 1)),
                              ("a state the initial equations determine", _column(free_states))):
            if symbols.numel() and ca.depends_on(e, symbols):
                raise ModelError(f"delay() of an expression that reads {what} is not supported (its past values "
                                 f"are not kept)", file, line)
        try:
            times.append(to_sx(delay.delay_time, penv))
            maxima.append(to_sx(delay.delay_max, penv) if delay.delay_max is not None else times[-1])
        except UnsupportedExpression:
            raise ModelError("the delay time of delay() must be a parameter expression", file, line) from None
        exprs.append(e)
    return {"delay": ca.Function("gm_delay", args, [_column(exprs)], names, ["e"]),
            "delay_time": ca.Function("gm_delaytime", [p], [_column(times), _column(maxima)], ["p"], ["T", "Tmax"])}


def _asserts(fe: Frontend, env: Mapping[str, ca.SX]) -> tuple[list[Assertion], ca.SX]:
    """The asserts as (message, level, where) and their conditions as one SX column.

    The front end keeps no position on a flattened assert: its line is where its message is written.
    """
    out, conditions = [], []
    for a in fe.flat.asserts:
        message = a.message.value if isinstance(a.message, ir.StringLiteral) else unparse_expr(a.message)
        level = "warning" if isinstance(a.level, ir.Ref) and a.level.parts[-1] == "warning" else "error"
        if a.level is not None and not isinstance(a.level, ir.Ref):
            file, line = fe.sources.locate("assert", fe.model)
            raise ModelError(f"assert level {unparse_expr(a.level)!r}: only AssertionLevel.error or .warning", file, line)
        file, line = _message_line(fe, message)
        conditions.append(_sx(fe, a.condition, env, a))
        out.append(Assertion(message, level, file, line))
    return out, _column(conditions)


def _message_line(fe: Frontend, message: str) -> tuple[str, int]:
    quoted = '"' + message.replace('"', '\\"')
    for file, text in fe.sources.texts.items():
        for number, line in enumerate(text.splitlines(), 1):
            if quoted in line:
                return file, number
    return fe.sources.locate("assert", fe.model)


def _jacobian(variables: list[Variable], rows: list[int], args, names, dx, w, x, u, z, r) -> ca.Function:
    """``gm_jac → d(rows)/d(x, u)``, dense, for directional derivatives.

    Rows are the derivatives and outputs (``rows`` gives their vrs); the loop unknowns are
    differentiated implicitly, dz/dk = -(dr/dz)^-1 dr/dk.
    """
    segment = {seg: [v.vr for v in variables if v.segment == seg] for seg in ("x", "dx", "w")}
    exprs = []
    for vr in rows:
        for seg, vector in (("dx", dx), ("w", w), ("x", x)):
            if vr in segment[seg]:
                exprs.append(vector[segment[seg].index(vr)])
    f = _column(exprs)
    known = ca.vertcat(x, u)
    total = ca.jacobian(f, known)
    if z.numel():
        total = total - ca.mtimes(ca.jacobian(f, z), ca.solve(ca.jacobian(r, z), ca.jacobian(r, known)))
    return ca.Function("gm_jac", args, [ca.densify(total)], names, ["J"])


def _dependencies(variables: list[Variable], dx: ca.SX, w: ca.SX, x: ca.SX, u: ca.SX, z: ca.SX,
                  r: ca.SX, d_inputs: ca.SX) -> dict[int, list[int]]:
    """Structural dependencies of outputs and derivatives on states and inputs (by vr).

    ``d_inputs`` are the symbols of the Integer and Boolean inputs (in ``d``). A variable that
    reads a nonlinear-loop unknown depends on everything the loop reads.
    """
    known = ca.vertcat(x, u)
    known_vr = [v.vr for v in variables if v.segment in ("x", "u")]
    known_vr += [v.vr for v in variables if v.segment == "d" and v.causality == "input"]

    def structural(expr: ca.SX) -> set[int]:  # a Boolean read in a condition has no derivative: depends_on
        return set(ca.jacobian(expr, known).sparsity().get_col()) | {
            known.numel() + k for k in range(d_inputs.numel()) if ca.depends_on(expr, d_inputs[k])}

    loop = structural(r) if z.numel() else set()

    def reads(expr: ca.SX) -> set[int]:
        direct = structural(expr)
        if z.numel() and ca.depends_on(expr, z):
            direct |= loop
        return direct

    out: dict[int, list[int]] = {}
    index = {seg: [v for v in variables if v.segment == seg] for seg in ("x", "dx", "w")}
    for v in variables:
        if v.segment == "dx":
            expr = dx[index["dx"].index(v)]
        elif v.segment == "w" and v.causality == "output":
            expr = w[index["w"].index(v)]
        elif v.segment == "x" and v.causality == "output":
            out[v.vr] = [v.vr]
            continue
        else:
            continue
        out[v.vr] = sorted(known_vr[k] for k in reads(expr))
    return out


def _match_initial(equations: list[ca.SX], unknowns: list[ca.SX]) -> list[int]:
    """Unknowns (indices in ``unknowns``) solved by the initial equations: a maximum bipartite matching on dependency."""
    depends = [[i for i, y in enumerate(unknowns) if ca.depends_on(eq, y)] for eq in equations]
    owner: dict[int, int] = {}

    def augment(k: int, seen: set[int]) -> bool:
        for i in depends[k]:
            if i not in seen:
                seen.add(i)
                if i not in owner or augment(owner[i], seen):
                    owner[i] = k
                    return True
        return False

    for k in range(len(equations)):
        augment(k, set())
    return sorted(owner)


def _der_unit(unit: str) -> str:
    return f"{unit}/s" if unit else ""


def _der_targets(eq: ir.Equal) -> Iterator[str]:
    for side in (eq.lhs, eq.rhs):
        for node in subexpressions(side):
            if isinstance(node, ir.Call) and node.name == "der" and node.args and isinstance(node.args[0], ir.Ref):
                yield node.args[0].name


def _flat_check(fe: Frontend, params, states, inputs, local_vars, der_names,
                discrete, n_indicators: int) -> tuple[ca.Function, list[str]]:
    """The flat (pre-causalization) equations as a function of *values*.

    Independent of the causalized graph: every flat variable is its own symbol, so the
    self-check feeds it numbers computed by the generated C code.
    Returns ``check(t, p, x, dx, u, w, dv, d) → (lhs, rhs, branch)`` and one label per equation;
    ``branch`` is the index of the branch taken in each of ``fe.switches``.
    """
    t = ca.SX.sym("t")
    groups = {k: ca.SX.sym(k, n) for k, n in
              (("p", len(params)), ("x", len(states)), ("dx", len(states)), ("u", len(inputs)),
               ("w", len(local_vars) + n_indicators), ("dv", len(der_names)), ("d", len(discrete)))}
    env: dict[str, ca.SX] = {"time": t}
    env.update({v.name: groups["p"][i] for i, v in enumerate(params)})
    env.update({s: groups["x"][i] for i, s in enumerate(states)})
    env.update({v.name: groups["u"][i] for i, v in enumerate(inputs)})
    env.update({v.name: groups["w"][i] for i, v in enumerate(local_vars)})
    env.update({v.name: groups["d"][i] for i, v in enumerate(discrete)})
    ders = {s: groups["dx"][i] for i, s in enumerate(states)}
    ders.update({n: groups["dv"][i] for i, n in enumerate(der_names)})
    lhs, rhs, labels = [], [], []

    for eq in fe.flat.equations:
        lhs.append(_sx(fe, eq.lhs, env, eq, ders.__getitem__))
        rhs.append(_sx(fe, eq.rhs, env, eq, ders.__getitem__))
        span = getattr(eq, "span", None)
        where = f"{span.file}:{span.line}" if span else "(connect)"
        labels.append(f"{where}: {" ".join(unparse_equation(eq)).strip()}")
    order = ["p", "x", "dx", "u", "w", "dv", "d"]
    branches = [_branch(fe, switch, env, ders.__getitem__) for switch in fe.switches]
    fn = ca.Function("check", [t] + [groups[k] for k in order], [ca.vertcat(*lhs), ca.vertcat(*rhs), _column(branches)],
                     ["t"] + order, ["lhs", "rhs", "branch"])
    return fn, labels


def _branch(fe: Frontend, switch: Switch, env: Mapping[str, ca.SX], der) -> ca.SX:
    """The index of the branch of ``switch`` that holds (0 for the first)."""
    index = ca.SX(len(switch.conditions))
    for k in reversed(range(len(switch.conditions))):
        index = ca.if_else(_sx(fe, switch.conditions[k], env, None, der), k, index)
    return index
