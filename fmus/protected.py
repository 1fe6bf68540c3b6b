"""Protected elements read from outside their class (``m.x`` with ``x`` protected), refused at the line.

The parser drops ``protected``/``public``: every element comes out public, so the front end
flattens ``y = m.x`` with a protected ``x`` (invalid, specification 4.1: protected elements
are reached only from inside the class and the classes extending it). The sections are read
back from the tokens here: the lines each class spends in a protected section.
"""

from __future__ import annotations

import functools

from modelica.ir import nodes as ir
from modelica.lang.lexer import Kind, tokenize

from fmus.errors import ModelError
from fmus.exprs import nodes

__all__ = ["ProtectedLines", "check_access"]

_CLASS_WORDS = frozenset({"model", "block", "class", "connector", "record", "package", "function", "type"})


class ProtectedLines:
    """Per file, the lines written in a protected section of the innermost class around them."""

    def __init__(self, texts: dict[str, str]) -> None:
        self._texts = texts

    @functools.cache  # noqa: B019 -- one instance per build; the texts do not change
    def _lines(self, file: str) -> frozenset[int]:
        tokens = list(tokenize(self._texts.get(file, "")))
        stack, lines = [False], set()
        for i, token in enumerate(tokens):
            if token.kind is Kind.KEYWORD and token.text in ("protected", "public"):
                stack[-1] = token.text == "protected"
            elif token.kind is Kind.KEYWORD and token.text in _CLASS_WORDS and tokens[i + 1].kind is Kind.NAME \
                    and not (tokens[i + 2].kind is Kind.OP and tokens[i + 2].text == "=") \
                    and not (i > 0 and tokens[i - 1].text == "end"):
                stack.append(False)  # a long class definition: public until its own 'protected'
                continue
            elif token.kind is Kind.KEYWORD and token.text == "end" and tokens[i + 1].kind is Kind.NAME \
                    and len(stack) > 1:
                stack.pop()
                continue
            if stack[-1]:
                lines.add(token.line)
        return frozenset(lines)

    def __contains__(self, component: ir.Component) -> bool:
        span = component.span
        return span is not None and span.line in self._lines(span.file)


def check_access(cls: ir.Class, qualified: str, members, protected: ProtectedLines) -> None:
    """Refuse a reference of ``cls`` to a protected element of one of its components.

    Parameters
    ----------
    cls : modelica.ir.Class
        The class whose equations, algorithms and bindings are read.
    qualified : str
        Its name, for the message.
    members : callable
        ``members(component)``: the elements (name -> ``ir.Component``) of the component's
        class, inherited ones included, or None when it is not a class of the sources.
    protected : ProtectedLines
        The protected sections of the sources.

    Raises
    ------
    ModelError
        At the reference's line (or its declaration's).
    """
    components = {c.name: c for c in cls.components}
    items = [*cls.equations, *cls.initial_equations, *cls.algorithms, *cls.initial_algorithms]
    for item, span in [(i, getattr(i, "span", None)) for i in items] + [(c.modification, c.span) for c in cls.components]:
        for ref in (n for n in nodes(item) if isinstance(n, ir.Ref)):
            if len(ref.parts) < 2:
                continue
            head = components.get(ref.parts[0]) or components.get(ref.parts[0].strip("'").split("[")[0])
            inside = members(head) if head is not None else None
            name = ref.parts[1].split("[")[0]
            element = inside.get(name) if inside else None
            if element is not None and element in protected:
                span = span or head.span
                raise ModelError(f"{'.'.join(ref.parts)}: {name!r} is protected in {head.type_name}, and protected "
                                 f"elements are reached only from inside their class (in {qualified})",
                                 span.file if span else "", span.line if span else 0)
