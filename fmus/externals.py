"""``external "C"`` function declarations, read from the source text.

The front end's parser reads and drops a function's external clause, so it is read here from
the text after the function's last declaration: ``external ["C"] [y =] [f(a, b)] [annotation(...)];``.
Supported (:func:`external_call`): Real, Integer and Boolean scalar inputs and one Real or
Integer scalar output, the explicit form ``y = f(a, b)`` with the inputs as arguments, and the
default form (``external "C";``: the C function of the Modelica function's name, its inputs
in order). The annotation's ``Include`` is C code placed before the call; an ``#include
"x.h"`` in it is replaced by the file, found in ``IncludeDirectory`` (default
``modelica://<top package>/Resources/Include``), so the FMU's sources stand alone.
``Library`` may name the C math library ``m`` only (the FMU links nothing else).
What else the specification allows (arrays, strings, records, output by pointer,
``"FORTRAN 77"``, other libraries) is refused with file:line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from modelica.ir import nodes as ir
from modelica.lang import ModelicaSyntaxError, parse

from fmus.errors import ModelError
from fmus.source import Sources, _masked
from fmus.symbolic import SUPPORTED_CALLS

__all__ = ["External", "builtin_of", "external_call", "external_clause"]

_C_TYPES = {"Real": "double", "Integer": "int", "Boolean": "int"}
_QUOTED_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*"([^"]+)"[ \t]*$', re.M)


@dataclass(frozen=True)
class External:
    """A C function a Modelica function calls: ``output = function(args)``."""

    function: str                       # the C name
    args: tuple[tuple[str, str], ...]   # (input, C type), in the C call's order
    result: str                         # C type of the result
    code: str                           # C text before the call: the Include, quoted headers inlined
    where: tuple[str, int]

    def prototype(self) -> str:
        """The C declaration of the function, from the Modelica types (gcc refuses one that contradicts it)."""
        return f"{self.result} {self.function}({', '.join(t for _, t in self.args) or 'void'});"


def _clause(text: str, start: int, name: str) -> tuple[int, str] | None:
    """Offset and text of the external clause between ``start`` and ``end name;`` (None: there is none)."""
    code = _masked(text)
    end = re.compile(rf"\bend\s+{re.escape(name)}\s*;").search(code, start)
    found = re.compile(r"\bexternal\b").search(code, start, end.start() if end else len(code))
    if found is None:
        return None
    depth = 0
    for k in range(found.start(), len(code)):
        depth += code[k] == "("
        depth -= code[k] == ")"
        if code[k] == ";" and depth == 0:
            return found.start(), text[found.end():k]
    return None


def _annotation(text: str, where: tuple[str, int]) -> dict[str, ir.Modification]:
    """The entries of ``annotation(...)`` (``text``), parsed by the front end on a class of its own."""
    try:
        return dict(parse(f"model GmExternal\n  annotation{text};\nend GmExternal;\n").classes[0].annotation.entries)
    except ModelicaSyntaxError as exc:
        raise ModelError(f"cannot read the external clause's annotation: {exc.msg}", *where) from None


def _strings(entry: ir.Modification | None, what: str, where: tuple[str, int]) -> list[str]:
    if entry is None:
        return []
    values = entry.value.elements if isinstance(entry.value, ir.Array) else (entry.value,)
    if not all(isinstance(v, ir.StringLiteral) for v in values):
        raise ModelError(f"annotation {what} must be a string or an array of strings", *where)
    return [v.value for v in values]


def _folder(uri: str, sources: Sources, where: tuple[str, int]) -> Path:
    """The folder a ``modelica://Package/path`` URI (or a plain path) names."""
    match = re.fullmatch(r"modelica://([^/]+)/?(.*)", uri)
    if match is None:
        return Path(uri.removeprefix("file://"))
    top = match.group(1).split(".")[0]
    for file in sources.texts:
        path = Path(file)
        if path.name == "package.mo" and path.parent.name == top:
            return path.parent / match.group(2)
        if re.search(rf"^\s*(?:encapsulated\s+)?package\s+{re.escape(top)}\b", sources.texts[file], re.M):
            return path.parent / match.group(2)
    raise ModelError(f"IncludeDirectory {uri!r}: no loaded package {top!r}", *where)


def _inlined(code: str, folders: list[Path], where: tuple[str, int], seen: frozenset[Path] = frozenset()) -> str:
    """``code`` with each ``#include "file"`` replaced by the file (searched in ``folders``), recursively."""
    def one(match: re.Match) -> str:
        found = next((f / match.group(1) for f in folders if (f / match.group(1)).is_file()), None)
        if found is None:
            raise ModelError(f"Include: {match.group(1)!r} not found in {', '.join(map(str, folders))}", *where)
        if found.resolve() in seen:
            return ""
        return _inlined(found.read_text(), [found.parent, *folders], where, seen | {found.resolve()})

    return _QUOTED_INCLUDE.sub(one, code)


def external_clause(sources: Sources, cls: ir.Class) -> tuple[str, str, tuple[str, int]] | None:
    """The language of a function's external clause (default ``"C"``), the text after it, and where it is
    (None: the function has no external clause)."""
    spans = [c.span for c in cls.components if c.span is not None]
    if cls.algorithms or not spans:
        return None
    file, text = spans[-1].file, sources.texts.get(spans[-1].file, "")
    start = sum(len(line) for line in text.splitlines(keepends=True)[:max(s.line for s in spans)])
    clause = _clause(text, start, cls.name)
    if clause is None:
        return None
    offset, body = clause
    head = re.match(r'\s*(?:"((?:[^"\\]|\\.)*)")?\s*', body)
    return (head.group(1) if head.group(1) is not None else "C"), body[head.end():], \
        (file, text.count("\n", 0, offset) + 1)


_FORM = re.compile(r"\s*(?:(\w+)\s*=\s*)?(\w+)\s*\(([^()]*)\)\s*")  # [y =] f(a, b)


def _call_and_annotation(rest: str) -> tuple[str, str]:
    """The text after an external clause's language: its call, and its ``annotation(...)`` ("" if none)."""
    split = re.search(r"\bannotation\s*\(", _masked(rest))
    return (rest[:split.start()], rest[split.end() - 1:]) if split else (rest, "")


def builtin_of(sources: Sources, qualified: str, cls: ir.Class) -> tuple[str, tuple[int, ...]] | None:
    """The built-in an ``external "builtin"`` function names and, for each of its arguments, the index of the
    function's input (None: the function has no such clause).

    Raises
    ------
    ModelError
        A clause of another form, or one naming no built-in :mod:`fmus.symbolic` translates, at file:line.
    """
    clause = external_clause(sources, cls)
    if clause is None or clause[0] != "builtin":
        return None
    _, text, where = clause
    inputs = [c.name for c in cls.components if c.causality == "input"]
    text, _ = _call_and_annotation(text)
    form = _FORM.fullmatch(text)
    if not text.strip():
        name, args = cls.name, inputs
    elif form is None or not all(a.strip() in inputs for a in form.group(3).split(",") if a.strip()):
        raise ModelError(f"external \"builtin\" function {qualified!r}: only 'external \"builtin\";' and "
                         f"'external \"builtin\" y = f(inputs)' are supported", *where)
    else:
        name, args = form.group(2), [a.strip() for a in form.group(3).split(",") if a.strip()]
    if name not in SUPPORTED_CALLS:
        raise ModelError(f"external \"builtin\" function {qualified!r} names {name!r}, which is no built-in "
                         f"function this translator knows", *where)
    return name, tuple(inputs.index(a) for a in args)


def external_call(sources: Sources, qualified: str, cls: ir.Class) -> External | None:
    """The external C function function ``qualified`` calls (None: it has no external clause, or one of
    ``"builtin"``, which :mod:`fmus.builtin_externals` restates).

    Raises
    ------
    ModelError
        A clause or signature this translator does not support (module docstring), with file:line.
    """
    clause = external_clause(sources, cls)
    if clause is None or (clause[0] == "builtin" and builtin_of(sources, qualified, cls)):
        return None
    language, rest, where = clause
    file = where[0]
    if language != "C":
        raise ModelError(f"external {language!r} function {qualified!r}: only external \"C\" and \"builtin\" are "
                         f"supported", *where)
    call_text, annotation = _call_and_annotation(rest)
    # the specification puts them on the external clause; some libraries put them on the function
    entries = {k: v for k, v in cls.annotation.entries.items() if k in ("Include", "IncludeDirectory", "Library")}
    entries |= _annotation(annotation, where) if annotation else {}
    inputs = [c for c in cls.components if c.causality == "input"]
    outputs = [c for c in cls.components if c.causality == "output"]
    for c in (*inputs, *outputs):
        if c.type_name not in _C_TYPES or c.dimensions or (c in outputs and c.type_name == "Boolean"):
            kind = f"{c.type_name}{'[]' if c.dimensions else ''}"
            raise ModelError(f"external function {qualified!r}: {c.causality} {kind} {c.name!r} is not supported "
                             f"(Real, Integer and Boolean scalar inputs, a Real or Integer scalar output are)",
                             c.span.file if c.span else file, c.span.line if c.span else where[1])
    if len(outputs) != 1:
        raise ModelError(f"external function {qualified!r} has {len(outputs)} outputs: one scalar output is supported",
                         *where)
    explicit = _FORM.fullmatch(call_text)
    if not call_text.strip():
        function, args = cls.name, [c.name for c in inputs]
    elif explicit is None or explicit.group(1) != outputs[0].name:
        raise ModelError(f"external function {qualified!r}: only the forms 'external \"C\";' and 'external \"C\" "
                         f"{outputs[0].name} = f(inputs)' are supported", *where)
    else:
        function = explicit.group(2)
        args = [a.strip() for a in explicit.group(3).split(",")] if explicit.group(3).strip() else []
    declared = {c.name: c for c in inputs}
    unknown = next((a for a in args if a not in declared), None)
    if unknown is not None:
        raise ModelError(f"external function {qualified!r}: argument {unknown!r} is not an input (the arguments "
                         f"supported are the inputs themselves)", *where)
    libraries = [name for name in _strings(entries.get("Library"), "Library", where) if name != "m"]
    if libraries:
        raise ModelError(f"external function {qualified!r}: Library {libraries[0]!r} is not supported (the FMU links "
                         f"the C math library 'm' only: give the code in Include)", *where)
    code = "\n".join(_strings(entries.get("Include"), "Include", where))
    if _QUOTED_INCLUDE.search(code):
        uris = (_strings(entries.get("IncludeDirectory"), "IncludeDirectory", where)
                or [f"modelica://{qualified.split('.')[0]}/Resources/Include"])
        code = _inlined(code, [_folder(uri, sources, where) for uri in uris], where)
    return External(function, tuple((a, _C_TYPES[declared[a].type_name]) for a in args),
                    _C_TYPES[outputs[0].type_name], code, where)
