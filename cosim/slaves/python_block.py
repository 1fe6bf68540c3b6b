"""A :class:`cosim.block.PythonBlock` as a co-simulation slave, loaded by dotted path."""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import Any

from cosim import native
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
        if self._native is None:
            return
        b = self.block
        if self._native.kind == native.K_NOISE:  # a noise level changed by an event
            self._params[:] = b.affine(self._dt)
        elif name in b.inputs:
            self._u[list(b.inputs).index(name)] = b.values[name]
        else:  # a parameter of a compiled step
            params = b.c_parameters()
            if params is None or len(params) != len(self._params):
                raise SlaveError(self.name, f"{type(b).__name__}: parameter {name} = {value!r} is not supported by its "
                                 "compiled step, which the run already uses")
            self._params[:] = params

    def real_handle(self, names: Sequence[str]) -> Any:
        return tuple(names)

    def get_reals(self, handle: Any) -> Sequence[float]:
        if self._native is not None:
            self._sync_native()
        v = self.block.values
        return [v[n] for n in handle]

    # --- the compiled inner loop -------------------------------------------------------------
    # A block with a compiled step (cosim.block.CStep) is stepped in C on arrays of its inputs,
    # outputs, state and parameters. A block without inputs that offers unit_samples() /
    # next_unit_samples() / affine(dt) (cosim.blocks.noise.WhiteNoise) has its outputs computed
    # in C as mean + sigma * z. Either way the kernel publishes all the block's outputs.
    _native = None

    def native_kind(self) -> int | None:
        b = self.block
        if b.c_step is not None and b.c_parameters() is not None:
            return native.K_BLOCK
        if b.inputs or not all(hasattr(b, f) for f in ("unit_samples", "next_unit_samples", "affine")):
            return None
        return native.K_NOISE

    def native_entry(self, in_handle: Any, out_handle: Any) -> Any:
        import numpy as np

        b = self.block
        if out_handle is None or list(out_handle) != list(b.outputs):
            return None
        kind = self.native_kind()
        if kind == native.K_NOISE:
            return native.Entry(kind=kind)
        fn = native.load_step(b.c_step.source, b.c_step.function)
        if fn is None:
            return None
        names = list(b.inputs)
        self._u = np.array([b.values[n] for n in names], dtype=float)
        self._y = np.array([b.values[n] for n in b.outputs], dtype=float)
        self._s = np.array(b.c_state(), dtype=float).reshape(-1)
        self._params = np.array(b.c_parameters(), dtype=float)
        self._pos = np.array([names.index(n) for n in in_handle or ()], dtype=np.uint32)
        arrays = (self._u, self._y, self._s, self._params, self._pos)
        e = native.Entry(kind=kind, step=fn)
        e.input, e.work, e.x, e.params, e.vr_in = (a.ctypes.data if a.size else None for a in arrays)
        return e

    def native_attach(self, entry: Any, dt_ns: int) -> None:
        import numpy as np

        self._native = entry
        if entry.kind != native.K_NOISE:
            return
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
        if entry.kind != native.K_NOISE:
            raise SlaveError(self.name, f"the compiled step {self.block.c_step.function} returned {entry.status}",
                             time=t_ns / 1e9)
        self._use_samples(self.block.next_unit_samples(), 0)
        return True, "again"

    def _sync_native(self) -> None:
        """The block's values from the kernel's arrays (noise: from the row it used last, same operations)."""
        e, b = self._native, self.block
        values = b.values
        if e.kind != native.K_NOISE:
            values.update(zip(b.inputs, self._u.tolist()))
            values.update(zip(b.outputs, self._y.tolist()))
            return
        if (self._untouched[0] is self._z and self._untouched[1] == e.row) or e.row == 0:
            return
        mean, sigma = float(self._params[0]), float(self._params[1])
        for n, v in zip(b.outputs, self._z[e.row - 1].tolist()):
            values[n] = mean + sigma * v

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        v = self.block.values
        for n, x in zip(handle, values):
            v[n] = x
