"""The Python block: a co-simulation slave written as a small Python class.

A block declares its interface as class attributes and implements :meth:`PythonBlock.step`.
The master reads and writes its variables by name through :meth:`get` and :meth:`set`, so
a block never sees the master and can be unit-tested on its own.

Example
-------
>>> class Gain(PythonBlock):
...     inputs = {"u": 0.0}
...     outputs = {"y": 0.0}
...     parameters = {"k": 2.0}
...     def step(self, t, dt):
...         self["y"] = self.p["k"] * self["u"]
>>> g = Gain(k=3.0); g["u"] = 1.5; g.step(0.0, 0.01); g["y"]
4.5
"""

from __future__ import annotations

from typing import Any, ClassVar

__all__ = ["PythonBlock"]


class PythonBlock:
    """Base class of Python co-simulation blocks.

    Subclasses set the class attributes below and override :meth:`step` (and, when they
    have state to reset, :meth:`initialize`).

    Attributes
    ----------
    inputs, outputs : dict of str to float
        Variable names and their values before the first step.
    parameters : dict of str to object
        Parameter names and defaults; keyword arguments of the constructor override them.
    direct_feedthrough : bool
        True when this step's outputs depend on this step's inputs (a filter, a PID with a
        proportional term). The master orders such blocks after the slaves that feed them.
    continuous_outputs : tuple of str
        Outputs that are samples of a continuous signal. A Model Exchange FMU fed by one
        interpolates it inside its steps; other outputs are held (a controller's output is
        a zero-order hold, like a DAC). Default: none.

    Notes
    -----
    A block may widen its interface per instance (e.g. a noise source with ``n`` channels)
    by assigning ``self.outputs`` / ``self.inputs`` in its ``__init__`` after calling
    ``super().__init__`` and adding the names to ``self.values``.
    """

    inputs: ClassVar[dict[str, float]] = {}
    outputs: ClassVar[dict[str, float]] = {}
    parameters: ClassVar[dict[str, Any]] = {}
    direct_feedthrough: ClassVar[bool] = True
    continuous_outputs: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **parameters: Any) -> None:
        unknown = sorted(set(parameters) - set(self.parameters))
        if unknown:
            valid = ", ".join(sorted(self.parameters)) or "none"
            raise ValueError(f"{type(self).__name__}: unknown parameter(s) {', '.join(unknown)}; valid: {valid}")
        self.p: dict[str, Any] = {**self.parameters, **parameters}
        self.values: dict[str, float] = {**self.inputs, **self.outputs}

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def __setitem__(self, name: str, value: float) -> None:
        self.values[name] = value

    def get(self, name: str) -> Any:
        """Value of an input, output or parameter by name."""
        if name in self.values:
            return self.values[name]
        if name in self.p:
            return self.p[name]
        raise KeyError(f"{type(self).__name__} has no variable {name!r}")

    def set(self, name: str, value: Any) -> None:
        """Set an input or a parameter by name (outputs belong to the block)."""
        if name in self.inputs:
            self.values[name] = float(value)
        elif name in self.p:
            self.p[name] = value
        else:
            raise KeyError(f"{type(self).__name__} has no input or parameter {name!r}")

    def initialize(self, t0: float) -> None:
        """Called once before the first step, after parameters are set."""

    def step(self, t: float, dt: float) -> None:
        """Advance from ``t`` to ``t + dt``, reading inputs and writing outputs."""
        raise NotImplementedError

    def evaluate(self, t: float) -> None:
        """Recompute the outputs at ``t`` from the current inputs, without advancing the state.

        Optional: a block that overrides it may be part of an algebraic loop, which the master
        then solves with finite differences of this method (:mod:`cosim.loops`).
        """
        raise NotImplementedError
