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
* a join, or a NOT, compares each arriving token with every token on the other side;
  :func:`_hashed_joins` and :func:`_hashed_negations` compare it only with the tokens
  that bind the variables both sides share to the same values, and still run experta's
  own match on each of those, so the matches (and negated bindings) are exactly
  experta's.

and, on every node a fact passes, it copies the token through ``Token.__new__``, which
checks the type of every fact it holds, and asks the logging module whether the matcher
is being debugged. :func:`_lean_tokens` makes a new token only where a feature test
binds variables, as the tuple it is, and skips the debug line (experta's
``watchers.MATCHER`` then logs no activations); a pattern's chain of field tests, one
node a field, runs in one activation (:func:`_chain`), the usual tests (the fact's type,
a field equal to a constant, a field bound to a variable) inline rather than through a
call each. A field test splits its field's path once, and logs no line for each test
(:func:`_feature_check`; experta's ``watchers.MATCH`` then logs nothing either). The
joins, the negations and the rules' conflict sets keep each token by its facts and its
own context dict (:class:`_Side`), where experta freezes the context into a set of its
items (hashing every value bound, a state's tuple of the parts placed among them) on
every node the token reaches. A fact's plain values are stored, and
checked against its fields' types, without a dispatch and a schema object a value
(:func:`_lean_facts`). An activation's hash, which takes in every value its rule bound,
is worked out once (:func:`_hashed_activations`). The matcher gathers the agenda's
changes from the rules that have any (:func:`_quiet_rules_skipped`).

They are patched into experta's classes here, once, before any engine is built.

Import experta names from here (``from archimedes.experta_compat import Rule``) or
import this module before ``import experta``; rule files loaded by archimedes get it
for free because the loader imports this module first.
"""

import collections
import collections.abc
import operator
from contextlib import suppress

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

from experta.activation import Activation  # noqa: E402
from experta.factlist import FactList  # noqa: E402
from experta.matchers.rete import ReteMatcher  # noqa: E402
from experta.matchers.rete.abstract import OneInputNode, TwoInputNode  # noqa: E402
from experta.matchers.rete.check import FeatureCheck, TypeCheck  # noqa: E402
from experta.matchers.rete.nodes import (BusNode, ConflictSetNode, FeatureTesterNode, NotNode,  # noqa: E402
                                         OrdinaryMatchNode)
from experta.matchers.rete.token import Token  # noqa: E402
from experta.utils import freeze, unfreeze  # noqa: E402


_PATCHES: dict[type, dict] = {}
# (as the class holds them: a static method as the staticmethod it is)
_ORIGINAL = {cls: {n: cls.__dict__[n] if n in cls.__dict__ else getattr(cls, n) for n in names}
             for cls, names in ((BusNode, ("add", "remove")),
                                (OrdinaryMatchNode, ("_reset", "_activate_left", "_activate_right")),
                                (NotNode, ("_reset", "_activate_left", "_activate_right")),
                                (OneInputNode, ("activate",)), (TwoInputNode, ("activate_left", "activate_right")),
                                (FeatureTesterNode, ("_activate",)), (ConflictSetNode, ("_activate",)),
                                (FeatureCheck, ("__call__",)),
                                (Fact, ("__setitem__", "as_dict")), (FactList, ("_get_fact_id",)),
                                (Field, ("validate",)), (Activation, ("__hash__",)),
                                (ReteMatcher, ("changes",)))}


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

    # (the fact list takes only facts: the token of one is made without experta's checks)
    def add(self, fact):
        token = _token(_VALID, {fact}, {})
        for child in children_for(self, fact):
            child.callback(token)

    def remove(self, fact):
        token = _token(_INVALID, {fact}, {})
        for child in children_for(self, fact):
            child.callback(token)

    _PATCHES[BusNode] = {"add": add, "remove": remove}


class _Side:
    """One input of a two-input node: its tokens, each as ``(facts, context)`` (a
    frozenset and the token's own dict), bucketed by the values of the variables both
    inputs bind (``keys``); one bucket while those are not known. A bucket is a list of
    them, or for a negation's left input a dict of facts to ``[context, match count]``.

    experta keeps each token as a ``TokenInfo``, its context frozen into a set of its
    items (every bound value hashed, a state's tuple of the parts placed among them),
    and finds it again by both. At one node a token's context is the bindings its facts
    make along the one path of tests and joins to the node, so its facts alone tell it
    apart; the contexts are compared as dicts, never hashed."""

    def __init__(self, kind: type):
        self.kind = kind
        self.buckets: dict = {(): kind()}
        self.keys: tuple = ()
        self.key_of = _no_key
        self.names: frozenset | None = None      # the variables its tokens bind
        self.seen: frozenset | None = None       # the keys of a context that binds just those

    def set_keys(self, keys: tuple) -> None:
        """Bucket by the values of ``keys``: ``key_of(context)`` is their tuple."""
        self.keys = keys
        if not keys:
            self.key_of = _no_key
        elif len(keys) == 1:
            key = keys[0]
            self.key_of = lambda context: (context[key],)
        else:
            self.key_of = operator.itemgetter(*keys)

    def bucket(self, key: tuple):
        return self.buckets.setdefault(key, self.kind())

    def rebucket(self, keys: tuple) -> None:
        counted = self.kind is dict
        old = [e for b in self.buckets.values() for e in (b.items() if counted else b)]
        self.set_keys(keys)
        self.buckets = {(): self.kind()}
        for e in old:
            if counted:
                self.bucket(self.key_of(e[1][0]))[e[0]] = e[1]
            else:
                self.bucket(self.key_of(e[1])).append(e)


def _no_key(context: dict) -> tuple:
    return ()


def _reset_sides(left: type, right: type):
    def reset(self):
        self.left_memory, self.right_memory = _Side(left), _Side(right)
        self._shared = None                     # None: not known yet; False: cannot bucket
    return reset


def _scan(node) -> None:
    """Give up bucketing for this node: one bucket a side, as experta keeps them."""
    node._shared = False
    node.left_memory.rebucket(())
    node.right_memory.rebucket(())


def _key(node, mine: _Side, context: dict) -> tuple:
    """The bucket of a token arriving at ``mine``. The shared variables are learnt from
    the first token of each side; the node scans instead if a token binds another set
    of variables, or a value cannot be hashed."""
    if mine.seen is None or context.keys() != mine.seen:     # the keys seen bind the same variables
        here = frozenset(k for k in context if isinstance(k, str))
        if mine.names is None:
            mine.names = here
        elif here != mine.names and node._shared is not False:
            _scan(node)
        if here == mine.names:
            mine.seen = frozenset(context)
    left, right = node.left_memory, node.right_memory
    try:
        if node._shared is None and left.names is not None and right.names is not None:
            shared = tuple(sorted(left.names & right.names))
            left.rebucket(shared)
            right.rebucket(shared)
            node._shared = shared
        key = mine.key_of(context)
        hash(key)
        return key
    except TypeError:
        _scan(node)
        return ()


def _hashed_joins() -> None:
    """Joins look up the matching side's bucket instead of scanning all of it."""
    def activation(self, token, mine: _Side, other: _Side, is_left: bool):
        key = _key(self, mine, token.context)
        entry = (frozenset(token.data), token.context)
        if token.tag is _VALID:
            mine.bucket(key).append(entry)
        else:
            with suppress(ValueError):
                mine.bucket(key).remove(entry)
        for other_data, other_context in list(other.buckets.get(key, ())):
            left, right = (token.context, other_context) if is_left else (other_context, token.context)
            if not self.matcher(left, right):
                continue
            newcontext = {k: v for k, v in token.context.items() if isinstance(k, str)}
            for k, v in other_context.items():
                if not isinstance(k, tuple):
                    newcontext[k] = v
            newtoken = _token(token.tag, token.data | other_data, newcontext)
            for child in self.children:
                child.callback(newtoken)

    _PATCHES[OrdinaryMatchNode] = {
        "_reset": _reset_sides(list, list),
        "_activate_left": lambda self, token: activation(self, token, self.left_memory, self.right_memory, True),
        "_activate_right": lambda self, token: activation(self, token, self.right_memory, self.left_memory, False)}


def _hashed_negations() -> None:
    """A NOT counts, for each left token, the right tokens that match it, looking only
    in the bucket of the variables both sides bind."""
    def activate_left(self, token):
        key = _key(self, self.left_memory, token.context)
        facts = frozenset(token.data)
        rights = list(self.right_memory.buckets.get(key, ()))
        mine = self.left_memory.bucket(key)
        if token.tag is _VALID:
            count = sum(1 for _, rc in rights if self.matcher(token.context, rc))
            mine[facts] = [token.context, count]
        else:
            count = int(any(self.matcher(token.context, rc) for _, rc in rights))
            del mine[facts]
        if count == 0:
            for child in self.children:
                child.callback(token)

    def activate_right(self, token):
        key = _key(self, self.right_memory, token.context)
        entry = (frozenset(token.data), token.context)
        if token.tag is _VALID:
            self.right_memory.bucket(key).append(entry)
            inc = 1
        else:
            self.right_memory.bucket(key).remove(entry)
            inc = -1
        lefts = self.left_memory.bucket(key)
        for facts, left in list(lefts.items()):
            if self.matcher(left[0], token.context):
                left[1] += inc
                if (left[1] == 0 and inc == -1) or (left[1] == 1 and inc == 1):
                    # a copy of the context, as experta's TokenInfo gives each token it makes
                    newtoken = _token(_VALID if inc == -1 else _INVALID, set(facts), dict(left[0]))
                    for child in self.children:
                        child.callback(newtoken)

    _PATCHES[NotNode] = {"_reset": _reset_sides(dict, list), "_activate_left": activate_left,
                         "_activate_right": activate_right}


_VALID, _INVALID = Token.TagType.VALID, Token.TagType.INVALID


def _token(tag, data: set, context: dict) -> Token:
    """A token of facts the network already holds: ``Token(tag, data, context)``
    without its checks of each fact's type."""
    return tuple.__new__(Token, (tag, data, context))


def _lean_tokens() -> None:
    """No node changes a token it is given: a feature test whose match binds variables
    passes on a new token with the larger context (experta copies the token on entry to
    every node, then updates the copy). Every other node reads its token, and keeps
    only frozen copies of it, so one token serves all the children of a node. The tests
    and the context checks are experta's own."""
    def feature_activate(self, token):
        if len(token.data) != 1:
            raise ValueError("a feature test takes a token of one fact")
        fact = next(iter(token.data))
        tests, children = _chain(self)
        context = bound = token.context
        for mode, path, arg, test in tests:
            if mode is _CALL:
                match = test(fact)
                if match is True:
                    continue
                if not match:
                    return False
                if isinstance(match, collections.abc.Mapping):
                    for key, value in match.items():
                        if isinstance(key, tuple):  # negated condition
                            if key[1] in bound and bound[key[1]] == value:
                                return False
                        else:
                            if bound.get(key, value) != value:
                                return False
                            if (False, key) in bound and bound[(False, key)] == value:
                                return False
                    bound = {**bound, **match}
                continue
            # a type test or a field test, as TypeCheck, FeatureCheck and its check
            # function would make it
            if mode is _TYPE:
                if not (type(fact) == arg):
                    return False
                continue
            record = fact
            try:
                for p in path:
                    record = record[p]
            except (IndexError, KeyError, TypeError):
                return False
            if mode is _EQUAL:
                if not (arg == record):
                    return False
            elif mode is _BIND:
                if bound.get(arg, record) != record:
                    return False
                if (False, arg) in bound and bound[(False, arg)] == record:
                    return False
                if bound is context:
                    bound = dict(context)
                bound[arg] = record
        if bound is not context:
            token = _token(token.tag, token.data, bound)
        for child in children:
            child.callback(token)

    def conflict_set_activate(self, token):
        # the rule's conflict set: a token is told apart by its facts, as at a join
        facts = frozenset(token.data)
        activation = Activation(self.rule, facts, {k: v for k, v in token.context.items() if isinstance(k, str)})
        if token.tag is _VALID:
            if facts not in self.memory:
                self.memory.add(facts)
                if activation in self.removed:
                    self.removed.remove(activation)
                else:
                    self.added.add(activation)
        else:
            try:
                self.memory.remove(facts)
            except ValueError:          # (experta's; a set raises KeyError)
                pass
            else:
                if activation in self.added:
                    self.added.remove(activation)
                else:
                    self.removed.add(activation)

    _PATCHES[OneInputNode] = {"activate": lambda self, token: self._activate(token)}
    _PATCHES[TwoInputNode] = {"activate_left": lambda self, token: self._activate_left(token),
                              "activate_right": lambda self, token: self._activate_right(token)}
    _PATCHES[FeatureTesterNode] = {"_activate": feature_activate}
    _PATCHES[ConflictSetNode] = {"_activate": conflict_set_activate}


def _chain(node) -> tuple[tuple, list]:
    """The tests of ``node`` and of the feature tests below it that are each the only
    child of the one above (a pattern's fields, one node a field), and the children of
    the last: one activation runs them all, in order, as the nodes would one after
    another. The network is not changed once built, so this is worked out once.

    Each test is ``(mode, path, arg, test)``: the fact's type (``_TYPE``, ``arg`` the
    type), a field equal to a constant (``_EQUAL``, ``arg`` the constant), a field bound
    to a variable (``_BIND``, ``arg`` its name), a field that is only there
    (``_PRESENT``), each on the field's ``path``, as experta's ``L`` and ``W`` checks do
    it; any other test is called (``_CALL``)."""
    chain = node.__dict__.get("_chain")
    if chain is None:
        tests, last = [_compiled(node.matcher)], node
        while len(last.children) == 1 and type(last.children[0].node) is FeatureTesterNode:
            last = last.children[0].node
            tests.append(_compiled(last.matcher))
        chain = node.__dict__["_chain"] = (tuple(tests), last.children)
    return chain


_CALL, _TYPE, _EQUAL, _BIND, _PRESENT = "call", "type", "equal", "bind", "present"


def _compiled(test) -> tuple:
    """A test as ``_chain`` runs it (see there)."""
    if type(test) is TypeCheck:
        return _TYPE, (), test.fact_type, test
    if type(test) is not FeatureCheck:
        return _CALL, (), None, test
    what, how = test.what, test.expected
    path = _path(what) if isinstance(what, str) else (what,)
    kind, bind = test.check.__name__, getattr(how, "__bind__", None)
    if kind == "equal_literal" and type(how) is L and bind is None:
        return _EQUAL, path, how.value, test
    if kind == "wildcard_match" and type(how) is W:
        return (_PRESENT, path, None, test) if bind is None else (_BIND, path, bind, test)
    return _CALL, (), None, test


def _path(what: str) -> tuple:
    """The keys a field test's ``what`` reads, in turn (experta's ``a__0__b`` is
    ``fact["a"][0]["b"]``; a name of experta's own ``__x__`` form is the fact itself)."""
    if what.startswith("__") or what.endswith("__"):
        return ()
    return tuple(int(p) if p.isnumeric() else p for p in what.split("__"))


def _feature_check() -> None:
    """A field test without experta's per-call work: the field's path split once, and
    no log line (experta's ``watchers.MATCH``) for each test."""
    paths: dict = {}

    def call(self, data, is_fact=True):
        record = data
        if is_fact:
            what = self.what
            if isinstance(what, str):
                path = paths.get(what)
                if path is None:
                    path = paths[what] = _path(what)
                try:
                    for p in path:
                        record = record[p]
                except (IndexError, KeyError, TypeError):
                    return False
            else:
                try:
                    record = data[what]
                except (IndexError, KeyError, TypeError):
                    return False
        return self.check(record, self.expected)

    _PATCHES[FeatureCheck] = {"__call__": call}


def _lean_facts() -> None:
    """A fact's plain values (strings, numbers, None, tuples) stored as they are, and a
    field whose schema is a type checked with ``isinstance``: what experta's ``freeze``
    (a single dispatch on every value) and the ``schema`` library's validation of each
    field do with them, without their per-call work; and a fact's plain values given
    back as they are (``as_dict``: experta's ``unfreeze``, a single dispatch, returns
    them unchanged) and its identity in the fact list (the set of its class and its
    fields but experta's own ``__name__`` keys) worked out without a call a key. Any
    other value or schema goes to experta's own code."""
    plain = frozenset((str, int, float, bool, type(None), tuple))

    def special(key) -> bool:        # Fact.is_special
        return isinstance(key, str) and key.startswith("__") and key.endswith("__")

    def as_dict(self):
        return {k: v if type(v) in plain else unfreeze(v) for k, v in self.items() if not special(k)}

    def fact_id(fact):
        return frozenset([fact.__class__] + [(k, v) for k, v in fact.items() if not special(k)])

    def setitem(self, key, value):
        if self.get("__factid__") is not None:
            raise RuntimeError("A fact can't be modified after declaration.")
        dict.__setitem__(self, key, value if type(value) in plain else freeze(value))

    original = _ORIGINAL[Field]["validate"]

    def validate(self, data):
        kind = self.validator._schema
        if type(data) in plain and type(kind) is type:
            if not isinstance(data, kind):
                raise TypeError(f"{data!r} should be instance of {kind.__name__!r}")
            return
        original(self, data)

    _PATCHES[Fact] = {"__setitem__": setitem, "as_dict": as_dict}
    _PATCHES[FactList] = {"_get_fact_id": staticmethod(fact_id)}
    _PATCHES[Field] = {"validate": validate}


def _hashed_activations() -> None:
    """An activation's hash worked out once: experta hashes the rule, the facts and the
    bound values (a state's tuple of the parts placed among them) each time the
    activation is looked up in a rule's added and removed sets and in the agenda. An
    activation is never changed once made."""
    original = _ORIGINAL[Activation]["__hash__"]

    def hash_(self):
        known = self.__dict__.get("_hash")
        if known is None:
            known = self.__dict__["_hash"] = original(self)
        return known

    _PATCHES[Activation] = {"__hash__": hash_}


def _quiet_rules_skipped() -> None:
    """The matcher's changes gathered from the rules whose conflict sets changed: experta
    asks every rule's node, each time a fact is declared or the agenda looked at, and
    most have nothing (a rule's node hands over its added and removed activations and
    starts new empty sets; one with both empty is passed over, in the same order)."""
    def changes(self, adding=None, deleting=None):
        if deleting is not None:
            for deleted in deleting:
                self.root_node.remove(deleted)
        if adding is not None:
            for added in adding:
                self.root_node.add(added)
        added, removed = [], []
        for csn in self._get_conflict_set_nodes():
            if csn.added or csn.removed:
                c_added, c_removed = csn.get_activations()
                added.extend(c_added)
                removed.extend(c_removed)
        return added, removed

    _PATCHES[ReteMatcher] = {"changes": changes}


def use_fast_matcher(on: bool = True) -> None:
    """Patch experta's Rete nodes (the default), or restore experta's own methods (the
    tests compare the two). Engines built afterwards use the choice."""
    for cls, methods in _PATCHES.items():
        for name, fn in methods.items():
            setattr(cls, name, fn if on else _ORIGINAL[cls][name])


_route_by_type()
_hashed_joins()
_hashed_negations()
_lean_tokens()
_feature_check()
_lean_facts()
_hashed_activations()
_quiet_rules_skipped()
use_fast_matcher()

__all__ = [
    "experta", "AS", "EXISTS", "FORALL", "L", "MATCH", "NOT", "OR", "AND", "P", "TEST", "W",
    "DefFacts", "Fact", "Field", "KnowledgeEngine", "Rule",
]
