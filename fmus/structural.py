"""Parameters that fix a size, a ``for`` range or an if-equation's branch: constants of the FMU.

The front end evaluates such a (structural) parameter when it flattens: ``Real x[n]`` has as
many elements as ``n`` had then, ``for i in 1:n`` as many equations, ``if useX then`` one
branch (unless :mod:`fmus.rewrite` restated the if-equations, which keeps both). Were ``n`` settable in the FMU, setting it would change the value where ``n`` is also
read (``h = 1 / n``) and nothing of the structure: a silently inconsistent model. Here they are
found on the classes the model instantiates (its own, its bases', its components', with their
flat names), with the parameters their values come from (``F f(n = N)`` makes ``N`` structural
too), and the translator declares them constants.
"""

from __future__ import annotations

from modelica.ir import nodes as ir
from modelica.ir.flat import FlatModel
from modelica.ir.flatten import FlattenError, Found, Scope

from fmus.exprs import nodes

__all__ = ["structural_parameters"]

_BUILTIN = frozenset({"Real", "Integer", "Boolean", "String"})
_DEPTH = 40


def _structural_refs(cls: ir.Class, if_equations: bool) -> set[str]:
    """Names read in ``cls``'s array sizes, ``for`` ranges and (if decided when flattened) if-equation conditions."""
    places: list[object] = [c.dimensions for c in cls.components]
    for node in nodes((cls.equations, cls.initial_equations, cls.algorithms, cls.initial_algorithms)):
        if isinstance(node, ir.ForEquation | ir.ForStatement):
            places.append(node.over)
        elif isinstance(node, ir.IfEquation) and if_equations:
            places += [b.condition for b in node.branches]
    return {n.name for n in nodes(tuple(places)) if isinstance(n, ir.Ref)}


def _walk(program: ir.Program, found: Found, prefix: str, out: set[str], depth: int, ifs: bool) -> None:
    if depth > _DEPTH:
        return  # a class containing itself: the front end refuses it
    cls, scope = found.cls, Scope(program, found.chain)
    out.update(prefix + name for name in _structural_refs(cls, ifs))
    for base in cls.extends:
        _visit(program, scope, base.type_name, prefix, out, depth, ifs)
    for c in cls.components:
        if c.type_name not in _BUILTIN and not c.dimensions:
            _visit(program, scope, c.type_name, f"{prefix}{c.name}.", out, depth, ifs)


def _visit(program: ir.Program, scope: Scope, name: str, prefix: str, out: set[str], depth: int, ifs: bool) -> None:
    try:
        found = scope.resolve(name)
    except (FlattenError, RecursionError):
        return
    if isinstance(found, Found):
        _walk(program, found, prefix, out, depth + 1, ifs)


def structural_parameters(program: ir.Program, model: str, flat: FlatModel, *, if_equations: bool) -> frozenset[str]:
    """Flat names of the parameters that fix the model's structure (see above).

    Parameters
    ----------
    program : modelica.ir.Program
        The program that was flattened.
    model : str
        The model built.
    flat : modelica.ir.flat.FlatModel
        Its flat model (for the names and the bindings between parameters).
    if_equations : bool
        Whether the front end decided the if-equations when it flattened (their conditions
        are then structural); when they were restated as if-expressions, both branches stay.
    """
    names: set[str] = set()
    try:
        root = Scope(program).resolve(model)
    except (FlattenError, RecursionError):
        return frozenset()
    if isinstance(root, Found):
        _walk(program, root, "", names, 0, if_equations)
    params = {v.name: v for v in flat.variables if v.variability == "parameter"}
    structural, todo = set(), [n for n in names if n in params]
    while todo:
        name = todo.pop()
        if name in structural:
            continue
        structural.add(name)
        binding = params[name].binding
        todo += [n.name for n in nodes(binding) if isinstance(n, ir.Ref) and n.name in params]
    return frozenset(structural)
