"""Weld alignment: disks welded with critical hole alignment (paper §IV)."""

from archimedes.expert import RuleSet
from archimedes.experta_compat import MATCH, NOT, TEST, Rule
from archimedes.knowledge_base.facts import AlignedHoles, Infeasible, State, Welded


class WeldAlignment(RuleSet):
    @Rule(State(step=MATCH.s, kind="weld", new=MATCH.item, placed=MATCH.placed),
          AlignedHoles(weld=MATCH.w, parts=MATCH.disks, pins=MATCH.pins),
          TEST(lambda item, w: item == f"weld:{w}"),
          TEST(lambda pins, placed: any(p not in placed for p in pins)), salience=20)
    def weld_alignment_pins_before_weld(self, s, item, w, disks, pins, placed):
        """A weld made before the pins pass through all the aligned holes does not assure
        the alignment: the pins must be in first (the paper's pattern-wheel disks)."""
        missing = [p for p in pins if p not in placed]
        self.record(Infeasible(step=s, kind="weld_before_pins", part=item, reason=(
            f"welding {' and '.join(disks)} before {', '.join(missing)} "
            "pass through their aligned holes would not hold the alignment")))

    @Rule(State(step=MATCH.s, kind="part", new=MATCH.p, placed=MATCH.placed),
          AlignedHoles(weld=MATCH.w, parts=MATCH.disks, pins=MATCH.pins),
          NOT(Welded(weld=MATCH.w)),
          TEST(lambda disks, placed: all(d in placed for d in disks)),
          TEST(lambda pins, placed: any(p not in placed for p in pins)),
          TEST(lambda p, pins: p not in pins), salience=20)
    def weld_alignment_shift(self, s, p, w, disks, pins, placed):
        """Aligned disks can shift on each other until pins pass through all their
        aligned holes or the weld is made; nothing else may be added meanwhile."""
        missing = [q for q in pins if q not in placed]
        self.record(Infeasible(step=s, kind="shift", part=p, reason=(
            f"{' and '.join(disks)} can still shift: {', '.join(missing)} must pass through "
            f"their aligned holes (or the disks be welded) before {p} is added")))
