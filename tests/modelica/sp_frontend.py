"""Load the StabilizedPlatform library through the `modelica` front end and run it in Python.

What the front end does not do for us, done here and nowhere else:

* ``load_library``: `modelica.lang.parse` accepts and *discards* a ``within`` clause, and
  `flatten([...programs], "Lib.Sub.Model")` looks classes up only by nesting, so a library
  stored one class per file (``within Lib.Sub; model M ...``) cannot be flattened by
  passing one program per file (``FlattenError: 'Lib' has no nested class 'Sub'``).  We
  rebuild the nesting from the folder layout (``package.mo`` + ``package.order``), check
  that each file's ``within`` clause agrees with its folder, and hand flatten one Program.

* ``Evaluator``: an interpreter of the causalized `System` (explicit assignments, torn and
  implicit blocks solved by Newton with a finite-difference Jacobian).  It exists so the
  physics tests can execute the Modelica equations *now*, independently of the `fmus`
  compiler, and compare them with hand-derived reference implementations.  It is slow
  (pure Python, ~0.1 ms per evaluation) and only meant for short runs; long statistical
  runs use `linearize` on the (linear) filter parts.  It has no events: discrete variables
  keep their start values, so it runs the bearings' smooth friction (``stickSlip = false``
  unless a test sets it); the event-driven physics is tested on the FMUs.

* ``der(u)`` of an input ``u``: the front end takes it for an unknown nothing determines.
  ``input_derivatives`` restates each as an input of its own, named as the compiled FMUs
  name it (``der(u)``, ``der(u,2)`` for ``der(der(u))``), so the caller supplies the
  derivative with the other inputs.  ``der(v)`` of a variable defined from an input
  (``bearing.w_rel = der(phi_rel)`` with the bearing's support at the input angle
  ``theta_b``) the front end differentiates with the input held constant; it is first
  restated by the compiler's chain-rule pass (:func:`fmus.input_chain.through_inputs`), which
  this interpreter therefore shares with the FMUs: the hand-derived references
  (``reference_models.py``) are what check it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, is_dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from modelica.ir import nodes as ir
from modelica.lang import parse
from modelica.sim import causalize, flatten

from fmus.input_chain import through_inputs
from fmus.input_derivatives import companion_name  # the FMUs' names of derivative inputs
from fmus.source import load

LIBRARY = Path(__file__).resolve().parents[2] / "modelica" / "StabilizedPlatform"

_WITHIN = re.compile(r"^\s*within\s*([A-Za-z_][\w.]*)?\s*;", re.MULTILINE)


class LibraryLayoutError(ValueError):
    """A file's ``within`` clause, name or place in ``package.order`` disagrees with the folder."""


def _within(text: str) -> str:
    match = _WITHIN.search(text)
    if match is None:
        return "<missing>"
    return match.group(1) or ""


def _load_package(folder: Path, parent: str) -> ir.Class:
    pkg_file = folder / "package.mo"
    text = pkg_file.read_text()
    if _within(text) != parent:
        raise LibraryLayoutError(f"{pkg_file}: within {_within(text)!r}, expected {parent!r}")
    (cls,) = parse(text, str(pkg_file)).classes
    if cls.name != folder.name:
        raise LibraryLayoutError(f"{pkg_file}: package {cls.name!r} in folder {folder.name!r}")
    qualified = f"{parent}.{cls.name}" if parent else cls.name
    children: dict[str, ir.Class] = {}
    for path in sorted(folder.glob("*.mo")):
        if path.name == "package.mo":
            continue
        text = path.read_text()
        if _within(text) != qualified:
            raise LibraryLayoutError(f"{path}: within {_within(text)!r}, expected {qualified!r}")
        classes = parse(text, str(path)).classes
        if len(classes) != 1 or classes[0].name != path.stem:
            raise LibraryLayoutError(f"{path}: one class named {path.stem!r} expected")
        children[path.stem] = classes[0]
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        if (sub / "package.mo").exists():
            children[sub.name] = _load_package(sub, qualified)
    order_file = folder / "package.order"
    order = order_file.read_text().split() if order_file.exists() else sorted(children)
    if sorted(order) != sorted(children):
        raise LibraryLayoutError(
            f"{order_file}: lists {sorted(order)}, folder holds {sorted(children)}"
        )
    return replace(cls, classes=tuple(cls.classes) + tuple(children[n] for n in order))


@lru_cache(maxsize=4)
def load_library(root: Path = LIBRARY) -> ir.Program:
    """The whole library as one Program, nesting rebuilt from ``within`` + folders."""
    return ir.Program((_load_package(Path(root), ""),))


def _derivative_input(node, inputs: dict[str, object], found: dict[str, object]):
    """``node`` with ``der(u)`` of every input ``u`` read as the input ``der(u)`` (innermost first)."""
    if not is_dataclass(node):
        return tuple(_derivative_input(n, inputs, found) for n in node) if isinstance(node, tuple) else node
    node = replace(node, **{f.name: _derivative_input(getattr(node, f.name), inputs, found)
                            for f in fields(node) if f.name != "span"})
    if isinstance(node, ir.Call) and node.name == "der" and isinstance(node.args[0], ir.Ref) \
            and node.args[0].name in inputs.keys() | found.keys():
        source, name = (inputs | found)[node.args[0].name], companion_name(node.args[0].name)
        per_s = source.unit.removesuffix("/s") + "/s2" if source.unit.endswith("/s") else f"{source.unit}/s"
        found[name] = replace(source, name=name, unit=per_s, comment=f"time derivative: {name}")
        return ir.Ref((name,))
    return node


def input_derivatives(flat):
    """``flat`` with ``der(u)`` of each input ``u`` an input of its own, named ``der(u)``.

    Parameters
    ----------
    flat : FlatModel
        A model as the front end flattens it.

    Returns
    -------
    FlatModel
        The restated model: every ``der(u)`` in its equations a reference to the new input,
        declared after the model's own variables (unit: ``u``'s per second).
    """
    inputs = {v.name: v for v in flat.variables if v.causality == "input"}
    found: dict[str, object] = {}
    equations = _derivative_input(flat.equations, inputs, found)
    return replace(flat, variables=flat.variables + tuple(found.values()), equations=equations)


@lru_cache(maxsize=32)
def flat_and_system(model: str, extra: str | None = None):
    """Flatten and causalize ``model`` (``extra``: additional source text, e.g. a test model).

    The flat model has ``der(v)`` through inputs restated (:func:`fmus.input_chain.through_inputs`,
    given the states the front end picks for the model as written), then ``der(u)`` of its inputs
    restated as inputs (:func:`input_derivatives`).
    """
    programs = [load_library()]
    if extra is not None:
        programs.append(parse(extra, "<test model>"))
    flat = flatten(programs, model)
    states = causalize(input_derivatives(flat)).states
    flat = input_derivatives(through_inputs(flat, states, load([LIBRARY]), model))
    return flat, causalize(flat)


# ----------------------------------------------------------------------------------------
# Expression rendering to Python
# ----------------------------------------------------------------------------------------

_FUNCS = {
    "sin": "math.sin", "cos": "math.cos", "tan": "math.tan", "asin": "math.asin",
    "acos": "math.acos", "atan": "math.atan", "atan2": "math.atan2", "sinh": "math.sinh",
    "cosh": "math.cosh", "tanh": "math.tanh", "exp": "math.exp", "log": "math.log",
    "sqrt": "math.sqrt", "abs": "abs", "min": "min", "max": "max", "sign": "_sign",
}
_BINARY = {"+": "+", "-": "-", "*": "*", "/": "/", "^": "**", "<": "<", ">": ">",
           "<=": "<=", ">=": ">=", "==": "==", "<>": "!=", "and": "and", "or": "or"}


def _sign(x: float) -> float:
    return float(np.sign(x))


def render(node: ir.Expr) -> str:
    match node:
        case ir.Ref():
            return f"v[{node.name!r}]"
        case ir.RealLiteral() | ir.IntLiteral():
            return repr(float(node.value))
        case ir.BoolLiteral():
            return "True" if node.value else "False"
        case ir.Binary(op=op, lhs=lhs, rhs=rhs):
            return f"({render(lhs)} {_BINARY[op]} {render(rhs)})"
        case ir.Unary(op=op, operand=operand):
            return f"(not {render(operand)})" if op == "not" else f"({op}{render(operand)})"
        case ir.IfExpr(condition=c, then=a, otherwise=b):
            return f"({render(a)} if {render(c)} else {render(b)})"
        case ir.Call(name="noEvent", args=(arg,)):
            return render(arg)
        case ir.Call(name="smooth", args=(_, arg)):
            return render(arg)
        case ir.Call(name="der", args=(ir.Ref() as ref,)):
            return f"v[{('der_' + ref.name)!r}]"
        case ir.Call(name=name, args=args) if name in _FUNCS:
            return f"{_FUNCS[name]}({', '.join(render(a) for a in args)})"
    raise NotImplementedError(f"cannot render {node!r}")


def _ev(expr: str, v: dict) -> float:
    return eval(expr, {"math": math, "abs": abs, "min": min, "max": max, "_sign": _sign}, {"v": v})


@dataclass
class Evaluator:
    """Runs a causalized System: ``rhs(t, x, u)`` → derivatives; ``values`` → all variables."""

    model: str
    extra: str | None = None
    parameters: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.flat, self.system = flat_and_system(self.model, self.extra)
        s = self.system
        self.inputs = [v.name for v in self.flat.variables if v.causality == "input"]
        self.outputs = [v.name for v in self.flat.variables if v.causality == "output"]
        self.states = list(s.states)
        self._derivs = [s.derivative[x] for x in self.states]
        self._p = self._eval_parameters(self.parameters)
        lines = ["def _f(v):"]
        self._solvers = []
        for block in s.blocks:
            if block.assignment is not None:
                lines.append(f"    v[{block.unknowns[0]!r}] = {render(block.assignment)}")
            else:
                self._solvers.append(block)
                lines.append(f"    _solve[{len(self._solvers) - 1}](v)")
        for name, expr in s.aliases.items():
            lines.append(f"    v[{name!r}] = {render(expr)}")
        lines.append("    return v")
        namespace = {"math": math, "abs": abs, "min": min, "max": max, "_sign": _sign,
                     "_solve": [self._make_solver(b) for b in self._solvers]}
        exec(compile("\n".join(lines), f"<{self.model}>", "exec"), namespace)
        self._f = namespace["_f"]
        # Aliases may refer to each other: evaluate them until stable (a few passes).
        self._alias_passes = 3

    # -- parameters and starts ------------------------------------------------------------
    def _eval_parameters(self, overrides: dict[str, float]) -> dict[str, float]:
        pending = {v.name: v for v in self.flat.variables if v.is_constant}
        values: dict[str, float] = {}
        for name, value in overrides.items():
            if name not in pending:
                raise KeyError(f"{self.model} has no parameter {name!r}")
            values[name] = float(value)
        for name in pending:  # no events here: the smooth friction model (see the module docstring)
            if name.endswith(".stickSlip"):
                values.setdefault(name, 0.0)
        for var in self.flat.variables:
            if var.variability == "discrete" and var.start is not None:
                values[var.name] = float(_ev(render(var.start), values))
        for _ in range(len(pending) + 1):
            progressed = False
            for name, var in pending.items():
                if name in values:
                    continue
                if var.binding is None:
                    raise ValueError(f"parameter {name} has no value")
                try:
                    values[name] = float(_ev(render(var.binding), values))
                    progressed = True
                except KeyError:
                    continue
            if not progressed:
                break
        missing = set(pending) - set(values)
        if missing:
            raise ValueError(f"unresolved parameters {sorted(missing)}")
        return values

    def start(self, u: dict[str, float] | None = None) -> np.ndarray:
        """Initial states: from the initial equations ``x = expr``, else the start values.

        Parameters
        ----------
        u : dict, optional
            Inputs at the start (others 0): an initial equation may read them (a frame started
            relative to its moving base).
        """
        env = dict(self._p) | dict.fromkeys(self.inputs, 0.0) | (u or {})
        x0 = []
        initial = {}
        for eq in self.system.initial_equations:
            if isinstance(eq.lhs, ir.Ref):
                initial[eq.lhs.name] = eq.rhs
        for name in self.states:
            var = self.flat[name]
            expr = initial.get(name, var.start)
            x0.append(0.0 if expr is None else float(_ev(render(expr), env)))
        return np.array(x0)

    # -- evaluation -----------------------------------------------------------------------
    def _make_solver(self, block):
        unknowns = list(block.unknowns)
        torn = [(n, render(e)) for n, e in block.torn]
        residuals = [f"({render(eq.lhs)}) - ({render(eq.rhs)})" for eq in block.equations]
        code = compile("[" + ", ".join(residuals) + "]", "<block>", "eval")
        torn_code = [(n, compile(e, "<torn>", "eval")) for n, e in torn]
        glb = {"math": math, "abs": abs, "min": min, "max": max, "_sign": _sign}

        def residual(z, v):
            for name, value in zip(unknowns, z):
                v[name] = value
            for name, c in torn_code:
                v[name] = eval(c, glb, {"v": v})
            return np.array(eval(code, glb, {"v": v}), dtype=float)

        def solve(v):
            z = np.array([v.get(n, 0.0) for n in unknowns], dtype=float)
            z = np.where(np.isfinite(z), z, 0.0)
            for _ in range(50):
                r = residual(z, v)
                if np.max(np.abs(r)) < 1e-12 * (1 + np.max(np.abs(z))):
                    return
                jac = np.empty((len(r), len(z)))
                for j in range(len(z)):
                    dz = 1e-7 * max(1.0, abs(z[j]))
                    zp = z.copy()
                    zp[j] += dz
                    jac[:, j] = (residual(zp, v) - r) / dz
                z = z - np.linalg.solve(jac, r)
            r = residual(z, v)
            if np.max(np.abs(r)) > 1e-8 * (1 + np.max(np.abs(z))):
                raise ArithmeticError(f"block {unknowns} did not converge: |r| = {np.max(np.abs(r))}")

        return solve

    def values(self, t: float, x, u: dict[str, float] | None = None) -> dict[str, float]:
        v = dict(self._p)
        v["time"] = float(t)
        for name in self.inputs:
            v[name] = 0.0
        if u:
            for name, value in u.items():
                if name not in v or name not in self.inputs:
                    raise KeyError(f"{self.model} has no input {name!r}")
                v[name] = float(value)
        for name, value in zip(self.states, x):
            v[name] = float(value)
        self._f(v)
        return v

    def rhs(self, t: float, x, u: dict[str, float] | None = None) -> np.ndarray:
        v = self.values(t, x, u)
        return np.array([v[d] for d in self._derivs])

    def simulate(self, t_end: float, *, u=None, x0=None, t_eval=None, rtol=1e-9, atol=1e-11,
                 method="LSODA", max_step=np.inf, outputs=()):
        """solve_ivp over ``rhs``; ``u(t) -> dict`` gives the inputs. Returns (t, X, {name: y})."""
        from scipy.integrate import solve_ivp

        x0 = self.start(u(0.0) if u else None) if x0 is None else np.asarray(x0, float)
        fun = (lambda t, x: self.rhs(t, x, u(t) if u else None))
        sol = solve_ivp(fun, (0.0, t_end), x0, method=method, rtol=rtol, atol=atol,
                        t_eval=t_eval, max_step=max_step)
        if not sol.success:
            raise ArithmeticError(sol.message)
        ys = {name: np.array([self.values(t, x, u(t) if u else None)[name]
                              for t, x in zip(sol.t, sol.y.T)]) for name in outputs}
        return sol.t, sol.y, ys

    def linearize(self, outputs, inputs=None, x0=None, u0=None, t=0.0, delta=1e-3):
        """(A, B, C, D) by central differences — exact (to rounding) where the model is linear."""
        inputs = list(self.inputs if inputs is None else inputs)
        x0 = np.zeros(len(self.states)) if x0 is None else np.asarray(x0, float)
        u0 = {n: 0.0 for n in inputs} if u0 is None else dict(u0)

        def ev(x, u):
            v = self.values(t, x, u)
            return (np.array([v[d] for d in self._derivs]), np.array([v[o] for o in outputs]))

        n, m = len(x0), len(inputs)
        A = np.zeros((n, n)); B = np.zeros((n, m))
        C = np.zeros((len(outputs), n)); D = np.zeros((len(outputs), m))
        for j in range(n):
            xp, xm = x0.copy(), x0.copy()
            xp[j] += delta; xm[j] -= delta
            (fp, yp), (fm, ym) = ev(xp, u0), ev(xm, u0)
            A[:, j] = (fp - fm) / (2 * delta); C[:, j] = (yp - ym) / (2 * delta)
        for j, name in enumerate(inputs):
            up, um = dict(u0), dict(u0)
            up[name] += delta; um[name] -= delta
            (fp, yp), (fm, ym) = ev(x0, up), ev(x0, um)
            B[:, j] = (fp - fm) / (2 * delta); D[:, j] = (yp - ym) / (2 * delta)
        return A, B, C, D
