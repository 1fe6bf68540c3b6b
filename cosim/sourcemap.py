"""Find the line of a key in a TOML text (tomllib keeps no positions).

A path such as ``("connections", 2, "to")`` is located by finding the header of the third
``[[connections]]`` table, then the ``to = ...`` line inside it; ``("slaves", "pid",
"parameters", "kp")`` by ``[slaves.pid.parameters]`` or ``[slaves.pid]`` and then the
``parameters`` line or the ``kp`` key. Falls back to searching the text for the value.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

__all__ = ["SourceMap"]

_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")


def _norm(key: str) -> str:
    return ".".join(part.strip().strip('"').strip("'") for part in re.split(r"\.(?=(?:[^\"]*\"[^\"]*\")*[^\"]*$)", key))


class SourceMap:
    """Line lookup for one TOML text.

    Parameters
    ----------
    text : str
        The TOML source.
    filename : str
        Shown in locations (``"filename:line"``).
    """

    def __init__(self, text: str, filename: str) -> None:
        self.filename = filename
        self.lines = text.splitlines()
        # sections: (start line index, table path tuple with array indices, end index)
        counters: dict[str, int] = {}
        heads: list[tuple[int, tuple]] = [(0, ())]
        for i, line in enumerate(self.lines):
            m = _HEADER.match(line)
            if not m:
                continue
            name = _norm(m.group(2))
            parts: list = name.split(".")
            if m.group(1) == "[[":
                counters[name] = counters.get(name, -1) + 1
                parts = [*parts, counters[name]]
            heads.append((i, tuple(parts)))
        self.sections = [(start, path, heads[j + 1][0] if j + 1 < len(heads) else len(self.lines))
                         for j, (start, path) in enumerate(heads)]

    def line(self, path: Sequence, value: object = None) -> int | None:
        """1-based line of ``path`` (keys and array indices), or None."""
        path = tuple(path)
        best = None
        for start, sect, end in self.sections:
            n = len(sect)
            if sect == path[:n] and (best is None or n > len(best[1])):
                best = (start, sect, end)
        if best is not None:
            start, sect, end = best
            rest = [p for p in path[len(sect):] if not isinstance(p, int)]
            if not rest:
                return start + 1 if sect else self._search(value)
            # dotted keys in the section: "parameters.kp = 1" or "parameters = { kp = 1 }"
            for depth in range(len(rest), 0, -1):
                key = r"\.".join(re.escape(str(k)) for k in rest[:depth])
                pat = re.compile(rf'^\s*["\']?{key}["\']?\s*=')
                for i in range(start + (1 if sect else 0), end):
                    if pat.match(self.lines[i]):
                        if depth < len(rest):
                            sub = re.compile(rf'["\']?\b{re.escape(str(rest[-1]))}\b["\']?\s*=')
                            for j in range(i, end):
                                if sub.search(self.lines[j]):
                                    return j + 1
                        return i + 1
            # inline table entries of an array: connections = [ {from = ..}, ...] -> search value
        return self._search(value)

    def _search(self, value: object) -> int | None:
        if value is None:
            return None
        needle = f'"{value}"' if isinstance(value, str) else str(value)
        for i, line in enumerate(self.lines):
            if needle in line:
                return i + 1
        return None

    def where(self, path: Sequence, value: object = None) -> str:
        """``"file:line"`` (or just the file name if the line is unknown)."""
        line = self.line(path, value)
        return f"{self.filename}:{line}" if line else self.filename
