"""Which equation of the model a refusal of the front end is about, when its message does not say.

``modelica`` 0.0.205 refuses some equations without saying where (``array shapes (2, 2) and
(1, 1) do not match in an equation``). Such a refusal comes from one equation alone, so the
model is flattened again with only some of its equations until one is left that still gets
the same refusal: its line is where the message belongs. A refusal that stays when the model
has no equations of its own (a declaration, a component's class) is not located here.

An equation refused that calls a function no class answers (``Modelica.Math.Matrices.solve``
with no library loaded) is refused for that: the front end leaves such a call in place and
then reports what follows from it, usually shapes that do not match.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from modelica.ir import nodes as ir
from modelica.ir.flatten import FlattenError, Scope

from fmus.errors import ModelError
from fmus.exprs import nodes
from fmus.symbolic import SUPPORTED_CALLS

__all__ = ["located"]

# The built-in operators and functions of the specification (3.7, 10.3, 16), which no class defines.
_BUILTIN = SUPPORTED_CALLS | frozenset("""
    abs sign sqrt div mod rem ceil floor integer Integer String Boolean Real sin cos tan asin acos atan atan2 sinh cosh
    tanh exp log log10 der delay cardinality homotopy semiLinear inStream actualStream spatialDistribution
    getInstanceName initial terminal noEvent smooth sample pre edge change reinit assert terminate ndims size scalar
    vector matrix identity diagonal zeros ones fill linspace min max sum product transpose outerProduct symmetric
    cross skew cat array promote previous hold Clock subSample superSample shiftSample backSample noClock firstTick
    interval""".split())


def _with_equations(program: ir.Program, path: list[str], keep: tuple[ir.Equation, ...]) -> ir.Program:
    def visit(cls: ir.Class, rest: list[str]) -> ir.Class:
        if not rest:
            return dataclasses.replace(cls, equations=keep)
        return dataclasses.replace(cls, classes=tuple(visit(c, rest[1:]) if c.name == rest[0] else c
                                                      for c in cls.classes))
    return ir.Program(tuple(visit(c, path[1:]) if c.name == path[0] else c for c in program.classes))


def _equations(program: ir.Program, path: list[str]) -> tuple[ir.Equation, ...] | None:
    classes, found = program.classes, None
    for part in path:
        found = next((c for c in classes if c.name == part), None)
        if found is None:
            return None
        classes = found.classes
    return found.equations


def _culprit(program: ir.Program, model: str, message: str,
             flatten: Callable[[ir.Program], object]) -> ir.Equation | None:
    """The equation of ``model`` that alone gets the front end's refusal ``message``.

    Parameters
    ----------
    program : modelica.ir.Program
        The program the refusal came from.
    model : str
        The model being built (only its own equations are tried).
    message : str
        The refusal.
    flatten : callable
        Flattens a program the way the refusal was got.

    Returns
    -------
    ir.Equation or None
        None when the refusal does not come from one of the model's equations.
    """
    path = model.split(".")
    equations = _equations(program, path)
    if not equations:
        return None

    def refused(keep: tuple[ir.Equation, ...]) -> bool:
        try:
            flatten(_with_equations(program, path, keep))
        except FlattenError as exc:
            return str(exc) == message
        except (ModelError, RecursionError):  # another refusal: not the one looked for
            return False
        return False

    if refused(()):
        return None
    candidates = equations
    while len(candidates) > 1:
        half = candidates[:len(candidates) // 2]
        candidates = half if refused(half) else candidates[len(half):]
    return candidates[0] if refused(candidates) else None


def _unknown_call(equation: ir.Equation, program: ir.Program, model: str) -> str | None:
    """The first function the equation calls that is neither built in nor a class in the model's scope."""
    classes, chain = program.classes, []
    for part in model.split("."):
        found = next((c for c in classes if c.name == part), None)
        if found is None:
            return None
        chain.insert(0, found)
        classes = found.classes
    for node in nodes(equation):
        if isinstance(node, ir.Call) and node.name not in _BUILTIN and not node.name.startswith("Connections."):
            try:
                Scope(program, tuple(chain)).resolve(node.name)
            except (FlattenError, RecursionError):
                return node.name
    return None


def located(program: ir.Program, model: str, message: str, flatten: Callable[[ir.Program], object]) -> ModelError | None:
    """The front end's refusal ``message`` at the line of the equation of ``model`` it comes from.

    Parameters
    ----------
    program : modelica.ir.Program
        The program the refusal came from.
    model : str
        The model being built (only its own equations are tried).
    message : str
        The refusal, which says no line.
    flatten : callable
        Flattens a program the way the refusal was got.

    Returns
    -------
    ModelError or None
        The refusal at the equation's line (a call of an unknown function there instead, if
        there is one); None when it does not come from one of the model's equations.
    """
    equation = _culprit(program, model, message, flatten)
    if equation is None:
        return None
    span = next((n.span for n in nodes(equation) if getattr(n, "span", None) is not None), None)
    if span is None:
        return None
    unknown = _unknown_call(equation, program, model)
    if unknown is not None:
        message = f"function {unknown!r} is unknown: no class of that name is found in the loaded sources"
    return ModelError(message, span.file, span.line)
