"""The one place that makes experta importable.

experta 1.9.4 (the last release) pins ``frozendict==1.2``, whose class derives from
``collections.Mapping``. That alias was removed in Python 3.10, so ``import experta``
fails on every current Python. frozendict 1.2 needs nothing else from the old alias
set, so restoring ``collections.Mapping`` (pointing at ``collections.abc.Mapping``, the
same class it always aliased) before the first import is enough, and leaves every other
module untouched.

Import experta names from here (``from archimedes.experta_compat import Rule``) or
import this module before ``import experta``; rule files loaded by archimedes get it
for free because the loader imports this module first.
"""

import collections
import collections.abc

if not hasattr(collections, "Mapping"):
    collections.Mapping = collections.abc.Mapping  # type: ignore[attr-defined]

import experta  # noqa: E402
from experta import (  # noqa: E402,F401
    AS,
    EXISTS,
    FORALL,
    L,
    MATCH,
    NOT,
    OR,
    AND,
    P,
    TEST,
    W,
    DefFacts,
    Fact,
    Field,
    KnowledgeEngine,
    Rule,
)

__all__ = [
    "experta", "AS", "EXISTS", "FORALL", "L", "MATCH", "NOT", "OR", "AND", "P", "TEST", "W",
    "DefFacts", "Fact", "Field", "KnowledgeEngine", "Rule",
]
