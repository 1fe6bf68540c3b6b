"""``encapsulated`` classes (MLS 5.3.1): lookup from inside one stops at its boundary.

The front end's parser drops the prefix, so a name an encapsulated class takes from outside
(``y = Constants.g`` with ``Constants`` a sibling package) would be flattened as if it were
not encapsulated. The prefix is read from the source text here, and every name the class
uses is checked: it must be declared in the class (components, nested classes, imports,
iterators) or be predefined; a name that only an enclosing class declares is refused at the
line that uses it. A class nested in an encapsulated one sees what the classes from it up to
the encapsulated one declare, and nothing beyond.
"""

from __future__ import annotations

import re
from collections.abc import Iterator

from modelica.ir import nodes as ir

from fmus.errors import ModelError
from fmus.exprs import nodes
from fmus.source import Sources, _masked

__all__ = ["check_encapsulated"]

_HEAD = re.compile(r"^\s*(?:(?:encapsulated|partial|replaceable|final|redeclare|expandable|operator|pure|impure)\s+)*"
                   r"(?:model|block|class|connector|package|record|function|type)\s+(\w+)")
_ENCAPSULATED = re.compile(r"^\s*(?:\w+\s+)*?encapsulated\b")
_END = re.compile(r"^\s*end\s+(\w+)\s*;")
_WITHIN = re.compile(r"^\s*within\s+([\w.]+)\s*;")


def _sealed(sources: Sources) -> Iterator[tuple[str, int, str, int]]:
    """``(qualified name, depth of its encapsulated class, file, line)`` of every class declared
    ``encapsulated`` or nested in one; the depth counts the parts of the encapsulated class's name."""
    for file, text in sources.texts.items():
        stack: list[str] = []
        sealed: list[int] = []  # depths of the encapsulated classes open at this line
        for number, line in enumerate(_masked(text).splitlines(), 1):
            within = _WITHIN.match(line)
            if within:
                stack = within.group(1).split(".")
                continue
            head = _HEAD.match(line)
            if head and not re.search(rf"\b{head.group(1)}\s*=", line):  # not a short class definition
                stack.append(head.group(1))
                if _ENCAPSULATED.match(line):
                    sealed.append(len(stack))
                if sealed:
                    yield ".".join(stack), sealed[-1], file, number
            end = _END.match(line)
            if end and stack and stack[-1] == end.group(1):
                if sealed and sealed[-1] == len(stack):
                    sealed.pop()
                stack.pop()


def _chain(program: ir.Program, qualified: str) -> list[ir.Class] | None:
    """The classes from the top level down to ``qualified``."""
    chain, classes = [], program.classes
    for part in qualified.split("."):
        found = next((c for c in classes if c.name == part), None)
        if found is None:
            return None
        chain.append(found)
        classes = found.classes
    return chain


def _declared(cls: ir.Class, program: ir.Program) -> set[str]:
    """Names a class declares itself: components, nested classes, imports, iterators."""
    names = {c.name for c in cls.components} | {c.name for c in cls.classes}
    for imp in cls.imports:
        if imp.wildcard:
            chain = _chain(program, imp.path)
            if chain:
                names |= {c.name for c in chain[-1].classes} | {c.name for c in chain[-1].components}
        else:
            names.add(imp.alias or imp.path.split(".")[-1])
    for node in nodes((cls.equations, cls.initial_equations, cls.algorithms, cls.initial_algorithms,
                        tuple(c.modification for c in cls.components))):
        if isinstance(node, ir.ForEquation | ir.ForStatement):
            names.add(node.index)
        elif isinstance(node, ir.Comprehension):
            names |= {name for name, _ in node.iterators}
    return names


def _used(cls: ir.Class) -> Iterator[str]:
    """The first part of every name the class's body looks up."""
    for component in cls.components:
        yield component.type_name.split(".")[0]
    for base in cls.extends:
        yield base.type_name.split(".")[0]
    body = (tuple(c.modification for c in cls.components), tuple(c.condition for c in cls.components),
            tuple(e.modification for e in cls.extends), cls.equations, cls.initial_equations, cls.algorithms,
            cls.initial_algorithms)
    for node in nodes(body):
        if isinstance(node, ir.Ref):
            yield node.parts[0]
        elif isinstance(node, ir.Call):
            yield node.name.split(".")[0]


def _use_line(sources: Sources, file: str, line: int, cls: str, name: str) -> int:
    """The first line of the class (declared at ``line``) that uses ``name`` (else ``line``)."""
    token = re.compile(rf"(?<![\w.]){re.escape(name)}\b")
    for number, text in enumerate(_masked(sources.texts[file]).splitlines()[line - 1:], line):
        if number > line and token.search(text):
            return number
        if re.match(rf"^\s*end\s+{cls}\s*;", text):
            break
    return line


def check_encapsulated(sources: Sources, used: set[int], program: ir.Program) -> None:
    """Refuse a name an encapsulated class takes from an enclosing class.

    Parameters
    ----------
    sources : Sources
    used : set of int
        ``id()`` of the classes of ``program`` the model uses (see :func:`fmus.validate.check_classes`).
    program : Program
        The program those classes belong to (the sources' own, after our passes on it).

    Raises
    ------
    ModelError
        At the line of the first such use, naming the class and the name.
    """
    for qualified, depth, file, line in _sealed(sources):
        chain = _chain(program, qualified)
        if chain is None or id(chain[-1]) not in used:
            continue
        cls = chain[-1]
        local = set().union(*(_declared(inner, program) for inner in chain[depth - 1:]))
        outside = {c.name for c in program.classes}
        for enclosing in chain[:depth - 1]:
            outside |= {c.name for c in enclosing.classes} | {c.name for c in enclosing.components}
        for name in _used(cls):
            if name not in local and name in outside:
                sealed = ".".join(qualified.split(".")[:depth])
                where = "the encapsulated class" if sealed == qualified else f"{qualified}, nested in the encapsulated class"
                raise ModelError(f"{name!r} is not visible in {where} {sealed}: lookup stops at its boundary "
                                 "(import it)", file, _use_line(sources, file, line, cls.name, name))
