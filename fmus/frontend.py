"""Flatten and causalize a model with the ``modelica`` front end, guarding its known traps.

* Trap 1 of ``shared/notes/fmu-pipeline.md``: alias elimination folds piecewise-constant
  expressions of unknowns (``if v > 0 then a else b``, ``sign(v)``) into constants. Wrapping
  the *whole* expression in ``noEvent(...)`` keeps it intact (measured: wrapping only the
  condition does not), so :func:`guard_discontinuities` does that before causalization.
  Relations outside ``noEvent`` are hidden Booleans by then (their values since the last
  event, :mod:`fmus.events`); those inside are read as written, and the wrapping keeps
  them from being folded. The self-check (:mod:`fmus.selfcheck`) still verifies the
  result against the flat equations.
* The discrete part (``when``, discrete variables) is split off before causalization
  (:mod:`fmus.events`); ``der(u)`` of an input becomes a companion input first
  (:mod:`fmus.input_derivatives`).
* Where the front end's tearing divides by a coefficient that is zero in one branch of an
  if-equation (its branches determine different variables), or refuses such a block, the
  blocks coupled through if-equations are solved branch by branch (:mod:`fmus.branchwise`)
  and causalized again. The Frontend keeps the flat model as it was before, for the self-check.
* Constructs we cannot translate are refused here, with file and line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel
from modelica.ir.flatten import FlattenError
from modelica.ir.rewrite import names
from modelica.ir.system import System
from modelica.sim import CausalizationError, causalize, flatten

from fmus.array_types import expand_array_types
from fmus.branchwise import Switch, solve_branchwise
from fmus.builtin_externals import restate_builtin_calls
from fmus.cfunctions import c_source, extract
from fmus.culprit import located
from fmus.declarations import equations_from_declarations
from fmus.der_expressions import differentiate_expressions
from fmus.elements import ElementError, address_elements
from fmus.encapsulated import check_encapsulated
from fmus.enumerations import enumeration_ordinals, enumeration_ranges
from fmus.errors import ModelError
from fmus.function_records import split_function_records
from fmus.loops import explain
from fmus.modifiers import index_array_modifiers, spread_each
from fmus.opensizes import fix_open_sizes
from fmus.outer_attributes import resolve_outer_attributes
from fmus.records import split_records
from fmus.redeclare import redeclare_extends
from fmus.events import Discrete, split
from fmus.exprs import subexpressions
from fmus.input_chain import through_inputs
from fmus.input_derivatives import companion_inputs
from fmus.piecewise import vanishes_in_a_branch
from fmus.rewrite import restate
from fmus.scalarize import scalarize_arrays
from fmus.source import Sources, shipped_msl_hint
from fmus.strings import StringParameter, split_strings
from fmus.structural import structural_parameters
from fmus.validate import check_classes, validate
from fmus.whenstatements import WhenStatementError, check_whens

__all__ = ["Experiment", "Frontend", "analyse", "guard_discontinuities"]

# Calls whose value is piecewise constant in their argument: the ones trap 1 folds.
_PIECEWISE_CALLS = frozenset({"sign", "floor", "ceil", "integer", "div", "mod", "rem"})
_RELATIONS = frozenset({"<", "<=", ">", ">=", "==", "<>", "and", "or"})


@dataclass(frozen=True)
class Experiment:
    """The model's ``experiment`` annotation (defaults where absent)."""

    start_time: float = 0.0
    stop_time: float = 1.0
    tolerance: float = 1e-6
    interval: float | None = None


@dataclass(frozen=True)
class Frontend:
    """Everything the translator needs about one model."""

    model: str
    flat: FlatModel
    system: System
    experiment: Experiment
    description: str
    sources: Sources
    discrete: Discrete
    input_derivatives: dict[str, str]
    """Companion input ``der(u)`` → the input ``u`` it is the derivative of."""
    c_functions: str = ""
    """C source of the functions translated to C (:mod:`fmus.cfunctions`), compiled into the FMU."""
    switches: tuple[Switch, ...] = ()
    """If-chains solved branch by branch (:mod:`fmus.branchwise`): the self-check covers each branch."""
    strings: tuple[StringParameter, ...] = ()
    """String parameters (:mod:`fmus.strings`): not in ``flat``, exposed as FMI String parameters."""
    structural: frozenset[str] = frozenset()
    """Parameters that fix sizes, ranges or branches (:mod:`fmus.structural`): constants of the FMU."""


def _wrap(node: ir.Expr) -> ir.Expr:
    return ir.Call(name="noEvent", args=(node,))


def guard_discontinuities(node: ir.Expr, inside: bool = False) -> ir.Expr:
    """Wrap every piecewise-constant sub-expression in ``noEvent(...)``, once."""
    match node:
        case ir.Call(name="noEvent" | "smooth"):
            args = tuple(guard_discontinuities(a, True) for a in node.args)
            return replace(node, args=args)
        case ir.Call():
            args = tuple(guard_discontinuities(a, inside) for a in node.args)
            new = replace(node, args=args)
            return new if inside or node.name not in _PIECEWISE_CALLS else _wrap(new)
        case ir.IfExpr():
            new = ir.IfExpr(
                guard_discontinuities(node.condition, True),
                guard_discontinuities(node.then, inside),
                guard_discontinuities(node.otherwise, inside),
            )
            return new if inside else _wrap(new)
        case ir.Binary():
            new = replace(node, lhs=guard_discontinuities(node.lhs, inside or node.op in _RELATIONS),
                          rhs=guard_discontinuities(node.rhs, inside or node.op in _RELATIONS))
            return new if inside or node.op not in _RELATIONS else _wrap(new)
        case ir.Unary():
            new = replace(node, operand=guard_discontinuities(node.operand, inside or node.op == "not"))
            return new if inside or node.op != "not" else _wrap(new)
        case _:
            return node


def _find_class(program: ir.Program, dotted: str) -> ir.Class | None:
    classes: tuple[ir.Class, ...] = program.classes
    found = None
    for part in dotted.split("."):
        found = next((c for c in classes if c.name == part), None)
        if found is None:
            return None
        classes = found.classes
    return found


def _literal(mod: ir.Modification | None) -> float | None:
    if mod is None or mod.value is None:
        return None
    value = mod.value
    sign = 1.0
    if isinstance(value, ir.Unary) and value.op == "-":
        sign, value = -1.0, value.operand
    if isinstance(value, ir.RealLiteral | ir.IntLiteral):
        return sign * float(value.value)
    return None


def _experiment(cls: ir.Class) -> Experiment:
    annotation = cls.annotation
    entries = annotation.entries.get("experiment") if annotation else None
    if entries is None:
        return Experiment()
    get = {k: _literal(v) for k, v in entries.entries.items()}
    default = Experiment()
    return Experiment(
        start_time=get.get("StartTime") if get.get("StartTime") is not None else default.start_time,
        stop_time=get.get("StopTime") if get.get("StopTime") is not None else default.stop_time,
        tolerance=get.get("Tolerance") if get.get("Tolerance") is not None else default.tolerance,
        interval=get.get("Interval"),
    )


def _located(sources: Sources, message: str, fallback: str, scope: str) -> ModelError:
    """A front-end message turned into ``file:line: message``, locating a quoted name in it."""
    match = re.search(r"(\S+\.mo):(\d+)", message)
    if match:
        return ModelError(message, match.group(1), int(match.group(2)))
    quoted = re.findall(r"'([^']+)'", message) or [fallback]
    file, line = sources.locate(quoted[0], scope)
    if "no nested class" in message or message.startswith("nothing named"):
        message += shipped_msl_hint(quoted[0])
    return ModelError(message, file, line)


def _check_whens(program: ir.Program, used: set[int], sources: Sources) -> None:
    """Refuse, in the class at fault, the ``when`` clauses of the classes the model uses that
    :func:`fmus.whenstatements.lift_whens` cannot restate (it leaves those as they are)."""
    pending = list(program.classes)
    while pending:
        cls = pending.pop()
        pending += cls.classes
        if id(cls) in used:
            try:
                check_whens(cls)
            except WhenStatementError as exc:
                raise ModelError(str(exc), *sources.locate(exc.word, cls.name)) from None


def _refuse_switching_modes(system: System, sources: Sources, model: str) -> None:
    """Several state sets whose pivot moves with the state: we would silently stay on one."""
    if len(system.modes) < 2:
        return
    constant = {v.name for v in system.parameters}
    for mode in system.modes:
        if mode.pivot is not None and set(names(mode.pivot)) - constant - {"time"}:
            file, line = sources.locate(model.split(".")[-1])
            sets = " / ".join("(" + ", ".join(m.states) + ")" for m in system.modes)
            raise ModelError(
                f"{model}: several state sets with a pivot that changes along the trajectory "
                f"({sets}): dynamic state selection is not supported", file, line)


def _piecewise_division(system: System, sources: Sources, model: str) -> ModelError | None:
    """The front end solving for a variable whose coefficient is zero in one branch of an ``if``.

    Its tearing isolates a variable from an equation where it appears in one branch only
    (``0 = if c then a - 1 else a - b + t`` solved for ``b``) by dividing by
    ``if c then 0 else 1``: not finite in that branch. The refusal is at the condition's line.
    """
    for block in system.blocks:
        solved = ([(block.unknowns[0], block.assignment)] if block.assignment is not None else []) + list(block.torn)
        for name, expr in solved:
            for node in subexpressions(expr):
                if isinstance(node, ir.Binary) and node.op == "/" and vanishes_in_a_branch(node.rhs):
                    spans = [n.span for n in subexpressions(node.rhs) if isinstance(n, ir.Ref) and n.span]
                    file, line = (spans[0].file, spans[0].line) if spans else sources.locate(name, model)
                    return ModelError(f"{name!r} would be solved from an equation whose coefficient of it is zero in "
                                      f"one branch of an if (an if-equation whose branches determine different "
                                      f"variables): write each branch as 'v = expression' for the same variables",
                                      file, line)
    return None


def _try_causalize(flat: FlatModel, sources: Sources, model: str) -> tuple[System | None, ModelError | None]:
    """The front end's causalization, or why it cannot be used (its refusal, a piecewise division)."""
    try:
        system = causalize(flat)
    except CausalizationError as exc:
        return None, _located(sources, str(exc), model, model)
    return system, _piecewise_division(system, sources, model)


def _guarded(flat: FlatModel) -> FlatModel:
    """``flat`` with :func:`guard_discontinuities` applied to both sides of every equation."""
    return replace(flat, equations=tuple(replace(e, lhs=guard_discontinuities(e.lhs), rhs=guard_discontinuities(e.rhs))
                                         for e in flat.equations))


def _flatten(program: ir.Program, model: str) -> tuple[FlatModel, bool]:
    """The front end's flatten on our restated program (see :mod:`fmus.rewrite`).

    Also whether the front end decided the if-equations' conditions itself (so they are
    parameter expressions, evaluated now: :mod:`fmus.structural`), rather than our restatement.
    """
    try:
        return flatten(restate(program, if_equations=False, model=model), model), True
    except FlattenError as exc:
        if "condition of an if-equation must be known" not in str(exc):
            raise
    try:
        return flatten(restate(program, if_equations=True, model=model), model), False
    except FlattenError as exc:
        if "condition of an if-equation must be known" in str(exc):
            raise FlattenError(f"{exc}; an if-equation whose condition changes during the simulation must have "
                               f"the same number of plain equations in every branch, else included") from None
        raise


def _causalize(flat: FlatModel, sources: Sources, model: str,
               guard: bool) -> tuple[FlatModel, dict[str, str], Discrete, System, tuple[Switch, ...]]:
    """Companion inputs, the discrete part split off, guards, then the front end's causalization,
    branch by branch (:mod:`fmus.branchwise`) where it would tear through a piecewise coefficient."""
    flat, input_derivatives = companion_inputs(flat)
    flat, discrete = split(flat, sources, model)
    if not flat.is_balanced():
        unknowns = [v.name for v in flat.unknowns]
        file, line = sources.locate(model.split(".")[-1])
        raise ModelError(f"model {model} is unbalanced: {len(flat.equations)} equations for "
                         f"{len(unknowns)} unknowns", file, line)
    unguarded = flat
    if guard:
        flat = _guarded(flat)
    system, refusal = _try_causalize(flat, sources, model)
    switches = ()
    if refusal is not None:
        # the self-check verifies the code against the flat equations as they were before solve_branchwise
        solvable, switches = solve_branchwise(unguarded, sources, model)
        if not switches:
            raise refusal
        system, refusal = _try_causalize(_guarded(solvable) if guard else solvable, sources, model)
        if refusal is not None:
            raise refusal
    return flat, input_derivatives, discrete, system, switches


def _causalize_through_inputs(flat: FlatModel, sources: Sources, model: str,
                              guard: bool) -> tuple[FlatModel, dict[str, str], Discrete, System, tuple[Switch, ...]]:
    """:func:`_causalize`, again with ``der`` through inputs restated where the result needs it.

    The states of the model as written say which ``der(v)`` the front end would take by
    differentiating an equation that holds an input (:mod:`fmus.input_chain`); a model it
    cannot causalize at all is retried with every such ``der`` restated (the front end
    finds ``der(sin(u))`` singular) with the variables of a fixed start value taken for the states, its
    own error kept if that does not help.
    """
    try:
        causal = _causalize(flat, sources, model, guard)
    except ModelError as exc:
        chained = through_inputs(flat, {v.name for v in flat.variables if v.fixed}, sources, model)
        if chained is flat:
            raise
        try:
            return _causalize(chained, sources, model, guard)
        except ModelError:
            raise exc from None
    system = causal[3]
    states = set(system.states)
    states |= {a for a, e in system.aliases.items() if isinstance(e, ir.Ref | ir.Unary) and set(names(e)) <= states}
    chained = through_inputs(flat, states, sources, model)
    return causal if chained is flat else _causalize(chained, sources, model, guard)


def analyse(sources: Sources, model: str, *, guard: bool = True) -> Frontend:
    """Flatten and causalize ``model``, refusing what we cannot translate.

    Parameters
    ----------
    sources : Sources
        Parsed program (see :func:`fmus.source.load`).
    model : str
        Qualified class name, e.g. ``StabilizedPlatform.Systems.PitchAxis``.
    guard : bool
        Apply :func:`guard_discontinuities` before causalization (only tests turn it off,
        to show the self-check catching the front end's trap).

    Raises
    ------
    ModelError
        Unknown class, unbalanced or singular model, unsupported construct; with file:line.
    """
    cls = _find_class(sources.program, model)
    if cls is None:
        file, line = sources.locate(model.split(".")[-1])
        raise ModelError(f"no class named {model!r} in the given sources", file, line)
    try:
        # `each` first: an array addressed element by element gives each element its share of the modifiers,
        # and before array types add their sizes to the components (an `each` value repeats over the component's own)
        program = split_records(redeclare_extends(address_elements(equations_from_declarations(expand_array_types(
            spread_each(enumeration_ranges(restate_builtin_calls(sources.program, sources)), sources.texts), model)),
            model)), model)
    except ElementError as exc:
        where = (exc.span.file, exc.span.line) if exc.span is not None else sources.locate(exc.word, model)
        raise ModelError(str(exc), *where) from None
    used = check_classes(program, sources, model)
    check_encapsulated(sources, used, program)
    _check_whens(program, used, sources)
    program, found = extract(fix_open_sizes(program, model), sources)
    program = split_function_records(program, found)
    try:
        flat, decided = _flatten(program, model)
    except FlattenError as exc:
        clearer = explain(sources.program, str(exc), model)
        if clearer is not None:
            raise ModelError(str(clearer), *sources.locate(clearer.word, clearer.scope)) from None
        at_equation = None if re.search(r"\.mo:\d+", str(exc)) else located(program, model, str(exc),
                                                                             lambda p: _flatten(p, model)[0])
        if at_equation is not None:
            raise at_equation from None
        raise _located(sources, str(exc), model, model) from None
    except RecursionError:  # a class that contains itself, directly or through its members
        file, line = sources.locate(model.split(".")[-1])
        raise ModelError(f"{model} cannot be flattened: a class contains itself (a component or extends of its "
                         f"own class, directly or through another class)", file, line) from None
    flat = enumeration_ordinals(index_array_modifiers(scalarize_arrays(resolve_outer_attributes(flat, program)),
                                                      sources, model),
                                lambda word: sources.locate(word, model))
    c_functions = c_source(found, flat)
    validate(flat, sources, model)
    flat = differentiate_expressions(flat, sources, model)
    flat, strings = split_strings(flat, sources, model)
    flat, input_derivatives, discrete, system, switches = _causalize_through_inputs(flat, sources, model, guard)
    _refuse_switching_modes(system, sources, model)
    return Frontend(model, flat, system, _experiment(cls), cls.comment or "", sources, discrete, input_derivatives,
                    c_functions, switches, strings, structural_parameters(program, model, flat, if_equations=decided))
