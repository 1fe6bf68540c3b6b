"""The HIL link's timing in simulation: a slave whose inputs act one step late.

A device applies the command of step ``k`` at its next tick, so over ``[t_k, t_k+1]`` the
platform runs on the inputs of step ``k-1`` (on its start values over the first step).
Wrapping the platform FMU in :class:`DelayedInputs` gives the run the emulated HIL run
must reproduce when no frame is late; the difference between it and the plain FMU run is
what the link's latency explains.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from cosim.slaves.base import Slave
from cosim.variables import Variable

__all__ = ["DelayedInputs"]


class DelayedInputs(Slave):
    """Delay every Real input of ``inner`` by one of its steps.

    Parameters
    ----------
    inner : Slave
        The slave to wrap (e.g. the platform FMU); it keeps its name.
    """

    def __init__(self, inner: Slave) -> None:
        super().__init__(inner.name)
        self.inner = inner
        self._names = [n for n, v in inner.variables.items() if v.causality == "input" and v.type == "Real"]
        self._index = {n: i for i, n in enumerate(self._names)}
        self._queued: list[float] | None = None  # inputs set for the next step, from initialize() on

    @property
    def variables(self) -> Mapping[str, Variable]:
        return self.inner.variables

    def feedthrough_inputs(self) -> frozenset[str]:
        return frozenset()

    def default_experiment(self) -> dict[str, float] | None:
        return self.inner.default_experiment()

    def setup(self, start_ns: int, stop_ns: int, seed: int) -> None:
        self.inner.setup(start_ns, stop_ns, seed)

    def initialize(self) -> None:
        self.inner.initialize()
        self._handle = self.inner.real_handle(self._names)
        self._acting = list(self.inner.get_reals(self._handle))  # start values act over the first step
        self._queued = list(self._acting)

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        self.inner.set_reals(self._handle, self._acting)
        ok = self.inner.do_step(t_ns, dt_ns)
        self._acting = list(self._queued)
        return ok

    def terminate(self) -> None:
        self.inner.terminate()

    def get(self, name: str) -> Any:
        if name in self._index and self._queued is not None:
            return self._queued[self._index[name]]
        return self.inner.get(name)

    def set(self, name: str, value: Any) -> None:
        if name in self._index and self._queued is not None:
            self._queued[self._index[name]] = float(value)
        else:
            self.inner.set(name, value)

    def real_handle(self, names: Sequence[str]) -> Any:
        return tuple(names), self.inner.real_handle(names)

    def get_reals(self, handle: Any) -> Sequence[float]:
        names, inner = handle
        if any(n in self._index for n in names):
            return [self.get(n) for n in names]
        return self.inner.get_reals(inner)

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        names, _ = handle
        for n, v in zip(names, values):
            self.set(n, v)
