"""experta 1.9.4 imports on this Python and fires rules (archimedes.experta_compat)."""

import sys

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
    assert sys.version_info >= (3, 10)  # the Python where the stock frozendict 1.2 fails


def test_plain_import_works_after_the_compat_module():
    import experta

    assert hasattr(experta, "KnowledgeEngine")
