"""Connections ``from = "a.y"`` → ``to = "b.u"``, with optional gain and offset.

A connection with ``derivative = n`` carries the ``n``-th time derivative of the input instead of
its value (``fmi2SetRealInputDerivatives``): a Co-Simulation FMU that can interpolate its inputs
then extrapolates the input with it inside each step instead of holding it.
"""

from __future__ import annotations

from dataclasses import dataclass

from cosim.errors import ScenarioError

__all__ = ["Connection", "split_ref"]


def split_ref(ref: str, where: str | None = None) -> tuple[str, str]:
    """Split ``"slave.variable.path"`` at the first dot into ``("slave", "variable.path")``."""
    if not isinstance(ref, str) or "." not in ref or ref.startswith(".") or ref.endswith("."):
        raise ScenarioError(f"{ref!r} is not of the form 'slave.variable'", where)
    slave, _, var = ref.partition(".")
    return slave, var


@dataclass(frozen=True)
class Connection:
    """One connection from a slave output to a slave input.

    The input receives ``gain * output + offset`` (Real variables only).

    Attributes
    ----------
    source, target : str
        ``"slave.variable"`` references.
    gain, offset : float
        Linear map applied on transfer.
    interpolation : {None, "linear", "hold"}
        How a Model Exchange input treats the value inside its steps; None chooses from the
        source's variability (continuous → linear, otherwise hold).
    derivative : int
        0: the input's value; ``n >= 1``: its ``n``-th time derivative at the communication
        point (the source is, e.g., the rate of an angle the value connection carries).
    where : str or None
        Location in the scenario file (``"file.toml:12"``) for error messages.
    """

    source: str
    target: str
    gain: float = 1.0
    offset: float = 0.0
    interpolation: str | None = None
    where: str | None = None
    derivative: int = 0

    @property
    def source_slave(self) -> str:
        return split_ref(self.source, self.where)[0]

    @property
    def source_variable(self) -> str:
        return split_ref(self.source, self.where)[1]

    @property
    def target_slave(self) -> str:
        return split_ref(self.target, self.where)[0]

    @property
    def target_variable(self) -> str:
        return split_ref(self.target, self.where)[1]

    @property
    def label(self) -> str:
        """``"a.y -> b.u"`` (``"a.y -> d1 b.u"`` for a derivative), for messages."""
        order = f"d{self.derivative} " if self.derivative else ""
        return f"{self.source} -> {order}{self.target}"
