"""The language suite: its models, their markers, and what each valid one must compute.

A case is a model in ``chNN_*.mo`` (a package per chapter) or ``single/chNN_Name.mo`` (one
model per file, for what would break a whole file: syntax the parser refuses). A marker
comment on the line the compiler must name classifies a model:

* ``// invalid: <words>``: not valid Modelica; refused at that line, the message containing <words>;
* ``// unsupported: <words>``: valid Modelica we still refuse, at that line, with those words;
* ``// invalid-accepted: <why>``: not valid Modelica, still accepted (a known gap, xfail strict).

A model without a marker is valid and must appear in :data:`EXPECTED` with its analytic
result. Models that are neither (helpers used by the cases) are listed in :data:`HELPERS`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
_MARKER = re.compile(r"//\s*(invalid|unsupported|invalid-accepted):\s*(.*)$")
_HEAD = re.compile(r"^(\s*)(?:encapsulated\s+)?(model|block)\s+(\w+)")


@dataclass(frozen=True)
class Case:
    """One model of the suite."""

    chapter: int
    model: str       # qualified name
    path: Path
    first: int       # lines of the model, one-based
    last: int
    kind: str        # valid | invalid | unsupported | invalid-accepted
    line: int = 0    # the marker's line
    words: str = ""


@dataclass(frozen=True)
class Expect:
    """What a valid model computes: output name -> f(t), checked at t = k/37 on [0, t_end]."""

    outputs: dict
    t_end: float = 1.0
    start: dict = field(default_factory=dict)
    tol: float = 1e-6


def _models(path: Path, chapter: int, package: str | None) -> list[Case]:
    lines = path.read_text().splitlines()
    cases = []
    for i, text in enumerate(lines, 1):
        head = _HEAD.match(text)
        if not head or len(head.group(1)) != (2 if package else 0):  # cases only, not their nested helpers
            continue
        name = head.group(3)
        end = next(k for k in range(i, len(lines) + 1) if re.match(rf"^\s*end {name};", lines[k - 1]))
        marks = [(k, _MARKER.search(lines[k - 1])) for k in range(i, end + 1)]
        marks = [(k, m) for k, m in marks if m]
        qualified = f"{package}.{name}" if package else name
        if marks:
            k, m = marks[0]
            cases.append(Case(chapter, qualified, path, i, end, m.group(1), k, m.group(2).strip()))
        else:
            cases.append(Case(chapter, qualified, path, i, end, "valid"))
    return cases


def all_cases() -> list[Case]:
    """Every case of the suite, chapter by chapter (helpers excluded)."""
    cases = []
    for path in sorted(HERE.glob("ch*.mo")):
        package = re.search(r"^package (\w+)", path.read_text(), re.M).group(1)
        cases += _models(path, int(path.name[2:4]), package)
    for path in sorted((HERE / "single").glob("ch*.mo")):
        cases += _models(path, int(path.name[2:4]), None)
    return [c for c in cases if c.model not in HELPERS]


HELPERS = {"Ch07.Filter", "Ch07.FixedClass", "Ch07.FastFilter", "Ch09.Resistor", "Ch09.Capacitor", "Ch09.Ground", "Ch09.Integrator",
           "Ch05.Nested.Gain", "Ch08.Damper", "Ch08.Support", "Ch08.Body", "Ch10.OpenGains"}

exp = np.exp


def _steps(t, *pieces):
    """Piecewise constant: pieces = (value, until), ..., value."""
    t = np.asarray(t, float)
    out = np.full_like(t, pieces[-1], dtype=float)
    for value, until in reversed(list(zip(pieces[:-1:2], pieces[1::2]))):
        out = np.where(t < until, value, out)
    return out


def _clip(u, limit=1.0):
    return np.clip(u, -limit, limit)


def _staircase_integral(t, rate=4):
    """Integral of floor(rate * s) over [0, t]."""
    n = np.floor(rate * np.asarray(t, float))
    return n * (n - 1) / 2 / rate + n * (t - n / rate)


def _ball(t, g=9.81, e=0.8):
    """Height and velocity of a ball dropped from 1 m, one bounce (restitution e) before t = 1."""
    t = np.asarray(t, float)
    t1 = math.sqrt(2 / g)
    v1 = e * g * t1
    after = t >= t1
    h = np.where(after, v1 * (t - t1) - g / 2 * (t - t1) ** 2, 1 - g / 2 * t ** 2)
    v = np.where(after, v1 - g * (t - t1), -g * t)
    return h, v


def _swapped_at_half() -> dict:
    """a, b of ``a = 1; b = a + t`` before t = 0.5, ``b = 2; a = b - t`` after."""
    return {"a": lambda t: np.where(t < 0.5, 1, 2 - t), "b": lambda t: np.where(t < 0.5, 1 + t, 2)}


def _cubic_root(q):
    """The real root of a**3 + a = q (Cardano: the discriminant is positive)."""
    s = np.sqrt(q ** 2 / 4 + 1 / 27)
    return np.cbrt(q / 2 + s) + np.cbrt(q / 2 - s)


def _switched_decay(t, t1=0.5):
    """x, y of der(x) = -x, y = der(x) until t1, then y = 1, der(x) = 1 - x; x(0) = 1."""
    t = np.asarray(t, float)
    x1 = math.exp(-t1)
    x = np.where(t < t1, np.exp(-t), 1 - (1 - x1) * np.exp(-(t - t1)))
    return x, np.where(t < t1, -np.exp(-t), 1.0)


def _matrix(name: str, entries: list) -> dict:
    """Expected outputs ``name[i]`` / ``name[i,j]`` from nested lists of numbers or formulas in ``t``."""
    table = np.array(entries, dtype=object)
    return {f"{name}[{','.join(str(i + 1) for i in index)}]":
            eval(f"lambda t: {table[index]} + 0 * t", {"cos": np.cos, "sin": np.sin, "exp": np.exp})  # noqa: S307 -- our own formulas
            for index in np.ndindex(table.shape)}


def _delayed_decay(t, delay=0.2):
    """x of der(x) = -x(t - delay), x = 1 up to t = 0, by the method of steps (a polynomial per interval)."""
    from numpy.polynomial import Polynomial
    pieces = [Polynomial([1.0, -1.0])]
    for k in range(1, 12):
        integral = (-pieces[-1](Polynomial([-delay, 1.0]))).integ()
        pieces.append(integral + pieces[-1](k * delay) - integral(k * delay))
    t = np.atleast_1d(np.asarray(t, float))
    return np.array([pieces[min(int(s / delay), len(pieces) - 1)](s) if s > 0 else 1.0 for s in t])


def _each(f):
    """``f`` of one number, applied to every time point."""
    return lambda t: np.array([f(float(s)) for s in np.atleast_1d(t)])


def _halvings(t: float) -> tuple:
    """Ch12.RecordWhile's fields: 1 + 10 t halved n times until at most 1, the sum of the halves, ..."""
    halves = [1 + 10 * t]
    while halves[-1] > 1:
        halves.append(halves[-1] / 2)
    n = len(halves) - 1
    return n, sum(halves[1:]), n, halves[-1], halves[-1], n


def _doublings(t: float) -> int:
    """Smallest k >= 1 with 2**k > 1 + 100 t (the loop of Ch11.BreakOnVariable)."""
    return next(k for k in range(1, 64) if 2.0 ** k > 1 + 100 * t)


def _recurse(u: float) -> float:
    """Ch12.recurse, written in Python."""
    return _recurse(u - 1) if u > 1 else u


def _fibonacci(n: int) -> int:
    a, b = 0, 1
    for _ in range(n):
        a, b = b, a + b
    return a


def _terms(n: float) -> list[float]:
    """n, n - 1, ... down to the last term >= 1 (what Ch12.sumProd adds and multiplies)."""
    return [n - k for k in range(math.floor(n))] if n >= 1 else []


def _stats(t: float) -> np.ndarray:
    """Ch12.ArrayExpressions' stats, written with numpy."""
    a, x = np.array([[1, t], [2, 3]]), np.array([1 + t, 2])
    y, b = 1 + a @ x, a @ a - 1
    return np.array([y.sum(), b.prod(), y.min() + b[0].max() + b[1, ::-1] @ [1, 10], x @ y + x @ a @ x, np.trace(a * x), np.linalg.norm(x)])


_STEPS = (0.2, 0.4, 0.6, 0.8, 1.1)
"""The array Ch12.IndexAtRunTime searches."""

_BUILTINS = (2 ** 3 + 7 / 2 - 7 % 3 + math.fmod(-7, 3) + math.trunc(-7 / 2) + int(2.7) + math.floor(-1.5)
             + math.ceil(1.2) + abs(-2) + np.sign(-3) + math.sqrt(16) + max(1, 2) + min(1, 2) + math.exp(0)
             + math.log(1) + math.log10(100))

_X_LOOP = (np.sqrt(13) - 1) / 2  # x = 3 - x^2, the root Newton reaches from the start x = 3 - 1


EXPECTED: dict[str, Expect] = {
    "Ch03.Delay": Expect({"y": lambda t: np.where(t > 0.2, np.sin(10 * (t - 0.2)), 0), "x": _delayed_decay,
                          "z": lambda t: 2 * _delayed_decay(t - 0.1)}, t_end=2.0),
    "Ch03.DelayOfInput": Expect({"y": lambda t: 2 + 0 * t, "x": lambda t: 6 * t}),
    "Ch03.Builtins": Expect({"y": lambda t: _BUILTINS + 0 * t}),
    "Ch03.SteppingBuiltins": Expect({"x": _staircase_integral,
                                     "y1": lambda t: np.floor(3 * t - 0.5) + np.ceil(2.5 * t),
                                     "k": lambda t: np.floor(-2.2 * t),
                                     "y2": lambda t: np.trunc((7 * t - 3.5) / 2),
                                     "y3": lambda t: np.mod(5 * t, 1.3),
                                     "y4": lambda t: np.fmod(4 * t - 2, 0.7),
                                     "y5": lambda t: np.sign(t - 0.4), "y6": lambda t: np.abs(t - 0.6),
                                     "y7": lambda t: np.floor(4 * t) + np.floor(-2.2 * t)}, t_end=1.5, tol=1e-9),
    "Ch03.DerInput": Expect({"x": lambda t: 2 * t, "y": lambda t: 0.5 + 2 * t, "v": lambda t: 6 + 0 * t},
                            start={"der(u)": 2.0}, tol=1e-12),
    "Ch03.Trig": Expect({"s": lambda t: np.sin(t) * np.cos(2 * t) + np.tan(0.1 * t),
                         "c": lambda t: np.arcsin(0.5 * np.sin(t)) + np.arccos(0.5 * np.cos(t)) + np.arctan(t),
                         "a": lambda t: np.arctan2(np.sin(2 * t), np.cos(2 * t)),
                         "h": lambda t: np.sinh(t) - np.cosh(t) + np.tanh(t)}),
    "Ch03.Decay": Expect({"x": lambda t: 1 / (1 + t)}),
    "Ch03.IfExpression": Expect({"x": lambda t: np.where(t < 0.5, t, 1 - t),
                                 "y": lambda t: np.where((t >= 0.25) & (t <= 0.75), 2.0, 3.0)}),
    "Ch03.SmoothHomotopy": Expect({"y": lambda t: t ** 2 + 2 * t}),
    "Ch03.DerExpression": Expect({"x": lambda t: np.exp(-t), "y": lambda t: -2 * np.exp(-2 * t),
                                  "z": lambda t: 3 * np.cos(t) - np.exp(-t) / (1 + t) - np.exp(-t) / (1 + t) ** 2,
                                  "w": lambda t: np.where(t >= 0.5, 2 * (t - 0.5), 0.5 - t) - 3}),
    "Ch04.StringInEquation": Expect({"y": lambda t: 2 * t, "z": lambda t: 3 + 0 * t}),
    "Ch04.StringParameter": Expect({"y": lambda t: 2 * t}),
    "Ch04.IntegerBoolean": Expect({"x": lambda t: exp(-3 * t)}),
    "Ch04.Enumeration": Expect({"x": lambda t: exp(-2 * t)}),
    "Ch04.RecordParameter": Expect({"x": lambda t: exp(-3 * t)}),
    "Ch04.ConstantsAndDependent": Expect({"y": lambda t: np.sin(np.pi * t)}),
    "Ch04.Protected": Expect({"y": lambda t: 6 * exp(-t)}),
    "Ch04.BlockIO": Expect({"y": lambda t: 2.0 + 0 * t}, start={"u": 0.5}),
    "Ch04.DiscreteReal": Expect({"y": lambda t: t}),
    "Ch04.DiscreteInputs": Expect({"x": lambda t: -3 * t, "y": lambda t: -30 * t, "m": lambda t: 6 + 0 * t},
                                  start={"b": False, "k": 3}),
    "Ch04.IntegerVariable": Expect({"k": lambda t: np.floor(2.5 * t), "y": lambda t: np.floor(2.5 * t)}),
    "Ch04.BooleanVariable": Expect({"late": lambda t: (t > 0.5) * 1.0, "k": lambda t: np.where(t > 0.5, 2.0, 1.0),
                                    "y": lambda t: np.where(t > 0.5, 2 * t, t)}),
    "Ch05.QualifiedConstant": Expect({"y": lambda t: 9.81 * t + 2}),
    "Ch05.OuterInParameter": Expect({"b.weight": lambda t: 19.62 + 0 * t, "b.f": lambda t: 19.62 * t}),
    "Ch05.OuterNearest": Expect({"lab.b.x": lambda t: 1.62 + 3.24 * t, "b.x": lambda t: 9.81 + 19.62 * t}),
    "Ch05.StandardLibraryPart": Expect({"phi": lambda t: 2 * t ** 2, "w": lambda t: 4 * t, "s": lambda t: 1.5 + 0 * t,
                                        "y": lambda t: np.cos(2 * t ** 2) + 9.80665 * np.exp(-t)}),
    "Ch05.ImportQualified": Expect({"y": lambda t: 2 * t}),
    "Ch05.ImportRenaming": Expect({"y": lambda t: 9.81 + t}),
    "Ch05.ImportWildcard": Expect({"y": lambda t: 19.62 + 0 * t}),
    "Ch05.SealedImport": Expect({"y": lambda t: 9.81 * 2 * t + 6 * t, "s": np.sin}),
    "Ch05.SealedNested": Expect({"part.y": lambda t: 9.81 * t}),
    "Ch05.Nested": Expect({"gain.y": lambda t: 4 * t}),
    "Ch05.OuterInBinding": Expect({"a.b.f": lambda t: 30 * t}),
    "Ch04.ArrayTypeMotion": Expect({"x[1]": lambda t: 1 + t, "x[2]": lambda t: 2 + t ** 2,
                                    "x[3]": lambda t: 3 * exp(-t), "v[2]": lambda t: 2 * t}),
    "Ch04.ArrayTypeModifier": Expect(_matrix("x", ["exp(-t)", "2 * exp(-t)", "4 * exp(-t)"])
                                     | _matrix("z", ["3 * exp(-2 * t)", "2 * exp(-2 * t)", "exp(-2 * t)"])
                                     | _matrix("p", ["t", "1 + t", "2 + t"])),
    "Ch04.ArrayTypeOwnDims": Expect(_matrix("r", [["exp(-t)", "2 * exp(-t)", "3 * exp(-t)"],
                                                  ["4 * exp(-t)", "5 * exp(-t)", "6 * exp(-t)"]])
                                    | {"e[2,3]": lambda t: 3 * exp(-2 * t), "e[1,1]": lambda t: exp(-2 * t),
                                       "s[1,2]": lambda t: 2 * exp(-t), "s[2,3]": lambda t: 4 * exp(-t)}
                                    | _matrix("m", [[1, 2, 3], [4, 5, "t"]])),
    "Ch04.ArrayTypeQualified": Expect({"y": lambda t: 7 * t + 3, "p[2]": lambda t: 2 * t, "w[2]": lambda t: 2 * t,
                                       "g[1]": lambda t: 1 + 0 * t}),
    "Ch04.ArrayTypeFunction": Expect(_matrix("y", [2, 4, "2 * t"]) | _matrix("f.r", [-1, -2, "-t"])
                                     | {"z": lambda t: -2 * t, "s": lambda t: 3 + t}),
    "Ch04.EnumerationArrays": Expect({"y[1]": lambda t: t, "y[2]": lambda t: 2 * t, "y[3]": lambda t: 3 * t,
                                      "s": lambda t: 6 * t, "p": lambda t: 2 * t, "k": lambda t: 3 + 0 * t}),
    "Ch05.InnerOuter": Expect({"probe.y": lambda t: 250 * t}),
    "Ch05.ConditionalComponent": Expect({"y": lambda t: 2 * t}),
    "Ch07.Extends": Expect({"x": lambda t: exp(-3 * t)}),
    "Ch07.TwoBases": Expect({"x": lambda t: exp(-t), "y": lambda t: 2 + t}),
    "Ch07.FinalModifier": Expect({"part.z": lambda t: 5 * t}),
    "Ch07.Redeclare": Expect({"f.y": lambda t: 1 - exp(-t)}),
    "Ch07.UseRedeclare": Expect({"f.y": lambda t: 1 - exp(-10 * t)}),
    "Ch07.ReplaceableClass": Expect({"f.y": lambda t: 1 - exp(-t)}),
    "Ch07.UseReplaceableClass": Expect({"f.y": lambda t: 1 - exp(-10 * t)}),
    "Ch07.RedeclareClassOnComponent": Expect({"r.f.y": lambda t: 1 - exp(-10 * t)}),
    "Ch08.InitialPre": Expect({"k": lambda t: _steps(t, 3, 0.5, 4), "x": lambda t: np.where(t < 0.5, 3 * t, 1.5 + 4 * (t - 0.5))}),
    "Ch08.ForOne": Expect({f"x[{i}]": (lambda i: lambda t: exp(-i * t))(i) for i in (1, 2, 3)}),
    "Ch08.ForTwo": Expect({**{f"a[{i},{j}]": (lambda i, j: lambda t: 10 * i + j + t)(i, j)
                              for i in (1, 2) for j in (1, 2, 3)},
                           **{f"b[{i},{j}]": (lambda i, j: lambda t: i - j + 0 * t)(i, j) for i in (1, 2) for j in (1, 2)}}),
    "ForIterators": Expect({f"b[{i},{j}]": (lambda i, j: lambda t: 10 * i + j + t)(i, j) for i in (1, 2) for j in (1, 2, 3)}),
    "Ch08.IfParameter": Expect({"x": lambda t: exp(-t)}),
    "Ch08.IfResidual": Expect(_swapped_at_half()),
    "Ch08.IfResidualForm": Expect(_swapped_at_half()),
    "Ch08.IfBooleanCondition": Expect(_swapped_at_half()),
    "Ch08.IfThreeUnknowns": Expect({"a": lambda t: np.where(t < 0.5, 1, (2 + t) / 2),
                                    "b": lambda t: np.where(t < 0.5, 1 + t, (2 - t) / 2),
                                    "c": lambda t: np.where(t < 0.5, 2 + t, 2)}),
    "Ch08.IfNewtonBranch": Expect({"a": lambda t: np.where(t < 0.5, 1, _cubic_root(2 + t)),
                                   "b": lambda t: np.where(t < 0.5, 1 + t, 2)}, tol=1e-9),
    "Ch08.IfParameterResidual": Expect({"a": lambda t: 3 * t, "b": lambda t: 3 * t + 1,
                                        "y": lambda t: np.where(t < 0.5, 3 * t, 3 * t + 1)}),
    "Ch08.IfElseifResidual": Expect({"a": lambda t: np.where(t < 0.3, 1, np.where(t < 0.6, t - 2, 3)),
                                     "b": lambda t: np.where(t < 0.3, 1 + t, np.where(t < 0.6, 2, 3 * t))}),
    "Ch08.IfConditionOnUnknown": Expect({"a": lambda t: np.ones_like(t), "b": lambda t: 1 + t}),
    "Ch08.IfStateDerivative": Expect({"x": lambda t: _switched_decay(t)[0], "y": lambda t: _switched_decay(t)[1]}),
    "Ch08.IfTime": Expect({"x": lambda t: np.where(t < 0.5, t, np.where(t < 0.8, 1 - t, 0.2)),
                           "y": lambda t: _steps(t, 1, 0.5, 2, 0.8, 3)}),
    "Ch08.AssertOk": Expect({"x": lambda t: exp(-t)}),
    "Ch08.AssertFails": Expect({"x": lambda t: exp(-t)}, t_end=0.6),  # fails after ln 2: test_asserts.py
    "Ch08.AssertWarning": Expect({"x": lambda t: exp(-t)}),
    "Ch08.WhenCounter": Expect({"x": lambda t: exp(-t), "n": lambda t: (t > math.log(2)) * 1.0}),
    "Ch08.BouncingBall": Expect({"h": lambda t: _ball(t)[0], "v": lambda t: _ball(t)[1]}),
    # u = 0.5 + 2t (Co-Simulation extrapolates u with der(u) = 2): 3 theta' = 2 der(u) - theta
    "Ch08.DerThroughInput": Expect({"w": lambda t: 4 / 3 * np.exp(-t / 3) - 2, "theta": lambda t: 4 - 4 * np.exp(-t / 3)},
                                   start={"der(u)": 2.0}, tol=1e-8),
    # 2 theta' = der(u) - theta
    "Ch08.DerThroughLinear": Expect({"w": lambda t: (np.exp(-t / 2) - 2) / 2, "theta": lambda t: 2 - 2 * np.exp(-t / 2)},
                                    start={"der(u)": 2.0}, tol=1e-8),
    # u = 0.5 + 2t: w' = -3 (w - der(u)), w(0) = 0
    "Ch08.DerThroughSharedSupport": Expect({"w": lambda t: 2 - 2 * np.exp(-3 * t),
                                            "theta": lambda t: 2 * t - 2 / 3 * (1 - np.exp(-3 * t))},
                                           start={"der(u)": 2.0}, tol=1e-8),
    "Ch08.DerThroughSine": Expect({"x": lambda t: np.sin(0.5 + 2 * t) - np.sin(0.5)}, start={"der(u)": 2.0}, tol=1e-8),
    "Ch08.Sampled": Expect({"d": lambda t: np.floor(10 * t + 1e-9) / 10}),
    "Ch08.WhenElsewhen": Expect({"mode": lambda t: _steps(t, 0, 0.3, 1, 0.6, 2)}),
    "Ch08.EdgeChangeInitial": Expect({"rising": lambda t: (t > 0.5) * 1.0, "changes": lambda t: (t > 0.5) * 1.0,
                                      "t0": lambda t: 0 * t, "tLate": lambda t: np.where(t > 0.5, 0.5, -1.0)}),
    "Ch08.WhenTerminal": Expect({"x": lambda t: exp(-t), "last": lambda t: 0 * t}),  # after terminate: test_events
    "Ch08.Terminate": Expect({"x": lambda t: t}, t_end=0.45),  # it ends at t = 0.5: test_events
    "Ch08.FreeParameterStart": Expect({"x": lambda t: 2 * exp(-t), "v": lambda t: 6 + 0 * t}),
    "Ch08.FreeParameterLoop": Expect({"p": lambda t: _X_LOOP ** 2 + 0 * t, "x": lambda t: _X_LOOP * exp(-_X_LOOP ** 2 * t)}),
    "Ch08.FixedFalseParameter": Expect({"p": lambda t: 4 + 0 * t, "q": lambda t: 12 + 0 * t, "x": lambda t: 2 * exp(-4 * t),
                                        "y": lambda t: 12 + 2 * exp(-4 * t)}, tol=1e-8),
    "Ch08.InitialEquation": Expect({"x": lambda t: 1 - 0.5 * exp(-t)}),
    "Ch09.ArrayConnector": Expect({"l1.b.i[2]": lambda t: 2 * t, "l2.b.i[2]": lambda t: t, "d.b.i[1]": lambda t: -1.5 * t,
                                   "d.b.i[2]": lambda t: -3 * t, "l2.b.v[1]": lambda t: t}),
    "Ch09.RC": Expect({"c.v": lambda t: exp(-t)}),
    "Ch09.Causal": Expect({"a.y": lambda t: t, "b.y": lambda t: t ** 2 / 2}),
    "Ch09.RecordConnector": Expect({"b.p.x": lambda t: t, "b.p.y": lambda t: 2 * t, "b.f": lambda t: -1 + 0 * t}),
    "Ladder": Expect({"r[1].p.i": lambda t: t / 3, "r[2].p.v": lambda t: 2 * t / 3, "r[3].p.v": lambda t: t / 3}),
    "Ch10.NestedOpenSizeArray": Expect({"o[1].g.y[1]": lambda t: t, "o[1].g.y[2]": lambda t: 2 * t,
                                        "o[2].g.y[1]": lambda t: 6 * t, "o[2].g.y[2]": lambda t: 8 * t}),
    "Ch10.NestedOpenSize": Expect({"o.g.y[1]": lambda t: t, "o.g.y[2]": lambda t: 2 * t}),
    "Ch10.DeepOpenSize": Expect({"t.m.g.y[1]": lambda t: t, "t.m.g.y[2]": lambda t: 2 * t, "t.m.g.y[3]": lambda t: 3 * t}),
    "Ch10.WholeArrayOfRecords": Expect({"qs[1].a": lambda t: t, "qs[1].b": lambda t: 2 + 0 * t,
                                        "qs[2].a": lambda t: 1 + 0 * t, "qs[2].b": lambda t: 3 * t}),
    "Ch10.ArrayOfRecords": Expect({"y": lambda t: 4 * t, "rs[1].b": lambda t: 1 + 0 * t}),
    "Ch10.Slices": Expect({"x[1]": lambda t: exp(-t), "x[4]": lambda t: exp(-2 * t),
                           "s": lambda t: 2 * exp(-t) + 2 * exp(-2 * t)}),
    "Ch10.Reductions": Expect({"s": lambda t: 6 * exp(-t), "p": lambda t: 6 * exp(-t), "m": lambda t: 2 * exp(-t),
                               "n": lambda t: exp(-t)}),
    "Ch10.Constructors": Expect({"y": lambda t: 6 + 2 + 0.75 + t}),
    "Ch10.MatrixVector": Expect({"x[1]": np.cos, "x[2]": lambda t: -np.sin(t)}),
    "Ch10.MatrixParameter": Expect({"x[1]": lambda t: np.cos(2 * t), "x[2]": lambda t: -2 * np.sin(2 * t)}),
    "Ch10.SizeNdims": Expect({"y": lambda t: 223 + t}),
    "Ch10.CrossTranspose": Expect(_matrix("c", [0, 0, "t"]) | _matrix("T", [[1, 3], [2, "4 + t"]])
                                  | _matrix("I3", np.eye(3).tolist()) | _matrix("O", [["t", 1], ["2 * t", 2]])),
    "Ch10.Concatenation": Expect(_matrix("v", [1, 2, 3, "t"]) | _matrix("M", [[1, 3], [2, "t"]])
                                 | _matrix("N", [[1, 2], [3, "t"]]) | _matrix("W", [[1, 3], [2, "t"]])
                                 | _matrix("R", [[1, 2, "t"]]) | _matrix("Z", [[1, 2], [3, "t"], [5, "6 * t"]])),
    "Ch10.SkewSymmetric": Expect(_matrix("x", ["cos(t)", "sin(t)", 0]) | _matrix("S", [[1, "t"], ["t", 2]])
                                 | _matrix("D", [["t", 0], [0, 2]])),
    "Ch10.MatrixProducts": Expect(_matrix("P", [["1 + t ** 2", "t"], ["t", 1]]) | _matrix("y", ["1 + t", 1])
                                  | _matrix("z", [1, "1 + t"]) | {"d": lambda t: 3 + 2 * t}),
    "Ch10.MatrixSlices": Expect(_matrix("r", [4, 5, "t"]) | _matrix("c", [3, "t"]) | _matrix("B", [[2, 3], [5, "t"]])
                                | {"s": lambda t: 5 + t}),
    "Ch10.MatrixConstructors": Expect(_matrix("F", [["1 + t", "t"], ["t", "1 + t"]]) | _matrix("Z", [[2] * 3] * 2)
                                      | _matrix("L", [0, "t / 2", "t"])),
    "Ch10.ArrayModifier": Expect({"s.y": lambda t: 1 + t}),
    "Ch10.ArrayOfComponents": Expect({f"f[{k}].y": (lambda T: lambda t: 3 * (1 - exp(-t / T)))(T)
                                      for k, T in ((1, 0.1), (2, 0.2), (3, 0.5))}
                                   | {f"h[{k}].y": (lambda k: lambda t: k * (1 - exp(-t)))(k) for k in (1, 2)}),
    "Ch10.ElementsInBindings": Expect({"y": lambda t: 2 * exp(-2 * t), "z": lambda t: t + 2}),
    "Ch10.OpenArrayParameter": Expect({"y[4]": lambda t: 4 * t, "s": lambda t: 10 * t, "g.y[3]": lambda t: 3 * t,
                                       "h.y[1]": lambda t: 2 * t, "f.y[4]": lambda t: 4 * t, "e[1].y[2]": lambda t: 2 * t,
                                       "e[2].y[1]": lambda t: 2 * t, "e[2].y[2]": lambda t: 4 * t, "t.y[3]": lambda t: 9 * t}),
    "Ch10.ComponentArrayMembers": Expect({"y": lambda t: 6 * t, "z[1]": lambda t: 4 * t, "z[2]": lambda t: 5 * t,
                                          "out[1]": lambda t: 2 * t, "out[2]": lambda t: 3 * t}),
    "Ch10.ArrayComprehension": Expect(_matrix("m", [["1 + t", "2 + t", "3 + t"], ["1 + 2 * t", "2 + 2 * t", "3 + 2 * t"]])
                                      | _matrix("p", [[11, 21, 31], [12, 22, 32]]) | {"s": lambda t: 12 + 19 * t}),
    "Ch10.BooleanArray": Expect({"n": lambda t: _steps(t, 0, 0.2, 1, 0.4, 2, 0.6, 3)}),
    "Ch10.CatDiag": Expect(_matrix("v", ["t", 1, 2, 3]) | _matrix("d", [["t", 0], [0, 2]])
                           | _matrix("e", [["1 + t", 3], [2, "4 + t"]]) | {"s": lambda t: 2 + t}
                           | _matrix("w", [1, 2, "t"]) | _matrix("c", [["t"], [3]])),
    "Ch11.ForParameterRange": Expect({"y": lambda t: 6 * t}),
    "Ch11.BreakInFor": Expect({"y": lambda t: 6 * t, "n": lambda t: 2 + 0 * t}),
    "Ch11.Straight": Expect({"y": lambda t: 2 * exp(-t) + 1}),
    # it ends at the fifth sample, t = 1: test_events
    "Ch11.WhenStatement": Expect({"n": lambda t: np.floor(4 * t) + 1, "y": lambda t: np.floor(4 * t) / 4,
                                  "mode": lambda t: _steps(t, 0, 0.3, 1, 0.6, 20),
                                  "before": lambda t: _steps(t, 0, 0.6, 2), "m": lambda t: _steps(t, 0, 0.2, 1, 0.5, 2),
                                  "z": lambda t: np.floor(4 * t) + 1 + 2 * t}, t_end=0.95),
    "Ch11.IfStatement": Expect({"y": lambda t: _steps(t, 1, 0.3, 2, 0.6, 3)}),
    "Ch11.ForStatement": Expect({"y": lambda t: 10 * t}),
    "Ch11.WhileStatement": Expect({"y": lambda t: 6 * t, "t": lambda t: 4 + 0 * t}),
    "Ch11.BreakInWhile": Expect({"y": lambda t: 3 * t, "k": lambda t: 4 + 0 * t}),
    "Ch11.WhileOnVariable": Expect({"y": lambda t: np.ceil(10 * t)}),
    "Ch11.BreakOnVariable": Expect({"n": _each(_doublings), "y": _each(lambda t: 2.0 ** _doublings(t))}),
    "Ch11.NestedLoops": Expect({"i": lambda t: np.ceil(5 * t),
                                "s": lambda t: np.ceil(5 * t) * (np.ceil(5 * t) + 1) * (np.ceil(5 * t) + 2) / 6}),
    "Ch12.ExternalBuiltin": Expect({"y": lambda t: np.sin(t) + np.arctan2(1, 1 + t) + np.tanh(2 * t)}),
    "Ch12.RecordChosenInlined": Expect({"y": lambda t: np.where(t > 0.5, 2.0, 6.0)}),
    "Ch12.ArrayOutputInBinding": Expect(_matrix("y", [2, 4, "2 * t"])),
    "Ch12.Defaults": Expect({"y1": lambda t: 6 * t, "y2": lambda t: 9 * t, "y3": lambda t: 3 * t}),
    "Ch12.TwoOutputs": Expect({"r": lambda t: np.hypot(1 + t, 1), "phi": lambda t: np.arctan2(1, 1 + t)}),
    "Ch12.RecordConstructor": Expect({"q.x": lambda t: t, "q.y": lambda t: 2 + 0 * t, "q.w": lambda t: 3 + 0 * t,
                                      "s.b.x": lambda t: 1 + 0 * t, "s.b.y": lambda t: -t, "s.b.w": lambda t: 1 + 0 * t}),
    "Ch12.RecordFunction": Expect({"p.x": lambda t: 1 + t, "p.y": lambda t: 2 * (1 + t), "p.w": lambda t: 3 * (1 + t)}),
    "Ch12.WhileLoop": Expect({"y": lambda t: 6 * t}),
    "Ch12.WhileBreak": Expect({"y": lambda t: 3 * t}),
    "Ch12.EarlyReturn": Expect({"y": lambda t: np.abs(t - 0.5)}),
    "Ch12.Recursion": Expect({"y": _each(lambda t: _recurse(t + 3))}),
    "Ch12.Fibonacci": Expect({"y": _each(lambda t: _fibonacci(math.floor(10 * t)))}),
    "Ch12.RecursionTwoOutputs": Expect({"s": _each(lambda t: sum(_terms(3 + 2 * t))),
                                        "p": _each(lambda t: math.prod(_terms(3 + 2 * t)))}),
    "Ch12.LoopInDerivative": Expect({"x": lambda t: (2 - t / 2) ** 2}),
    "Ch12.CountToCap": Expect({"y": lambda t: np.maximum(0, np.ceil(2e6 * (t - 0.5)))}),
    "Ch12.SortArray": Expect({f"w[{k + 1}]": (lambda k: lambda t: np.sort(
        [np.sin(5 * t), t, 1 - t, 0.5 * np.cos(3 * t)], axis=0)[k])(k) for k in range(4)}),
    "Ch12.PowerIteration": Expect({"y": lambda t: (3 + np.sqrt(1 + 4 * t ** 2)) / 2}),
    "Ch12.ArrayRecursion": Expect(_matrix("w", ["t", "3 * t", "3 * t + 1"])),
    "Ch12.IndexAtRunTime": Expect({"k": _each(lambda t: 1 + sum(v <= t for v in _STEPS)),
                                   "s": _each(lambda t: sum(v for v in _STEPS if v <= t))}),
    "Ch12.OpenSize": Expect({"y": lambda t: t + 1}),
    "Ch12.OpenSizes": Expect({**_matrix("w", ["t", "t + 2", "4 * t + 2"]), **_matrix("u", ["1", "1 + t"]),
                              "m": lambda t: (4 * t + 2) / 3}),
    "Ch12.Slice": Expect({"y": lambda t: 4 * t + 6, **_matrix("w", [12, "10 + 5 * t", "15 + t"])}),
    "Ch12.ArrayExpressions": Expect({f"s[{k + 1}]": (lambda k: _each(lambda t: _stats(t)[k]))(k) for k in range(6)}),
    "Ch12.AssertInFunction": Expect({"y": lambda t: np.sqrt(1.2 - t)}),
    "Ch12.SliceAtRunTime": Expect({"y": lambda t: 1 + 0 * t}),  # w = {1, 2 t}: the loop counts to w[1] = 1
    "Ch12.WarningAssert": Expect({"y": lambda t: np.ceil(10 * t)}),  # warns from t = 0.5 on (u >= 5)
    "Ch12.RecordRecursion": Expect({"z.a": lambda t: t ** 3 - 3 * t, "z.b": lambda t: 3 * t ** 2 - 1,
                                    "s.a": lambda t: 1 - t ** 2, "s.b": lambda t: 2 * t}),
    "Ch12.RecordWhile": Expect({f"h.{name}": (lambda k: _each(lambda t: _halvings(t)[k]))(k)
                                for k, name in enumerate(["n", "total", "last[1]", "last[2]", "w.a", "w.b"])}),
    "Ch12.RecordInlined": Expect({"s.p": lambda t: 1 + 2 * t, "s.v": lambda t: 2 + 0 * t, "b.p": lambda t: 1 + 2 * t,
                                  "b.v": lambda t: 2 + 0 * t, "w.p": lambda t: 2 + 0 * t, "w.v": lambda t: 2 + 4 * t,
                                  "e": lambda t: 2 + 4 * t, "f": lambda t: 2 + 12 * t}),
    "Ch12.RecordArrayInC": Expect({"y": lambda t: 2 + 2 * t ** 2}),
    "Ch12.ArrayOutputInExpression": Expect({"y": lambda t: (1.2 + t) / np.where(t <= 0.8, 2, 4)
                                                   + np.where(t <= 0.8, 1, 2) + 1.2 + t + 2 * (3 + t),
                                            "z": lambda t: 3 + 4 * t, "q[1]": lambda t: t + 2, "q[2]": lambda t: 2 + 6 * t}),
    "Ch12.NestedRecordOutput": Expect({"q.i.p": lambda t: t, "q.i.v": lambda t: t, "q.w[1]": lambda t: t,
                                       "q.w[2]": lambda t: 3 + 0 * t, "w[1]": lambda t: t, "w[2]": lambda t: 2 * t}),
    "Ch12.RecordExtendsInC": Expect({"z.a": lambda t: (1.2 + 0.5 * t) / 2, "z.b": lambda t: t / 2,
                                     "z.k": lambda t: 1 + 0 * t}),
    "Ch12.Branching": Expect({"y": lambda t: _clip(4 * t - 2), "z": lambda t: _clip(2 * t, 0.5) + 6 * t}),
    "Ch12.ExternalC": Expect({"y": np.sin, "z": lambda t: 3 * t + 1, "x": lambda t: 1 / np.sqrt(1 + 2 * t)}),
    "Ch12.AnnotatedFunctions": Expect({"y": lambda t: t ** 2, "z": lambda t: t ** 3 + 4, "x": lambda t: t ** 3 / 3,
                                       "v": lambda t: 9 * t, "w": lambda t: 8 * np.exp(-t),
                                       "d": lambda t: np.where(t > 0.5, 9 ** 3 - 81, 0)}),
}
