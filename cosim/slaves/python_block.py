"""A :class:`cosim.block.PythonBlock` as a co-simulation slave, loaded by dotted path."""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import Any

from cosim.block import PythonBlock
from cosim.errors import ScenarioError, SlaveError
from cosim.slaves.base import Slave
from cosim.timebase import to_seconds
from cosim.variables import Variable

__all__ = ["BlockSlave", "load_block_class"]


def load_block_class(path: str) -> type[PythonBlock]:
    """Import ``"package.module.ClassName"`` (or ``"package.module:ClassName"``).

    Raises
    ------
    ScenarioError
        When the module or class is missing or is not a :class:`PythonBlock` subclass.
    """
    module_name, sep, class_name = path.replace(":", ".").rpartition(".")
    if not sep or not module_name:
        raise ScenarioError(f"block {path!r} is not a dotted path 'package.module.ClassName'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ScenarioError(f"cannot import module {module_name!r} of block {path!r}: {exc}") from exc
    cls = getattr(module, class_name, None)
    if cls is None:
        import difflib

        names = [n for n, v in vars(module).items() if isinstance(v, type) and issubclass(v, PythonBlock)]
        close = difflib.get_close_matches(class_name, names, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else (f"; blocks there: {', '.join(names)}" if names else "")
        raise ScenarioError(f"module {module_name!r} has no class {class_name!r}{hint}")
    if not (isinstance(cls, type) and issubclass(cls, PythonBlock)):
        raise ScenarioError(f"{path!r} is not a subclass of cosim.block.PythonBlock")
    return cls


class BlockSlave(Slave):
    """Wrap a Python block.

    Parameters
    ----------
    name : str
        Slave name.
    block : PythonBlock, type or str
        An instance, a class, or a dotted path to a class.
    parameters : mapping, optional
        Constructor keyword arguments (ignored when ``block`` is an instance).

    Notes
    -----
    If the block declares a ``seed`` parameter and none was given, :meth:`setup` sets it from
    the scenario seed (derived per slave name), so noise is reproducible by default.
    """

    def __init__(self, name: str, block: PythonBlock | type | str, parameters: Mapping[str, Any] | None = None) -> None:
        super().__init__(name)
        if isinstance(block, str):
            block = load_block_class(block)
        params = dict(parameters or {})
        if isinstance(block, type):
            try:
                block = block(**params)
            except (TypeError, ValueError) as exc:
                raise ScenarioError(f"slave {name!r}: {exc}") from exc
        self.block: PythonBlock = block
        self._explicit = set(params)
        b = self.block
        vars_: dict[str, Variable] = {}
        for n, v in b.inputs.items():
            vars_[n] = Variable(n, "Real", "input", "continuous", v)
        cont = set(getattr(b, "continuous_outputs", ()))
        for n, v in b.outputs.items():
            vars_[n] = Variable(n, "Real", "output", "continuous" if n in cont else "discrete", v)
        for n, v in b.p.items():
            kind = "Real" if isinstance(v, float) else "Boolean" if isinstance(v, bool) else "Integer" if isinstance(v, int) else "String" if isinstance(v, str) else "Object"
            vars_[n] = Variable(n, kind, "parameter", "tunable", v)
        self._variables = vars_

    @property
    def variables(self) -> Mapping[str, Variable]:
        return self._variables

    def feedthrough_inputs(self) -> frozenset[str]:
        return frozenset(self.block.inputs) if self.block.direct_feedthrough else frozenset()

    def setup(self, start_ns: int, stop_ns: int, seed: int) -> None:
        self._t0 = start_ns
        if "seed" in self.block.p and "seed" not in self._explicit and self.block.p["seed"] is None:
            self.block.p["seed"] = seed

    def initialize(self) -> None:
        try:
            self.block.initialize(to_seconds(self._t0))
        except Exception as exc:  # a block's bug must name the block
            raise SlaveError(self.name, f"{type(exc).__name__} in initialize(): {exc}", time=to_seconds(self._t0)) from exc

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        try:
            self.block.step(t_ns / 1e9, dt_ns / 1e9)
        except Exception as exc:  # a block's bug must name the block and time
            raise SlaveError(self.name, f"{type(exc).__name__} in step(): {exc}", time=t_ns / 1e9) from exc
        return True

    def get(self, name: str) -> Any:
        return self.block.get(name)

    def set(self, name: str, value: Any) -> None:
        self.block.set(name, value)

    def real_handle(self, names: Sequence[str]) -> Any:
        return tuple(names)

    def get_reals(self, handle: Any) -> Sequence[float]:
        v = self.block.values
        return [v[n] for n in handle]

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        v = self.block.values
        for n, x in zip(handle, values):
            v[n] = x
