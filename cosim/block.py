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

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

__all__ = ["PythonBlock", "CStep"]


@dataclass(frozen=True)
class CStep:
    """A compiled twin of a block's :meth:`PythonBlock.step`, which the master's compiled inner
    loop (:mod:`cosim.native`) calls instead of it.

    ``function`` in the C file ``source`` has the signature::

        int function(double t, double dt, const double *u, double *y, double *s, const double *p);

    with ``u`` the block's inputs and ``y`` its outputs (in declaration order), ``s`` its state
    (from :meth:`PythonBlock.c_state`) and ``p`` its parameters (from
    :meth:`PythonBlock.c_parameters`); it returns 0, or another value for an error. It must do the
    IEEE operations of ``step()`` in the same order (the file is compiled with
    ``-ffp-contract=off``), so that both give the same results bit for bit; test that.

    Parameters
    ----------
    source : Path
        The C file.
    function : str
        The step function's name in it.
    """

    source: Path
    function: str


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
    c_step : CStep or None
        A compiled twin of :meth:`step` (with :meth:`c_parameters` and :meth:`c_state`); the
        master steps the block in C when it steps every base step and its inputs are Real
        connections. While it does, the block's values and state live in the compiled loop's
        arrays (the master reads the values from there).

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
    c_step: ClassVar[CStep | None] = None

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

    def c_parameters(self) -> list[float] | None:
        """The parameters as :attr:`c_step` reads them (asked again after a parameter changes).

        Returns
        -------
        list of float or None
            None when this instance must step in Python (a setting the C step does not cover).
        """
        return None

    def c_state(self) -> list[float]:
        """The state :attr:`c_step` starts from, as it keeps it (called after :meth:`initialize`)."""
        return []
