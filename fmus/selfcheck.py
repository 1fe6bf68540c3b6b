"""Build-time self-check: the compiled model must satisfy the *flat* equations.

The compiled shared library is loaded with ctypes and evaluated at random points (states,
inputs, parameters, time) through the same C path the FMU uses (parameter binding, Newton
on loops, CasADi-generated code). The numbers are substituted into the flat equations as
written before causalization (:func:`fmus.translate._flat_check`, one symbol per variable,
independent of the causalized graph). Any residual beyond round-off means the front end or
the translator changed the model's meaning, and the build is refused naming the equation.
"""

from __future__ import annotations

import ctypes
import logging
from pathlib import Path

import numpy as np

from fmus.errors import SelfCheckError
from fmus.translate import Model

__all__ = ["self_check"]

log = logging.getLogger(__name__)

_RTOL = 1e-8  # residual relative to the equation's own magnitude; trap 1 gives O(1)
_POINTS = 24
_EXTRA = 200  # further points at most, drawn until every branch of a switch was verified


def _array(n: int) -> ctypes.Array:
    return (ctypes.c_double * max(n, 1))()


def _random_point(model: Model, rng: np.random.Generator) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    s = model.sizes
    p = np.array([v.start if v.start is not None else 0.0 for v in model.variables[: s["p"]]], float)
    free = np.array([v.causality == "parameter" for v in model.variables[: s["p"]]])
    factor = rng.uniform(0.7, 1.3, s["p"])
    p = np.where(free, np.where(p != 0, p * factor, rng.uniform(-0.1, 0.1, s["p"])), p)
    booleans = [i for i in model.boolean_parameters if free[i]]
    p[booleans] = rng.integers(0, 2, len(booleans))  # a Boolean parameter's modes are both checked
    states = [v for v in model.variables if v.segment == "x"]
    x0 = np.array([v.start or 0.0 for v in states], float)
    scale = np.array([max(abs(v.start or 0.0), v.nominal or 1.0) for v in states], float)
    x = x0 + 0.5 * scale * rng.standard_normal(s["x"])
    u = rng.standard_normal(s["u"])
    exp = model.experiment
    t = float(rng.uniform(exp.start_time, exp.stop_time))
    # discrete variables: Reals about their starts, Integers and Booleans among their possible values
    discrete = [v for v in model.variables if v.segment == "d"]
    d = np.array([rng.integers(0, 2) if v.type == "Boolean" else rng.integers(-3, 4) if v.type == "Integer"
                  else (v.start or 0.0) + rng.standard_normal() for v in discrete], float)
    return t, p, x, u, d


def _refuse_dead_modes(model: Model, modes: list[tuple[np.ndarray, bool]]) -> None:
    """Refuse a Boolean mode in which no random point could be evaluated.

    Points that cannot be evaluated are tolerated (a random state may leave the model's domain),
    but not when all of them share one value of a discrete Boolean: in that mode the generated
    code is never checked, and a mistranslation there (e.g. a division by a coefficient that is
    zero in that mode) would give NaN at run time.
    """
    discrete = [v for v in model.variables if v.segment == "d"]
    for k, var in enumerate(discrete):
        if var.type != "Boolean":
            continue
        for value in (0.0, 1.0):
            tried = [ok for d, ok in modes if d[k] == value]
            if len(tried) >= 3 and not any(tried):
                raise SelfCheckError(f"self-check could not evaluate the model at any of the {len(tried)} random "
                                     f"points with {var.name} = {'true' if value else 'false'} (it is verified only "
                                     f"in the other mode): refusing to build", *model.origin)


def _verify(model: Model, lib: ctypes.CDLL, rng: np.random.Generator) -> tuple[np.ndarray, str | None, np.ndarray]:
    """One random point: its discrete values, why it could not be evaluated (None if it was), the
    branch taken in each switch.

    Raises
    ------
    SelfCheckError
        A flat equation is violated at the point.
    """
    s = model.sizes
    t, p, x, u, d = _random_point(model, rng)
    cp, cx, cu, cd = _array(s["p"]), _array(s["x"]), _array(s["u"]), _array(s["d"])
    cp[: s["p"]], cx[: s["x"]], cu[: s["u"]], cd[: s["d"]] = list(p), list(x), list(u), list(d)
    dx, w, dv = _array(s["x"]), _array(s["w"]), _array(s["dv"])
    status = lib.fmus_evaluate(ctypes.c_double(t), cp, cx, cu, cd, dx, w, dv)
    if status != 0:
        return d, lib.fmus_message().decode(errors="replace"), np.array([])
    values = [np.array(a[:n], float) for a, n in ((cp, s["p"]), (cx, s["x"]), (dx, s["x"]), (cu, s["u"]),
                                                   (w, s["w"]), (dv, s["dv"]), (cd, s["d"]))]
    if not all(np.all(np.isfinite(v)) for v in values):
        return d, "non-finite values", np.array([])
    lhs, rhs, branch = (np.array(a).ravel() for a in model.check(t, *values))
    residual = np.abs(lhs - rhs)
    bound = _RTOL * (1.0 + np.maximum(np.abs(lhs), np.abs(rhs)))
    bad = np.flatnonzero(~(residual <= bound))
    if bad.size:
        k = int(bad[0])
        label = model.check_labels[k]
        where, _, text = label.partition(": ")
        file, _, line = where.rpartition(":")
        message = (f"self-check failed: the generated code violates the flat equation '{text}' "
                   f"(|lhs - rhs| = {residual[k]:.3g} at t = {t:.4g}); the model was mistranslated, "
                   f"refusing to build")
        if where == "(connect)":
            raise SelfCheckError(message + " [equation generated by a connect()]", *model.origin)
        raise SelfCheckError(message, file, int(line) if line.isdigit() else 0)
    return d, None, branch


def _unverified_branch(model: Model, taken: list[np.ndarray]) -> tuple[int, int] | None:
    """(switch, branch) of a branch no verified point took, or None."""
    for k, switch in enumerate(model.switches):
        seen = {int(b[k]) for b in taken}
        missing = [j for j in range(switch.branches) if j not in seen]
        if missing:
            return k, missing[0]
    return None


def self_check(model: Model, library: Path, seed: int = 20261213) -> int:
    """Evaluate the compiled model at random points and verify every flat equation.

    Every branch of an if-chain solved branch by branch (:mod:`fmus.branchwise`) must be taken
    at one verified point at least: more points are drawn (up to :data:`_EXTRA`) until it is.

    Parameters
    ----------
    model : Model
        The translated model (carries the flat-equation check function).
    library : Path
        The compiled shared library of the FMU.
    seed : int
        Random points are reproducible from it.

    Returns
    -------
    int
        Number of points verified.

    Raises
    ------
    SelfCheckError
        A flat equation is violated (named with file:line), the model could not be
        evaluated at most points, or a branch was never verified.
    """
    lib = ctypes.CDLL(str(library))
    lib.fmus_evaluate.restype = ctypes.c_int
    lib.fmus_message.restype = ctypes.c_char_p
    rng = np.random.default_rng(seed)
    failures, taken = [], []
    modes: list[tuple[np.ndarray, bool]] = []  # each point's discrete values, and whether it was verified
    for n in range(_POINTS + _EXTRA):
        if n >= _POINTS and _unverified_branch(model, taken) is None:
            break
        d, failure, branch = _verify(model, lib, rng)
        modes.append((d, failure is None))
        if failure is None:
            taken.append(branch)
        else:
            failures.append(failure)
    _refuse_dead_modes(model, modes)
    verified = len(taken)
    if verified < len(modes) // 2:
        raise SelfCheckError(f"self-check could evaluate the model at only {verified} of {len(modes)} random points "
                             f"(e.g. {failures[0] if failures else '?'})", *model.origin)
    missing = _unverified_branch(model, taken)
    if missing is not None:
        switch = model.switches[missing[0]]
        raise SelfCheckError(f"self-check reached no point in branch {missing[1] + 1} of the if-equation at "
                             f"{switch.file}:{switch.line} in {len(modes)} random points: that branch's code would "
                             f"be unverified, refusing to build", switch.file, switch.line)
    log.info("self-check: %d random points verified against %d flat equations", verified, len(model.check_labels))
    return verified
