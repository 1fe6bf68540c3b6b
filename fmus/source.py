"""Read Modelica sources: single files and library folders, into one parsed program.

The front end parses one text at a time and drops ``within`` clauses, so a library laid
out like the MSL (one class per file, sub-packages as folders with ``package.mo``) is
re-nested here: each file's class is put inside the class of its folder's ``package.mo``.
Its parser takes one iterator per ``for``: several are rewritten as nested loops first; and
a subscript only on the last name of a reference: ``r[k].p`` is quoted first; and no array
type: ``type Vec3 = Real[3]`` is marked first (:mod:`fmus.array_types`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

from modelica.ir import nodes as ir
from modelica.lang import ModelicaSyntaxError, parse

from fmus.array_types import mark_array_types
from fmus.errors import ModelError
from fmus.repeated import check_repeated

__all__ = ["Sources", "load", "split_commas"]


@dataclass(frozen=True)
class Sources:
    """Parsed sources: the program and the text of every file (for locating errors)."""

    program: ir.Program
    texts: dict[str, str]

    def locate(self, word: str, scope: str | None = None) -> tuple[str, int]:
        """``(file, line)`` of ``word`` as a whole token in code (not in strings or comments).

        ``word`` may be a flat variable name (``frame.flange.tau[2]``): its longest written
        suffix is searched first (``flange.tau``, then ``tau``), so the line that wrote the
        qualified reference wins over an unrelated declaration of the last part.

        With ``scope`` (a qualified class name) the class's own lines are searched first, so
        a name common in a library is found where the model at hand uses it.
        """
        parts = [p.split("[")[0] for p in word.split(".")]
        for k in range(len(parts)):
            suffix = ".".join(parts[k:])
            found = self.search(re.compile(rf"(?<![\w.]){re.escape(suffix)}(?!\w)"), scope)
            if found is None and k == len(parts) - 1 and len(parts) > 1:
                found = self.search(re.compile(rf"(?<!\w){re.escape(suffix)}(?!\w)"), scope)
            if found is not None:
                return found
        return next(iter(self.texts), "<no source>"), 0

    def search(self, pattern: re.Pattern, scope: str | None = None) -> tuple[str, int] | None:
        """``(file, line)`` of the first line whose code matches ``pattern``, in ``scope``'s lines first."""
        if scope:
            short = scope.split(".")[-1]
            start = re.compile(rf"^\s*(?:partial\s+)?(?:model|block|class|connector|package|record|function)\s+"
                               rf"{re.escape(short)}\b")
            end = re.compile(rf"^\s*end\s+{re.escape(short)}\s*;")
            for file, text in self.texts.items():
                inside = False
                for number, line in enumerate(text.splitlines(), 1):
                    inside = inside or bool(start.search(line))
                    if inside and pattern.search(_code(line)):
                        return file, number
                    if inside and end.search(line):
                        break
        for file, text in self.texts.items():
            for number, line in enumerate(text.splitlines(), 1):
                if pattern.search(_code(line)):
                    return file, number
        return None


def _code(line: str) -> str:
    """The line without comments and string literals."""
    return re.sub(r'"(?:[^"\\]|\\.)*"', '""', line.split("//", 1)[0])


_FOR_HEADER = re.compile(r"\bfor\b([^;]*?)\bloop\b")
_END_FOR = re.compile(r"\bend\s+for\s*;")
_ITERATOR = re.compile(r"^\s*\w+\s+in\b")


def _masked(text: str) -> str:
    """``text`` with comments and string literals blanked (same length, newlines kept)."""
    def blank(m: re.Match) -> str:
        return re.sub(r"[^\n]", " ", m.group())
    return re.sub(r'//[^\n]*|/\*.*?\*/|"(?:[^"\\]|\\.)*"', blank, text, flags=re.S)


def _split_for_iterators(text: str) -> str:
    """``for i in A, j in B loop ... end for;`` as nested loops (the parser takes one iterator).

    Edits stay on their lines, so line numbers in messages are those of the file.
    """
    code = _masked(text)
    edits: list[tuple[int, int, str]] = []
    for header in _FOR_HEADER.finditer(code):
        parts = _iterators(header.group(1))
        if len(parts) < 2:
            continue
        edits.append((header.start(), header.end(), " ".join(f"for {p} loop" for p in parts)))
        depth, position = 1, header.end()
        while depth:
            opening, closing = _FOR_HEADER.search(code, position), _END_FOR.search(code, position)
            if closing is None:
                return text  # unbalanced: let the parser report it
            if opening is not None and opening.start() < closing.start():
                depth, position = depth + 1, opening.end()
            else:
                depth, position = depth - 1, closing.end()
        edits.append((position, position, " end for;" * (len(parts) - 1)))
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    return text


def split_commas(text: str) -> list[str]:
    """``text`` split at its top-level commas (not inside brackets), each part stripped.

    Parameters
    ----------
    text : str
        E.g. a ``for`` header ``i in 1:n, j in 1:m`` or a subscript ``k, 2``.
    """
    parts, depth, current = [], 0, ""
    for ch in text:
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            parts.append(current.strip())
            current = ""
        else:
            current += ch
    return [*parts, current.strip()]


def _iterators(header: str) -> list[str]:
    """The ``name in range`` parts of a for header, split at top-level commas."""
    parts = split_commas(header)
    return parts if all(_ITERATOR.match(p) for p in parts) else [header]


_INNER_SUBSCRIPT = re.compile(r"(?<![\w.'])([A-Za-z_]\w*\[[^\[\]\n;]*\])(?=\s*\.\s*[A-Za-z_])")


def _quote_inner_subscripts(text: str) -> str:
    """``r[k].p`` as the quoted name ``'r[k]'.p`` (the parser takes a subscript only on the last name).

    :mod:`fmus.elements` turns such a name back into one element of the array ``r``. Edits
    stay on their lines.
    """
    code = _masked(text)
    for match in reversed(list(_INNER_SUBSCRIPT.finditer(code))):
        text = text[:match.start()] + f"'{text[match.start():match.end()]}'" + text[match.end():]
    return text


def _parse_file(path: Path, texts: dict[str, str]) -> tuple[ir.Class, ...]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ModelError("no such file", str(path)) from None
    except (UnicodeDecodeError, IsADirectoryError) as exc:
        raise ModelError(f"cannot read Modelica source: {exc}", str(path)) from None
    texts[str(path)] = text
    try:
        marked = mark_array_types(text, _masked(text))
        classes = parse(_quote_inner_subscripts(_split_for_iterators(marked)), str(path)).classes
    except ModelicaSyntaxError as exc:
        raise ModelError(f"syntax error: {exc.msg}", str(path), exc.lineno or 0) from None
    check_repeated(text, str(path))
    return classes


def _order(folder: Path) -> list[str]:
    order = folder / "package.order"
    return order.read_text().split() if order.exists() else []


def _load_package(folder: Path, texts: dict[str, str]) -> ir.Class:
    """The package in ``folder``, with every file and sub-folder nested inside it."""
    head = folder / "package.mo"
    classes = _parse_file(head, texts)
    if len(classes) != 1 or classes[0].name != folder.name:
        raise ModelError(f"package.mo must define exactly the package {folder.name!r}", str(head), 1)
    package = classes[0]
    children: dict[str, ir.Class] = {}
    for entry in sorted(folder.iterdir()):
        if entry.is_dir() and (entry / "package.mo").exists():
            child = _load_package(entry, texts)
        elif entry.suffix == ".mo" and entry.name != "package.mo":
            found = _parse_file(entry, texts)
            if len(found) != 1 or found[0].name != entry.stem:
                raise ModelError(f"file must define exactly one class named {entry.stem!r}", str(entry), 1)
            child = found[0]
        else:
            continue
        children[child.name] = child
    rank = {name: i for i, name in enumerate(_order(folder))}
    nested = sorted(children.values(), key=lambda c: (rank.get(c.name, len(rank)), c.name))
    return replace(package, classes=package.classes + tuple(nested))


SHIPPED_MSL = Path(__file__).parent / "msl" / "Modelica"
"""The part of the Modelica Standard Library fmus ships, loaded when a model names ``Modelica.``
and the paths give no ``Modelica`` library of their own."""
_USES_MSL = re.compile(r"(?<![\w.])Modelica\.")


def shipped_msl_hint(name: str) -> str:
    """What to add to a refusal of the class or function ``name``: that fmus ships part of the MSL only."""
    if name != "Modelica" and not name.startswith("Modelica."):
        return ""
    return ("; fmus ships only part of the Modelica Standard Library (Units.SI, SIunits, Units.Conversions, "
            "Constants, Math's elementary functions, Icons, Blocks.Interfaces): declare what else the model uses")


def load(paths: list[str | Path]) -> Sources:
    """Parse ``.mo`` files and library folders into one program.

    Parameters
    ----------
    paths : list of str or Path
        Each a ``.mo`` file, or a folder holding ``package.mo`` (a library laid out like
        the Modelica Standard Library). Where they name ``Modelica.`` but give no ``Modelica``
        library, the part of it fmus ships is loaded too (:data:`SHIPPED_MSL`).

    Raises
    ------
    ModelError
        A missing path or a syntax error, with ``file:line``.
    """
    texts: dict[str, str] = {}
    classes: list[ir.Class] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            if not (path / "package.mo").exists():
                raise ModelError("folder has no package.mo (not a Modelica library)", str(path))
            classes.append(_load_package(path, texts))
        elif path.exists():
            classes.extend(_parse_file(path, texts))
        else:
            raise ModelError("no such file or library folder", str(path))
    if all(c.name != "Modelica" for c in classes) and any(_USES_MSL.search(_masked(t)) for t in texts.values()):
        classes.append(_load_package(SHIPPED_MSL, texts))  # the part of the MSL fmus ships
    return Sources(ir.Program(tuple(classes)), texts)
