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
            raise self.step_error(exc, t_ns) from exc
        return True

    @property
    def evaluates_outputs(self) -> bool:
        """Blocks that override :meth:`PythonBlock.evaluate` can be in algebraic loops."""
        return type(self.block).evaluate is not PythonBlock.evaluate

    def evaluate_outputs(self, t_ns: int) -> None:
        try:
            self.block.evaluate(t_ns / 1e9)
        except Exception as exc:  # a block's bug must name the block and time
            raise SlaveError(self.name, f"{type(exc).__name__} in evaluate(): {exc}", time=t_ns / 1e9) from exc

    def step_error(self, exc: Exception, t_ns: int) -> SlaveError:
        """The error for an exception raised by the block's ``step()`` at ``t_ns``."""
        return SlaveError(self.name, f"{type(exc).__name__} in step(): {exc}", time=t_ns / 1e9)

    def get(self, name: str) -> Any:
        if self._native is not None:
            self._sync_native()
        return self.block.get(name)

    def set(self, name: str, value: Any) -> None:
        self.block.set(name, value)
        if self._native is not None:  # a noise level changed by an event
            self._params[:] = self.block.affine(self._dt)

    def real_handle(self, names: Sequence[str]) -> Any:
        return tuple(names)

    def get_reals(self, handle: Any) -> Sequence[float]:
        if self._native is not None:
            self._sync_native()
        v = self.block.values
        return [v[n] for n in handle]

    # --- the compiled inner loop: noise sources ---------------------------------------------
    # A block without inputs that offers unit_samples() / next_unit_samples() / affine(dt)
    # (cosim.blocks.noise.WhiteNoise) has its outputs computed in C as mean + sigma * z.
    _native = None

    def native_kind(self) -> int | None:
        from cosim import native

        b = self.block
        if b.inputs or not all(hasattr(b, f) for f in ("unit_samples", "next_unit_samples", "affine")):
            return None
        return native.K_NOISE

    def native_entry(self, in_handle: Any, out_handle: Any) -> Any:
        from cosim import native

        if out_handle is None or list(out_handle) != list(self.block.outputs):
            return None
        return native.Entry(kind=native.K_NOISE)

    def native_attach(self, entry: Any, dt_ns: int) -> None:
        import numpy as np

        self._native = entry
        self._dt = dt_ns / 1e9
        self._params = np.array(self.block.affine(self._dt), dtype=float)
        entry.params = self._params.ctypes.data
        z, row = self.block.unit_samples()
        self._use_samples(z, row)
        self._untouched = (z, row)  # the values from initialize() hold until the kernel steps

    def _use_samples(self, z, row: int) -> None:
        self._z = z
        e = self._native
        e.z, e.rows, e.row = z.ctypes.data, z.shape[0], row

    def native_resume(self, entry: Any, t_ns: int, dt_ns: int) -> tuple[bool, str]:
        self._use_samples(self.block.next_unit_samples(), 0)
        return True, "again"

    def _sync_native(self) -> None:
        """The block's output values from the row the kernel used last (same operations)."""
        e = self._native
        if (self._untouched[0] is self._z and self._untouched[1] == e.row) or e.row == 0:
            return
        mean, sigma = float(self._params[0]), float(self._params[1])
        values = self.block.values
        for n, v in zip(self.block.outputs, self._z[e.row - 1].tolist()):
            values[n] = mean + sigma * v

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        v = self.block.values
        for n, x in zip(handle, values):
            v[n] = x
