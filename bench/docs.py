"""What the benchmarks share: median (min–max) of repeats, and the generated blocks of the docs.

A doc's generated block sits between ``<!-- bench:NAME -->`` and ``<!-- /bench:NAME -->``; a
benchmark rewrites it from its own results, so the figures in the docs are never typed by hand.
"""

from __future__ import annotations

import re
import statistics
from pathlib import Path

__all__ = ["spread", "fmt", "write_block"]


def spread(values: list[float]) -> dict:
    """Median, min, max and count of repeated measurements."""
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "n": len(values)}


def fmt(d: dict, digits: int = 1) -> str:
    """``median (min–max)`` of a :func:`spread`."""
    return f"{d['median']:.{digits}f} ({d['min']:.{digits}f}–{d['max']:.{digits}f})"


def write_block(path: Path, name: str, text: str) -> None:
    """Replace the generated block ``name`` of the doc at ``path`` with ``text`` (no block: unchanged)."""
    mark = re.compile(rf"(<!-- bench:{name} -->).*?(<!-- /bench:{name} -->)", re.S)
    doc = path.read_text()
    if mark.search(doc):
        path.write_text(mark.sub(lambda m: f"{m.group(1)}\n{text}\n{m.group(2)}", doc))
