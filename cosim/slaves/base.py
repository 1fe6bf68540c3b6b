"""The slave interface: anything with inputs, outputs, ``setup/initialize/do_step``.

After libcosim: the master only talks to slaves through this class, so an FMU, a Python
block and (later) a serial-attached device are interchangeable in a scenario.

Life cycle, driven by :class:`cosim.execution.Execution`::

    slave = SomeSlave(name, ...)          # cheap: reads the interface, starts nothing
    slave.variables, slave.feedthrough_inputs()   # used to validate and order
    slave.setup(start_ns, stop_ns, seed)  # instantiate, apply parameters / start values
    slave.initialize()                    # leave initialization; outputs valid at start
    loop: slave.set_reals(h_in, values); slave.do_step(t_ns, dt_ns); slave.get_reals(h_out)
    slave.terminate()                     # always called, also after an error

The fast path for Real values works on *handles* built once by :meth:`Slave.real_handle`,
so an FMU can keep its value-reference array and ctypes buffers between calls.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import Any

from cosim.variables import Variable

__all__ = ["Slave", "INTERPOLATION_MODES"]

#: How a slave may treat an input inside one of its steps (see :meth:`Slave.set_input_interpolation`).
INTERPOLATION_MODES = ("hold", "interpolate", "extrapolate")


class Slave(ABC):
    """Base class of co-simulation slaves.

    Parameters
    ----------
    name : str
        Instance name in the scenario; results name variables ``"<name>.<variable>"``.
    """

    #: True when the slave can integrate inputs that change inside its steps
    #: (Model Exchange FMUs); the algorithm then tells it how per input.
    interpolates_inputs: bool = False

    #: True when setting inputs and reading outputs at the current time, without a step, gives
    #: the outputs for those inputs (FMUs): the master can then solve algebraic loops through it.
    evaluates_outputs: bool = False

    #: Time (s) at which the slave asked the simulation to stop, set when :meth:`do_step`
    #: returns False (it may lie inside the step, e.g. an FMU terminating at an event).
    stopped_at: float | None = None

    def __init__(self, name: str) -> None:
        self.name = name

    # --- interface --------------------------------------------------------------------------
    @property
    @abstractmethod
    def variables(self) -> Mapping[str, Variable]:
        """All variables by name, available before :meth:`setup`."""

    @abstractmethod
    def feedthrough_inputs(self) -> frozenset[str]:
        """Inputs on which some output depends within the same step (direct feedthrough)."""

    def default_experiment(self) -> dict[str, float] | None:
        """Default ``start``, ``stop``, ``step``, ``tolerance`` (s) if the slave has one."""
        return None

    # --- life cycle -------------------------------------------------------------------------
    @abstractmethod
    def setup(self, start_ns: int, stop_ns: int, seed: int) -> None:
        """Instantiate and apply parameters and start values."""

    @abstractmethod
    def initialize(self) -> None:
        """Finish initialization; afterwards outputs hold their values at the start time."""

    @abstractmethod
    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        """Advance from ``t_ns`` to ``t_ns + dt_ns``.

        Returns
        -------
        bool
            False when the slave asks the simulation to stop (e.g. FMI ``terminateSimulation``).

        Raises
        ------
        cosim.errors.SlaveError
            When the step fails; the message names the slave and the time.
        """

    def terminate(self) -> None:
        """Release resources. Must be safe to call more than once and after a failure."""

    def statistics(self) -> dict[str, Any]:
        """Slave-specific run statistics (e.g. a serial link's counters), merged into the run's."""
        return {}

    # --- values -----------------------------------------------------------------------------
    @abstractmethod
    def get(self, name: str) -> Any:
        """Value of any variable by name (slow path)."""

    @abstractmethod
    def set(self, name: str, value: Any) -> None:
        """Set an input or tunable parameter by name (slow path)."""

    def real_handle(self, names: Sequence[str]) -> Any:
        """Prepare fast access to the Real variables ``names``; returns an opaque handle."""
        return tuple(names)

    def get_reals(self, handle: Any) -> Sequence[float]:
        """Current values for a handle from :meth:`real_handle`.

        The returned sequence may be a buffer that the next call with the same handle
        overwrites; copy it if it must be kept.
        """
        return [float(self.get(n)) for n in handle]

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        """Set the Real inputs of a handle from :meth:`real_handle`."""
        for n, v in zip(handle, values):
            self.set(n, v)

    def evaluate_outputs(self, t_ns: int) -> None:
        """Bring the outputs up to date with the inputs just set, at ``t_ns``, without a step.

        Called by the algebraic-loop solver between setting inputs and reading outputs; FMUs
        compute on reading, so the default does nothing.
        """

    def output_jacobian(self, outputs: Sequence[str], inputs: Sequence[str]) -> Any:
        """``d outputs / d inputs`` at the current values (rows: outputs), or None when the
        slave cannot provide it (the loop solver then uses finite differences)."""
        return None

    def set_input_interpolation(self, name: str, mode: str) -> None:
        """Tell the slave how input ``name`` behaves inside a step.

        ``"hold"``: constant at the value set before the step; ``"interpolate"``: the value
        set before the step belongs to the *end* of the step (linear from the previous one);
        ``"extrapolate"``: it belongs to the *start* (linear from the two previous ones).
        Slaves that cannot use it (Co-Simulation FMUs, blocks) hold their inputs.
        """

    def max_input_derivative_order(self) -> int:
        """Highest order of input derivatives :meth:`set_input_derivatives` takes (0: none)."""
        return 0

    def input_derivatives_refused(self) -> str:
        """Why this slave takes no input derivatives (for the scenario's error message)."""
        return f"a {type(self).__name__} holds its inputs over each step"

    def derivative_handle(self, names: Sequence[str], orders: Sequence[int]) -> Any:
        """Prepare setting derivative ``orders[i]`` of the Real inputs ``names[i]``; an opaque handle."""
        raise NotImplementedError(f"{type(self).__name__} takes no input derivatives")

    def set_input_derivatives(self, handle: Any, values: Sequence[float]) -> None:
        """Set the input derivatives of a handle from :meth:`derivative_handle` for the next step."""
        raise NotImplementedError(f"{type(self).__name__} takes no input derivatives")

    def native_derivatives(self, handle: Any, names: Sequence[str]) -> tuple:
        """For the compiled loop: ``(where, orders, values, n)`` ctypes arrays of a derivative handle
        for the slave's kernel entry with inputs ``names`` (``values`` None: the entry has its own)."""
        return handle

    # --- the compiled inner loop (cosim.native) ---------------------------------------------
    def native_kind(self) -> int | None:
        """``cosim.native.K_*`` when this slave can step inside the compiled loop, else None."""
        return None

    def native_entry(self, in_handle: Any, out_handle: Any) -> Any:
        """A ``cosim.native.Entry`` with the slave's part filled in (kind, functions, value
        references), for the handles :meth:`real_handle` gave; None to step in Python."""
        return None

    def native_attach(self, entry: Any, dt_ns: int) -> None:
        """Called with the entry the kernel works on (inside its array) before the first step."""

    def native_resume(self, entry: Any, t_ns: int, dt_ns: int) -> tuple[bool, str]:
        """Finish what the kernel handed back (``entry.at`` says where it stopped).

        Returns ``(ok, resume)``: ``ok`` as from :meth:`do_step`; ``resume`` is ``"next"``
        when this slave's step is complete (the algorithm then reads its outputs) or
        ``"again"`` when the kernel should redo the entry (a refilled noise batch).
        """
        raise NotImplementedError(f"{type(self).__name__} does not step in the compiled loop")

    # --- helpers ----------------------------------------------------------------------------
    def names(self, causality: str) -> list[str]:
        """Names of the variables with the given causality, in declaration order."""
        return [n for n, v in self.variables.items() if v.causality == causality]

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}>"
