"""Integer-nanosecond time, converted to float seconds only at the edge (after libcosim).

1000 steps of 1 ms end exactly at 1 s because the master adds integers.
"""

from __future__ import annotations

__all__ = ["NS_PER_S", "to_ns", "to_seconds", "format_seconds"]

NS_PER_S = 1_000_000_000


def to_ns(seconds: float, what: str = "time") -> int:
    """Convert seconds to integer nanoseconds.

    Parameters
    ----------
    seconds : float
        A time or duration in seconds.
    what : str
        Name used in the error message.

    Raises
    ------
    ValueError
        When the value is not finite or not a whole number of nanoseconds
        (to within 1e-3 ns, which absorbs decimal-to-binary rounding).
    """
    value = float(seconds)
    if value != value or value in (float("inf"), float("-inf")):
        raise ValueError(f"{what} must be finite, got {seconds!r}")
    ns = round(value * NS_PER_S)
    if abs(value * NS_PER_S - ns) > 1e-3 * max(1.0, abs(value)):
        raise ValueError(f"{what} = {seconds!r} s is not a whole number of nanoseconds")
    return int(ns)


def to_seconds(ns: int) -> float:
    """Integer nanoseconds to float seconds (correctly rounded)."""
    return ns / NS_PER_S


def format_seconds(ns: int) -> str:
    """Short human-readable form of a time in nanoseconds, e.g. ``'0.001 s'``."""
    return f"{ns / NS_PER_S:.9g} s"
