"""Values of every FMI type: which conversions are lossless, and checking a value against a type.

FMI 2 types: Real, Integer (32 bit), Boolean, String, Enumeration. FMI 3: Float32/64,
Int8…UInt64, Boolean, String, Binary, Enumeration. A connection, ``--set`` value or event value
is converted when no information can be lost — to a wider integer, an integer to a float that
holds it exactly, a Boolean to 0/1, a float with an integral value to an integer in range — and
is refused otherwise with the reason. One exception, as every FMI master does: Float64 into
Float32 rounds to the nearest Float32 (no Float64 signal would pass an exactness test).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

__all__ = ["INT_RANGES", "coerce", "connection_converter", "ConversionError"]

#: Value range of each integer type (FMI 2 Integer is 32 bit).
INT_RANGES = {
    "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1),
    "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1), "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1),
    "Integer": (-2**31, 2**31 - 1),
}
_FLOATS = {"Real", "Float64", "Float32"}
_EXACT_IN_FLOAT64 = 2**53


class ConversionError(ValueError):
    """A value that does not fit its target type without loss."""


def _kind(fmi_type: str) -> str:
    if fmi_type in _FLOATS:
        return "float"
    if fmi_type in INT_RANGES:
        return "int"
    return {"Boolean": "bool", "String": "str", "Binary": "bytes", "Enumeration": "enum"}.get(fmi_type, fmi_type)


def _items(items: dict[str, int]) -> str:
    return "items: " + ", ".join(f"{n} = {i}" for n, i in items.items())


def _to_int(value: Any, fmi_type: str, items: dict[str, int] | None = None) -> int:
    if isinstance(value, str) and items is not None:
        if value in items:
            return items[value]
        raise ConversionError(f"{value!r} is not an item of the enumeration ({_items(items)})")
    if isinstance(value, bool):
        v = int(value)
    elif isinstance(value, int):
        v = value
    elif isinstance(value, float):
        if not math.isfinite(value) or value != int(value):
            raise ConversionError(f"{value!r} is not a whole number (an {fmi_type} cannot hold it)")
        v = int(value)
    else:
        raise ConversionError(f"{value!r} is not a number (an {fmi_type} is expected)")
    if items is not None:
        if v not in items.values():
            raise ConversionError(f"{v} is not an item of the enumeration ({_items(items)})")
        return v
    lo, hi = INT_RANGES[fmi_type]
    if not lo <= v <= hi:
        raise ConversionError(f"{v} is outside the range of {fmi_type} [{lo}, {hi}]")
    return v


def coerce(value: Any, fmi_type: str, items: dict[str, int] | None = None) -> Any:
    """``value`` as a value of ``fmi_type``, or :class:`ConversionError` saying why not.

    ``items`` maps the item names of an enumeration to their values (names are accepted too).
    """
    kind = _kind(fmi_type)
    if kind == "float":
        if isinstance(value, bool):
            return float(value)
        if isinstance(value, int):
            if abs(value) > _EXACT_IN_FLOAT64:
                raise ConversionError(f"{value} has more digits than a {fmi_type} holds exactly")
            return float(value)
        if isinstance(value, float):
            return value
        raise ConversionError(f"{value!r} is not a number (a {fmi_type} is expected)")
    if kind == "int":
        return _to_int(value, fmi_type)
    if kind == "enum":
        return _to_int(value, "Enumeration", items or {})
    if kind == "bool":
        if isinstance(value, bool):
            return value
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        raise ConversionError(f"{value!r} is not a Boolean (true/false, 1/0)")
    if kind == "str":
        if isinstance(value, str):
            return value
        raise ConversionError(f"{value!r} is not a string (write it in quotes)")
    if kind == "bytes":
        if isinstance(value, (bytes, bytearray)):
            return bytes(value)
        if isinstance(value, str):
            try:
                return bytes.fromhex(value)
            except ValueError:
                raise ConversionError(f"{value!r} is not hexadecimal bytes (e.g. \"0a1b\")") from None
        raise ConversionError(f"{value!r} is not Binary (bytes or a hexadecimal string)")
    raise ConversionError(f"values of type {fmi_type} are not supported")


def connection_converter(src_type: str, dst_type: str,
                         items: dict[str, int] | None = None) -> Callable[[Any], Any] | None:
    """How a connection from ``src_type`` to ``dst_type`` converts each value.

    Returns None when no conversion is needed (same type), else a function that raises
    :class:`ConversionError` on a value that would lose information.

    Raises
    ------
    ConversionError
        When no value of ``src_type`` converts without loss (String to Real, Real to Boolean...).
    """
    if src_type == dst_type or {src_type, dst_type} <= {"Real", "Float64"}:
        return None
    s, d = _kind(src_type), _kind(dst_type)
    numeric = {"float", "int", "bool", "enum"}
    if s in numeric and d in numeric and not (d == "bool" and s != "bool"):
        if s == "float" and d == "float":
            return float  # Float32 <-> Float64: widening exact, narrowing rounds (see module docstring)
        return lambda v: coerce(v, dst_type, items)
    raise ConversionError(f"a {src_type} cannot be converted to {dst_type} without loss")
