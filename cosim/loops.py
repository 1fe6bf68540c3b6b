"""Algebraic loops: make the outputs of a loop's slaves consistent with their inputs.

The unknowns ``x`` are the Real outputs the loop's slaves publish (their slots in the
algorithm's value table). One evaluation ``g(x)`` sets every loop input from ``x`` (with the
connections' gain and offset) and reads the outputs back; the loop is solved when
``|g(x) - x| <= rtol |x| + atol`` element-wise.

* ``"newton"`` (default): Newton's method on ``r(x) = g(x) - x`` with the Jacobian
  ``dg/dx - I``. Each slave contributes ``d outputs / d inputs``: from the FMU's directional
  derivatives when its model description says it provides them
  (``providesDirectionalDerivative`` / ``providesDirectionalDerivatives``), else by forward
  finite differences on its inputs. A step that does not reduce ``|r|`` is halved (at most
  :data:`MAX_HALVINGS` times), which keeps Newton from overshooting on nonlinear loops.
* ``"fixed-point"``: ``x <- x + w (g(x) - x)`` with relaxation ``w``, sweeping the slaves in
  order (Gauss–Seidel); converges when the loop gain times ``w`` contracts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.errors import ScenarioError, SlaveError

__all__ = ["LoopOptions", "LoopSolver", "METHODS"]

METHODS = ("newton", "fixed-point")
MAX_HALVINGS = 8

_EPS = math.sqrt(np.finfo(float).eps)


@dataclass(frozen=True)
class LoopOptions:
    """How algebraic loops are solved (the scenario's ``[experiment.algebraic_loops]``).

    Parameters
    ----------
    method : {"newton", "fixed-point"}
    relaxation : float
        ``w`` of the fixed-point iteration, in (0, 1].
    rtol, atol : float
        Convergence test ``|g(x) - x| <= rtol |x| + atol`` per unknown.
    max_iterations : int
        Newton steps or fixed-point sweeps per solve.
    """

    method: str = "newton"
    relaxation: float = 1.0
    rtol: float = 1e-10
    atol: float = 1e-12
    max_iterations: int = 100

    def __post_init__(self) -> None:
        for key in ("relaxation", "rtol", "atol", "max_iterations"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ScenarioError(f"algebraic loop {key} must be a number, got {value!r}")
        if self.method not in METHODS:
            raise ScenarioError(f"algebraic loop method {self.method!r} is not one of {', '.join(METHODS)}")
        if not 0.0 < float(self.relaxation) <= 1.0:
            raise ScenarioError(f"algebraic loop relaxation must be in (0, 1], got {self.relaxation!r}")
        if int(self.max_iterations) < 1:
            raise ScenarioError(f"algebraic loop max_iterations must be at least 1, got {self.max_iterations!r}")


@dataclass
class _Stats:
    solves: int = 0
    iterations: int = 0
    max_iterations: int = 0
    jacobians: dict[str, int] = field(default_factory=lambda: {"directional": 0, "finite differences": 0})


class LoopSolver:
    """Solve one loop of a :class:`cosim.algorithm.FixedStepAlgorithm` at communication points.

    Parameters
    ----------
    algorithm : FixedStepAlgorithm
        Owner of the value table ``V`` and of the input transfer.
    entries : list
        The algorithm's entries of the loop's slaves, in stepping order.
    labels : list of str
        The loop's connections, for messages.
    options : LoopOptions
    """

    def __init__(self, algorithm: Any, entries: list, labels: list[str], options: LoopOptions) -> None:
        self.alg, self.entries, self.labels, self.options = algorithm, entries, labels, options
        self.slots = [e.out_off + j for e in entries for j in range(len(e.out_names))]
        column = {slot: k for k, slot in enumerate(self.slots)}
        # per entry: (first row in x, [(input position, column in x, gain)] for inputs driven by the loop)
        self._wiring = []
        row = 0
        for e in entries:
            driven = [(p, column[i], g) for p, (i, g, _) in enumerate(e.plan) if i in column]
            self._wiring.append((row, driven))
            row += len(e.out_names)
        self.stats = _Stats()

    def statistics(self) -> dict[str, Any]:
        """Solves, iterations (total and worst) and Jacobians by kind, for the run's info."""
        s = self.stats
        return {"connections": list(self.labels), "method": self.options.method, "solves": s.solves,
                "iterations": s.iterations, "max_iterations": s.max_iterations, "jacobians": dict(s.jacobians)}

    def solve(self, t: float) -> None:
        """Make the loop consistent at time ``t`` (s).

        Raises
        ------
        SlaveError
            When it does not converge; the message names the loop's connections and the time.
        """
        if self.options.method == "newton":
            it, change, note = self._newton(t)
        else:
            it, change, note = self._fixed_point(t)
        s = self.stats
        s.solves += 1
        s.iterations += it
        s.max_iterations = max(s.max_iterations, it)
        if note is None:
            return
        raise SlaveError(self.entries[0].slave.name,
                         f"algebraic loop through {'; '.join(self.labels)} did not converge in {it} "
                         f"{self.options.method} iterations (last change {change:.3g}; {note})", time=t)

    # --- the loop as a function --------------------------------------------------------------
    def _x(self) -> np.ndarray:
        V = self.alg.V
        return np.array([V[i] for i in self.slots])

    def _g(self, x: np.ndarray, t_ns: int) -> np.ndarray:
        """Outputs for inputs set from ``x`` (Jacobi: every input sees ``x``)."""
        V = self.alg.V
        for slot, v in zip(self.slots, x.tolist()):
            V[slot] = v
        out = []
        for e in self.entries:
            self.alg._transfer(e)
            e.slave.evaluate_outputs(t_ns)
            if e.out_handle is not None:
                out.extend(e.slave.get_reals(e.out_handle))
        return np.array(out, dtype=float)

    def _converged(self, x: np.ndarray, r: np.ndarray) -> bool:
        o = self.options
        return bool(np.all(np.abs(r) <= o.rtol * np.abs(x) + o.atol))

    # --- Newton ------------------------------------------------------------------------------
    def _newton(self, t: float) -> tuple[int, float, str | None]:
        t_ns = round(t * 1e9)
        x = self._x()
        y = self._g(x, t_ns)
        r = y - x
        norm = float(np.max(np.abs(r), initial=0.0))
        for it in range(1, self.options.max_iterations + 1):
            if not math.isfinite(norm):
                return it, norm, "the loop's outputs are not finite"
            if self._converged(x, r):
                self._publish(y)
                return it - 1, norm, None
            jac = self._jacobian(x, t_ns) - np.eye(len(x))
            try:
                dx = np.linalg.solve(jac, -r)
            except np.linalg.LinAlgError:
                return it, norm, "its Jacobian is singular: the loop has no unique solution here"
            step = 1.0
            for _ in range(MAX_HALVINGS + 1):
                x_new = x + step * dx
                y_new = self._g(x_new, t_ns)
                r_new = y_new - x_new
                norm_new = float(np.max(np.abs(r_new), initial=0.0))
                if norm_new < norm or self._converged(x_new, r_new):
                    break
                step *= 0.5
            x, y, r, norm = x_new, y_new, r_new, norm_new
        if self._converged(x, r):
            self._publish(y)
            return self.options.max_iterations, norm, None
        return self.options.max_iterations, norm, f"max_iterations is {self.options.max_iterations}"

    def _publish(self, y: np.ndarray) -> None:
        V = self.alg.V
        for slot, v in zip(self.slots, y.tolist()):
            V[slot] = v

    def _jacobian(self, x: np.ndarray, t_ns: int) -> np.ndarray:
        """``dg/dx`` at ``x`` (the slaves' inputs are set from ``x`` by the last evaluation)."""
        n = len(x)
        jac = np.zeros((n, n))
        for e, (row, driven) in zip(self.entries, self._wiring):
            if not driven or e.out_handle is None:
                continue
            inputs = [e.in_names[p] for p, _, _ in driven]
            d = e.slave.output_jacobian(e.out_names, inputs)
            if d is None:
                d = self._finite_differences(e, [p for p, _, _ in driven], t_ns)
                self.stats.jacobians["finite differences"] += 1
            else:
                self.stats.jacobians["directional"] += 1
            rows = slice(row, row + len(e.out_names))
            for q, (_, col, gain) in enumerate(driven):
                jac[rows, col] += gain * np.asarray(d)[:, q]
        return jac

    def _finite_differences(self, e: Any, positions: list[int], t_ns: int) -> np.ndarray:
        """Forward differences of a slave's outputs in the given inputs, then its inputs restored."""
        V = self.alg.V
        u = [V[i] * g + o for i, g, o in e.plan]
        y0 = np.array(e.slave.get_reals(e.out_handle), dtype=float)
        d = np.zeros((len(y0), len(positions)))
        for q, p in enumerate(positions):
            du = _EPS * max(1.0, abs(u[p]))
            pert = list(u)
            pert[p] += du
            e.slave.set_reals(e.in_handle, pert)
            e.slave.evaluate_outputs(t_ns)
            d[:, q] = (np.array(e.slave.get_reals(e.out_handle), dtype=float) - y0) / du
        e.slave.set_reals(e.in_handle, u)
        e.slave.evaluate_outputs(t_ns)
        return d

    # --- fixed point -------------------------------------------------------------------------
    def _fixed_point(self, t: float) -> tuple[int, float, str | None]:
        t_ns = round(t * 1e9)
        V, w = self.alg.V, float(self.options.relaxation)
        change = float("nan")
        for it in range(1, self.options.max_iterations + 1):
            x = self._x()
            for e in self.entries:
                self.alg._transfer(e)
                e.slave.evaluate_outputs(t_ns)
                if e.out_handle is None:
                    continue
                for j, y in enumerate(list(e.slave.get_reals(e.out_handle))):
                    old = V[e.out_off + j]
                    V[e.out_off + j] = old + w * (y - old) if w != 1.0 else y
            r = self._x() - x
            change = float(np.max(np.abs(r), initial=0.0))
            if not math.isfinite(change):
                return it, change, "the iteration diverged: a loop gain above 1 needs relaxation or method = 'newton'"
            if self._converged(x, r):
                return it, change, None
        return (self.options.max_iterations, change,
                f"relaxation {w:g}: the loop gain times the relaxation must be below 1 in magnitude, "
                "or use method = 'newton'")
