"""What the syntax checks of the targets share: the number pattern and a matcher of a line
against a grammar of statements. Each target's own check, of the subset of its language
that its skeletons emit, lives in its folder (``targets/<name>/hook.py``)."""

from __future__ import annotations

import re

NUM = r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
STRING = re.compile(r'"[^"]*"')          # a string literal


def statement(grammar: dict, line: str):
    """The first statement of ``grammar`` that ``line`` is, and its match (or ``None, None``)."""
    for kind, rx in grammar.items():
        m = rx.match(line)
        if m:
            return kind, m
    return None, None


def scan(text: str, start: int = 0):
    """Each character from ``start`` with the bracket depth and whether a string literal
    is open, both as they stand after it: ``(index, char, depth, quoted)``."""
    depth, quoted = 0, False
    for i in range(start, len(text)):
        ch = text[i]
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch in "([{":
            depth += 1
        elif not quoted and ch in ")]}":
            depth -= 1
        yield i, ch, depth, quoted


def split_top(text: str, sep: str = ",") -> list[str]:
    """Split at ``sep`` outside parentheses, brackets, braces and string literals (the
    pieces as they stand, untrimmed)."""
    out, last = [], 0
    for i, ch, depth, quoted in scan(text):
        if ch == sep and depth == 0 and not quoted:
            out.append(text[last:i])
            last = i + 1
    out.append(text[last:])
    return out


def count_arguments(text: str) -> int:
    """The number of arguments in a call's or a header's argument list."""
    return sum(1 for a in split_top(text) if a.strip())
