"""What the syntax checks of the targets share: the number pattern and a matcher of a line
against a grammar of statements. Each target's own check, of the subset of its language
that its skeletons emit, lives in its folder (``targets/<name>/hook.py``)."""

from __future__ import annotations

NUM = r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"


def statement(grammar: dict, line: str):
    """The first statement of ``grammar`` that ``line`` is, and its match (or ``None, None``)."""
    for kind, rx in grammar.items():
        m = rx.match(line)
        if m:
            return kind, m
    return None, None
