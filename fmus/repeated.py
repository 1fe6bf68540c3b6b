"""Names given twice in one modification or one call's named arguments, refused at their line.

The parser files a modification's entries and a call's named arguments in a dict, so of
``M m(k = 2, k = 3)`` or ``f(x = 1, x = 2)`` only the last survives, without a word. The
first is invalid Modelica (specification 7.2.4: an element designated twice), the second
too (12.4.1: an input given twice). ``x(start = 1), x(fixed = true)`` designates two
different attributes and is legal, but the parser would drop ``start``: refused as well,
with the advice to write both in one ``x(...)``. Annotations are not checked.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from modelica.lang.lexer import Kind, Token, tokenize

from fmus.errors import ModelError

__all__ = ["check_repeated"]

_OPEN = {"(": ")", "{": "}", "[": "]"}
_SKIPPED = frozenset({"each", "final"})


@dataclass
class _List:
    """A bracketed list being read; for a tracked one, the names its items gave so far (name -> with a value)."""

    tracked: bool          # a parenthesized list outside annotations
    quiet: bool = False    # inside an annotation
    given: dict[str, bool] = field(default_factory=dict)
    name: str | None = None
    line: int = 0
    value: bool = False
    start: bool = True


def _item_name(tokens: list[Token], i: int) -> str | None:
    """The dotted name an item starting at ``tokens[i]`` gives (``k``, ``x.start``), or None for an expression."""
    while tokens[i].kind is Kind.KEYWORD and tokens[i].text in _SKIPPED:
        i += 1
    parts = []
    while tokens[i].kind is Kind.NAME:
        parts.append(tokens[i].text)
        if not (tokens[i + 1].kind is Kind.OP and tokens[i + 1].text == "."):
            break
        i += 2
    follows = tokens[i + 1] if parts else None
    return ".".join(parts) if follows is not None and follows.kind is Kind.OP and follows.text in ("=", "(") else None


def _close_item(frame: _List, file: str) -> None:
    if frame.name is None:
        return
    if frame.name in frame.given:
        if frame.value and frame.given[frame.name]:
            raise ModelError(f"{frame.name!r} is given twice in one modification or argument list", file, frame.line)
        raise ModelError(f"{frame.name!r} is modified twice in one modification: write its attributes in one "
                         f"'{frame.name}(...)' (the front end would keep only the last)", file, frame.line)
    frame.given[frame.name] = frame.value


def check_repeated(text: str, file: str) -> None:
    """Refuse a name given twice in one modification or call (see the module docstring).

    Parameters
    ----------
    text : str
        A Modelica source that parses.
    file : str
        Its path, for the error.

    Raises
    ------
    ModelError
        At the line of the second occurrence.
    """
    tokens = list(tokenize(text))
    stack = [_List(tracked=False)]
    for i, token in enumerate(tokens):
        frame = stack[-1]
        if token.kind is Kind.OP and token.text in _OPEN:
            quiet = frame.quiet or (i > 0 and tokens[i - 1].kind is Kind.KEYWORD and tokens[i - 1].text == "annotation")
            stack.append(_List(tracked=token.text == "(" and not quiet, quiet=quiet))
            continue
        if token.kind is Kind.OP and token.text in _OPEN.values():
            if frame.tracked:
                _close_item(frame, file)
            if len(stack) > 1:
                stack.pop()
            continue
        if not frame.tracked:
            continue
        if frame.start:
            frame.start = False
            frame.name, frame.line, frame.value = _item_name(tokens, i), token.line, False
        if token.kind is Kind.OP and token.text == ",":
            _close_item(frame, file)
            frame.start, frame.name = True, None
        elif token.kind is Kind.OP and token.text == "=":
            frame.value = True
