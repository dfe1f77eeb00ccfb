"""experta 1.9.4 imports on this Python and fires rules (archimedes.experta_compat)."""

import sys
from importlib import metadata

from archimedes.experta_compat import MATCH, TEST, Fact, Field, KnowledgeEngine, Rule


class PartFact(Fact):
    name = Field(str, mandatory=True)
    height = Field(float, mandatory=True)
    diameter = Field(float, mandatory=True)


class Toppling(KnowledgeEngine):
    def __init__(self):
        super().__init__()
        self.tall = []

    @Rule(PartFact(name=MATCH.name, height=MATCH.h, diameter=MATCH.d), TEST(lambda h, d: h / d > 1.5))
    def tall_part(self, name, h, d):
        self.tall.append(name)


def test_experta_fires_a_rule_on_this_python():
    engine = Toppling()
    engine.reset()
    engine.declare(PartFact(name="pin", height=4.4, diameter=1.5))
    engine.declare(PartFact(name="disk", height=1.2, diameter=30.0))
    engine.run()
    assert engine.tall == ["pin"]
    # with the frozendict that experta pins, which cannot import on Python >= 3.10 unpatched
    assert metadata.version("frozendict") == "1.2" and sys.version_info >= (3, 10)


def test_plain_import_works_after_the_compat_module():
    import experta

    assert hasattr(experta, "KnowledgeEngine")


# --- the fast matcher matches exactly what experta's own does ------------------------------

from hypothesis import given, settings, strategies as st  # noqa: E402

from archimedes.experta_compat import AS, NOT, W, use_fast_matcher  # noqa: E402


class Item(Fact):
    pass


class Link(Fact):
    pass


class Flag(Fact):
    pass


class Joins(KnowledgeEngine):
    """Joins on one and two shared variables, a fact capture, a negation, a negated
    binding and a TEST: the shapes the bundled rules use; tests of a constant, a binding
    and a field that is only there, on facts that have the field and facts that lack it."""

    @Rule(Item(k=MATCH.k, v=MATCH.v), Link(a=MATCH.k, b=MATCH.b), Item(k=MATCH.b, v=MATCH.v))
    def same_value_across(self, k, b, v):
        pass

    @Rule(AS.f << Item(k=MATCH.k), NOT(Flag(k=MATCH.k)))
    def unflagged(self, f, k):
        pass

    @Rule(Flag(k=MATCH.k, w=MATCH.w), Item(k=MATCH.k, v=~MATCH.w))
    def flag_differs(self, k, w):
        pass

    @Rule(Link(a=MATCH.a, b=MATCH.b), Link(a=MATCH.b, b=MATCH.c), TEST(lambda a, c: a != c))
    def two_hops(self, a, b, c):
        pass

    @Rule(Item(k=MATCH.k, v=W()), Flag(w=MATCH.k))
    def flag_names_an_item(self, k):
        pass

    @Rule(Link(a=~MATCH.z, b=MATCH.z))
    def negated_then_bound(self, z):
        """One pattern's negated binding and the binding itself (the negation read
        first: a field bound to a value its own pattern rules out)."""

    @Rule(Item(k=2, v=MATCH.v, w=MATCH.v), Link(a=MATCH.v, b=~MATCH.v))
    def constant_then_bindings(self, v):
        """A chain of one pattern's field tests: a constant, a binding, the same binding
        again (issue 21: one activation runs a chain)."""


def _activations(ops, fast: bool) -> list:
    use_fast_matcher(fast)
    try:
        engine = Joins()
        engine.reset()
        out = []
        for op, kind, x, y in ops:
            if op == "retract":
                ids = sorted(engine.facts.keys())[1:]
                if ids:
                    engine.retract(ids[x % len(ids)])
            else:
                # (an item without its v now and then: a field a pattern tests is missing)
                fact = {"item": lambda: Item(k=x, v=y, w=(x * y) % 5) if (x + 2 * y) % 3 else Item(k=x, w=x),
                        "link": lambda: Link(a=x, b=y),
                        "flag": lambda: Flag(k=x, w=y)}[kind]()
                engine.declare(fact)
            added, removed = engine.get_activations()
            engine.strategy.update_agenda(engine.agenda, added, removed)
            out.append(sorted((a.rule._wrapped.__name__, tuple(sorted(f["__factid__"] for f in a.facts)))
                              for a in engine.agenda.activations))
        return out
    finally:
        use_fast_matcher(True)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["declare", "declare", "retract"]),
                          st.sampled_from(["item", "link", "flag"]),
                          st.integers(0, 4), st.integers(0, 4)), max_size=30))
def test_the_fast_matcher_agrees_with_experta(ops):
    assert _activations(ops, fast=True) == _activations(ops, fast=False)


def test_the_fast_matcher_is_what_engines_use():
    from experta.matchers.rete.nodes import OrdinaryMatchNode

    from archimedes import experta_compat

    assert OrdinaryMatchNode._activate_left is experta_compat._PATCHES[OrdinaryMatchNode]["_activate_left"]
    ops = [("declare", "item", 1, 2), ("declare", "link", 1, 3), ("declare", "item", 3, 2)]
    assert ("same_value_across", (1, 2, 3)) in _activations(ops, fast=True)[-1]


# --- the lean facts store and check what experta's own do ----------------------------------

_VALUES = st.one_of(st.integers(), st.floats(allow_nan=False), st.booleans(), st.none(), st.text(max_size=3),
                    st.tuples(st.integers(), st.text(max_size=2)), st.lists(st.integers(), max_size=3),
                    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2))


def _made(values: dict, fast: bool):
    from experta.factlist import FactList

    from archimedes.knowledge_base.facts import Column, Fit, Supported

    use_fast_matcher(fast)
    try:
        out = []
        for cls in (Supported, Fit, Column, PartFact, Item):
            fact = cls(**values)
            try:
                fact.validate()
                verdict = "valid"
            except ValueError as exc:
                verdict = str(exc)
            given = fact.as_dict()
            out.append((cls.__name__, sorted((k, type(v).__name__, repr(v)) for k, v in fact.items()), verdict,
                        sorted((k, type(v).__name__, repr(v)) for k, v in given.items()),
                        sorted(map(repr, FactList._get_fact_id(fact)))))
        return out
    finally:
        use_fast_matcher(True)


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(st.sampled_from(["step", "__tag__", "part", "on", "held", "others", "role", "height", "name",
                                        "diameter", "top", "parts"]), _VALUES, max_size=6))
def test_the_lean_facts_agree_with_experta(values):
    assert _made(values, fast=True) == _made(values, fast=False)
