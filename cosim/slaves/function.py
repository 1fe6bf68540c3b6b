"""A slave made of plain functions: the mock used to test the master, and quick studies.

Example
-------
>>> ramp = FunctionSlave("ramp", outputs={"y": lambda t, dt, v: t + dt}, direct_feedthrough=False)
>>> gain = FunctionSlave("gain", inputs={"u": 0.0}, outputs={"y": lambda t, dt, v: 2 * v["u"]})
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from cosim.errors import SlaveError
from cosim.slaves.base import Slave
from cosim.variables import Variable

__all__ = ["FunctionSlave"]

OutputFunction = Callable[[float, float, dict[str, Any]], float]


class FunctionSlave(Slave):
    """Outputs computed by functions ``f(t, dt, values)`` at each step.

    Parameters
    ----------
    name : str
        Slave name.
    inputs : mapping of str to float, optional
        Input names and initial values.
    outputs : mapping of str to callable
        ``f(t, dt, values) -> float``, evaluated in order at each ``do_step(t, dt)``;
        ``values`` holds inputs, parameters and the outputs (already-updated ones first).
    parameters : mapping, optional
        Tunable parameters, visible in ``values`` and settable by events.
    initial : mapping of str to float, optional
        Output values before the first step (default 0).
    direct_feedthrough : bool
        Whether the outputs depend on this step's inputs.
    on_step : callable, optional
        ``on_step(name, t, dt, values)`` called before the outputs are computed (e.g. to log
        the calling order in a test).
    """

    def __init__(
        self,
        name: str,
        *,
        inputs: Mapping[str, float] | None = None,
        outputs: Mapping[str, OutputFunction] | None = None,
        parameters: Mapping[str, Any] | None = None,
        initial: Mapping[str, float] | None = None,
        direct_feedthrough: bool = True,
        on_step: Callable[[str, float, float, dict[str, Any]], None] | None = None,
    ) -> None:
        super().__init__(name)
        self._functions = dict(outputs or {})
        self._inputs = dict(inputs or {})
        self._params = dict(parameters or {})
        init = dict(initial or {})
        self.values: dict[str, Any] = {**self._inputs, **self._params, **{k: float(init.get(k, 0.0)) for k in self._functions}}
        self._start = dict(self.values)
        self._feedthrough = direct_feedthrough
        self._on_step = on_step
        v: dict[str, Variable] = {}
        for n, x in self._inputs.items():
            v[n] = Variable(n, "Real", "input", "continuous", x)
        for n in self._functions:
            v[n] = Variable(n, "Real", "output", "continuous", self.values[n])
        for n, x in self._params.items():
            v[n] = Variable(n, "Real" if isinstance(x, float) else type(x).__name__, "parameter", "tunable", x)
        self._variables = v

    @property
    def variables(self) -> Mapping[str, Variable]:
        return self._variables

    def feedthrough_inputs(self) -> frozenset[str]:
        return frozenset(self._inputs) if self._feedthrough else frozenset()

    def setup(self, start_ns: int, stop_ns: int, seed: int) -> None:
        self.values.update(self._start)

    def initialize(self) -> None:
        pass

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        t, dt = t_ns / 1e9, dt_ns / 1e9
        try:
            if self._on_step is not None:
                self._on_step(self.name, t, dt, self.values)
            for n, f in self._functions.items():
                self.values[n] = f(t, dt, self.values)
        except SlaveError:
            raise
        except Exception as exc:  # a mock's failure is reported like an FMU's
            raise SlaveError(self.name, f"{type(exc).__name__}: {exc}", time=t) from exc
        return True

    def get(self, name: str) -> Any:
        if name not in self.values:
            raise KeyError(f"slave {self.name!r} has no variable {name!r}")
        return self.values[name]

    def set(self, name: str, value: Any) -> None:
        if name not in self._inputs and name not in self._params:
            raise KeyError(f"slave {self.name!r} has no input or parameter {name!r}")
        self.values[name] = value

    def get_reals(self, handle: Any) -> list[float]:
        v = self.values
        return [v[n] for n in handle]

    def set_reals(self, handle: Any, values: Any) -> None:
        v = self.values
        for n, x in zip(handle, values):
            v[n] = x
