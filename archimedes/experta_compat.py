"""The one place that makes experta importable, and fast enough to plan with.

experta 1.9.4 (the last release) pins ``frozendict==1.2``, whose class derives from
``collections.Mapping``. That alias was removed in Python 3.10, so ``import experta``
fails on every current Python. frozendict 1.2 needs nothing else from the old alias
set, so restoring ``collections.Mapping`` (pointing at ``collections.abc.Mapping``, the
same class it always aliased) before the first import is enough, and leaves every other
module untouched.

experta's Rete matcher is correct but does two things in O(memory) that need not be:

* the root hands every fact to every pattern's type test (a copy of the token for each);
  :func:`_route_by_type` sends it only to the tests of its own type;
* a join compares each arriving token with every token on the other side;
  :func:`_hashed_joins` compares it only with the tokens that bind the variables both
  sides share to the same values, and still runs experta's own match on each of those,
  so the matches (and negated bindings) are exactly experta's.

Both are patched into experta's classes here, once, before any engine is built.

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

from experta.matchers.rete.check import TypeCheck  # noqa: E402
from experta.matchers.rete.nodes import BusNode, OrdinaryMatchNode  # noqa: E402
from experta.matchers.rete.token import Token  # noqa: E402


def _route_by_type() -> None:
    """The root node passes a fact only to the children that can take it."""
    def children_for(bus, fact):
        cache = bus.__dict__.setdefault("_by_type", {})
        if cache.get("size") != len(bus.children):       # the network was (re)built
            cache.clear()
            cache["size"] = len(bus.children)
        kind = type(fact)
        if kind not in cache:
            cache[kind] = [c for c in bus.children
                           if not isinstance(c.node.matcher, TypeCheck) or c.node.matcher.fact_type is kind]
        return cache[kind]

    def add(self, fact):
        token = Token.valid(fact)
        for child in children_for(self, fact):
            child.callback(token)

    def remove(self, fact):
        token = Token.invalid(fact)
        for child in children_for(self, fact):
            child.callback(token)

    BusNode.add, BusNode.remove = add, remove


class _JoinSide:
    """One input of a join: its token infos, bucketed by the values of the variables
    both inputs bind (``keys``), or in one bucket while those are not known."""

    def __init__(self):
        self.buckets: dict = {(): []}
        self.keys: tuple | None = None
        self.names: frozenset | None = None      # the variables its tokens bind

    def key_of(self, context: dict):
        return tuple(context[k] for k in self.keys) if self.keys else ()

    def add(self, info, context):
        self.buckets.setdefault(self.key_of(context), []).append(info)

    def remove(self, info, context):
        bucket = self.buckets.get(self.key_of(context), [])
        if info in bucket:
            bucket.remove(info)

    def candidates(self, context):
        return self.buckets.get(self.key_of(context), ())

    def rebucket(self, keys: tuple | None):
        infos = [i for b in self.buckets.values() for i in b]
        self.keys, self.buckets = keys, {(): []} if not keys else {}
        for info in infos:
            self.add(info, dict(info.context))


def _hashed_joins() -> None:
    """Joins look up the matching side's bucket instead of scanning all of it."""
    def names(context) -> frozenset:
        return frozenset(k for k in context if isinstance(k, str))

    def reset(self):
        self.left_memory, self.right_memory = _JoinSide(), _JoinSide()
        self._shared = None                     # None: not known yet; False: cannot bucket

    def settle(self, mine: _JoinSide, context: dict):
        """Learn the shared variables from the first tokens of both sides; give up
        bucketing (scan, as experta does) if a token binds a different set."""
        here = names(context)
        if mine.names is None:
            mine.names = here
        elif here != mine.names and self._shared is not False:
            self._shared = False
            self.left_memory.rebucket(None)
            self.right_memory.rebucket(None)
        if self._shared is None and self.left_memory.names is not None and self.right_memory.names is not None:
            shared = tuple(sorted(self.left_memory.names & self.right_memory.names))
            try:
                for side in (self.left_memory, self.right_memory):
                    side.rebucket(shared)
                self._shared = shared
            except TypeError:                    # an unhashable value: scan instead
                self._shared = False
                self.left_memory.rebucket(None)
                self.right_memory.rebucket(None)

    def activation(self, token, mine: _JoinSide, other: _JoinSide, is_left: bool):
        settle(self, mine, token.context)
        info = token.to_info()
        try:
            if token.is_valid():
                mine.add(info, token.context)
            else:
                mine.remove(info, token.context)
            found = list(other.candidates(token.context))
        except TypeError:
            self._shared = False
            self.left_memory.rebucket(None)
            self.right_memory.rebucket(None)
            return activation(self, token, mine, other, is_left)
        for other_data, other_context in found:
            other_context = dict(other_context)
            left, right = (token.context, other_context) if is_left else (other_context, token.context)
            if not self.matcher(left, right):
                continue
            newcontext = {k: v for k, v in token.context.items() if isinstance(k, str)}
            for k, v in other_context.items():
                if not isinstance(k, tuple):
                    newcontext[k] = v
            newtoken = Token(token.tag, token.data | other_data, newcontext)
            for child in self.children:
                child.callback(newtoken)

    OrdinaryMatchNode._reset = reset
    OrdinaryMatchNode._activate_left = lambda self, token: activation(
        self, token, self.left_memory, self.right_memory, True)
    OrdinaryMatchNode._activate_right = lambda self, token: activation(
        self, token, self.right_memory, self.left_memory, False)


_route_by_type()
_hashed_joins()

__all__ = [
    "experta", "AS", "EXISTS", "FORALL", "L", "MATCH", "NOT", "OR", "AND", "P", "TEST", "W",
    "DefFacts", "Fact", "Field", "KnowledgeEngine", "Rule",
]
