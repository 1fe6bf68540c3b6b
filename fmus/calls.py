"""Calls that do not fit the function they call, and functions assigning their inputs: refused at the line.

The front end neither inlines nor explains a call with an input too many, an input it does
not have, an input given twice or one missing (specification 12.4.1), so it used to end in
"function 'f' is not supported". An assignment to an input inside a function (12.2) was
read the same way. Here both are named for what they are.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

from modelica.ir import nodes as ir

from fmus.errors import ModelError
from fmus.exprs import nodes

__all__ = ["check_calls", "check_function_body"]


def _nodes(node: object, kind: type) -> Iterator:
    """Every ``kind`` node inside ``node`` (expressions, statements, modifications), depth first."""
    return (n for n in nodes(node) if isinstance(n, kind))


def _inputs(function: ir.Class) -> list[ir.Component]:
    return [c for c in function.components if c.causality == "input"]


def _mismatch(call: ir.Call, function: ir.Class) -> str | None:
    """What is wrong with ``call`` of ``function``, or None."""
    inputs = _inputs(function)
    names = [c.name for c in inputs]
    if len(call.args) > len(inputs):
        return f"{call.name} has {len(inputs)} input(s) and is called with {len(call.args)} arguments"
    for name, _ in call.named:
        if name not in names:
            return f"{call.name} has no input named {name!r} (its inputs: {', '.join(names) or 'none'})"
        if names.index(name) < len(call.args):
            return f"{call.name}: input {name!r} is given twice, by position and by name"
    named = {n for n, _ in call.named}
    missing = [c.name for c in inputs[len(call.args):] if c.name not in named and c.modification.value is None]
    return f"{call.name}: input {missing[0]!r} is not given and has no default" if missing else None


def check_calls(cls: ir.Class, function: Callable[[str], ir.Class | None],
                where: Callable[[object, str], tuple[str, int]]) -> None:
    """Refuse a call in ``cls`` (equations, algorithms, bindings) that does not fit its function.

    Parameters
    ----------
    cls : modelica.ir.Class
        The class whose calls are checked.
    function : callable
        ``function(name)``: the function class a call's name resolves to from ``cls``, or None
        (a built-in, a record constructor, a name the front end reports).
    where : callable
        ``where(item, name)``: file and line of an equation or declaration.

    Raises
    ------
    ModelError
        At the line of the equation or declaration holding the call.
    """
    items = [*cls.equations, *cls.initial_equations, *cls.algorithms, *cls.initial_algorithms,
             *cls.components]
    for item in items:
        for call in _nodes(item.modification if isinstance(item, ir.Component) else item, ir.Call):
            called = function(call.name)
            if called is None or called.extends:  # inputs inherited from a base function: not checked here
                continue
            problem = _mismatch(call, called)
            if problem:
                raise ModelError(problem, *where(item, call.name))


def check_function_body(function: ir.Class, qualified: str, where: Callable[[str], tuple[str, int]]) -> None:
    """Refuse an assignment to an input in the algorithm of ``function``.

    ``where(name)`` is the file and line of the first assignment to ``name`` in the function.

    Raises
    ------
    ModelError
        At the line of the input's name in the function.
    """
    inputs = {c.name for c in _inputs(function)}
    assigned = [s.target for s in _nodes(function.algorithms, ir.Assign)]
    assigned += [t for s in _nodes(function.algorithms, ir.CallStatement) for t in s.targets]
    for target in assigned:
        if isinstance(target, ir.Ref) and target.parts[0] in inputs:
            raise ModelError(f"{qualified} assigns its input {target.parts[0]!r}: a function's inputs are read-only",
                             *where(target.parts[0]))
