"""Description of one slave variable, common to FMUs and Python blocks."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Variable", "normalize_type", "PARAMETER_CAUSALITIES"]

PARAMETER_CAUSALITIES = frozenset({"parameter", "calculatedParameter", "structuralParameter"})

_TYPE_MAP = {
    "Real": "Real",
    "Float64": "Real",
    "Float32": "Real",
    "Integer": "Integer",
    "Enumeration": "Integer",
    "Int8": "Integer",
    "UInt8": "Integer",
    "Int16": "Integer",
    "UInt16": "Integer",
    "Int32": "Integer",
    "UInt32": "Integer",
    "Int64": "Integer",
    "UInt64": "Integer",
    "Boolean": "Boolean",
    "String": "String",
}


def normalize_type(fmi_type: str) -> str:
    """Map an FMI 2 or FMI 3 type name onto ``Real``, ``Integer``, ``Boolean`` or ``String``."""
    return _TYPE_MAP.get(fmi_type, fmi_type)


@dataclass(frozen=True)
class Variable:
    """One variable of a slave.

    Attributes
    ----------
    name : str
        Name inside the slave (``inertia.phi``, ``u``).
    type : str
        ``Real``, ``Integer``, ``Boolean`` or ``String`` (FMI 3 types are mapped onto these).
    causality : str
        ``input``, ``output``, ``parameter``, ``local``, ``independent``, ...
    variability : str
        ``constant``, ``fixed``, ``tunable``, ``discrete`` or ``continuous``.
    start : object
        Start value, if any.
    unit, description : str
        Metadata carried into results.
    fmi_type : str
        The FMI type as declared (``Float32``, ``Int8``, ``Enumeration``...; FMI 2 names for FMI 2
        FMUs); empty for Python blocks, whose variables are Real.
    items : tuple of (str, int)
        The items of an enumeration.
    """

    name: str
    type: str = "Real"
    causality: str = "local"
    variability: str = "continuous"
    start: Any = None
    unit: str = ""
    description: str = ""
    fmi_type: str = ""
    items: tuple[tuple[str, int], ...] = ()

    @property
    def is_parameter(self) -> bool:
        """True for parameters of any kind."""
        return self.causality in PARAMETER_CAUSALITIES

    @property
    def declared_type(self) -> str:
        """The FMI type (``fmi_type``, else ``type``)."""
        return self.fmi_type or self.type

    @property
    def item_values(self) -> dict[str, int] | None:
        """Enumeration items by name, or None for other types."""
        return dict(self.items) if self.declared_type == "Enumeration" else None

    @property
    def is_numeric(self) -> bool:
        """True when the value can be recorded as a float."""
        return self.type in ("Real", "Integer", "Boolean")

    @property
    def is_text(self) -> bool:
        """True for String and Binary variables (recorded as Python values, not floats)."""
        return self.type in ("String", "Binary")
