"""Operator choice: place, insert, multi-insert, onsert, multi-onsert, weld (paper §IV)."""

from archimedes.expert import RuleSet
from archimedes.experta_compat import AS, MATCH, NOT, TEST, Rule
from archimedes.knowledge_base.facts import (Chosen, Entry, Fit, Infeasible, Operator, Part,
                                             Placed, State, Supported, WeldSeam)

SINGLE = {"insert": "insert", "onsert": "onsert", "multi-insert": "insert", "multi-onsert": "onsert"}


class Operators(RuleSet):
    @Rule(State(step=MATCH.s, kind="weld", new=MATCH.item),
          WeldSeam(weld=MATCH.w, parts=MATCH.parts, points=MATCH.points),
          TEST(lambda item, w: item == f"weld:{w}"), salience=5)
    def operators_weld(self, s, w, parts, points):
        """A weld item is done by the weld operator on its seam's spots."""
        self.record(Operator(first_step=s, last_step=s, kind="weld", parts=parts, weld=w,
                             surfaces=points))
        self.declare(Chosen(step=s))

    @Rule(State(step=MATCH.s, kind="part", new=MATCH.p),
          Fit(step=MATCH.s, part=MATCH.p, role="peg", vertical=True, others=MATCH.base),
          Entry(step=MATCH.s, part=MATCH.p, direction=MATCH.d, from_above=True),
          Part(name=MATCH.p, signature=MATCH.g),
          NOT(Chosen(step=MATCH.s)), salience=4)
    def operators_insert(self, s, p, base, d, g):
        """A part that goes as a peg into holes of placed parts, along their axis, is
        inserted (peg in hole)."""
        self.record(Operator(first_step=s, last_step=s, kind="insert", parts=(p,), base=base,
                             direction=d, signature=g))
        self.declare(Chosen(step=s))

    @Rule(State(step=MATCH.s, kind="part", new=MATCH.p),
          Fit(step=MATCH.s, part=MATCH.p, role="hole", vertical=True, others=MATCH.base),
          Entry(step=MATCH.s, part=MATCH.p, direction=MATCH.d, from_above=True),
          Part(name=MATCH.p, signature=MATCH.g),
          NOT(Chosen(step=MATCH.s)), salience=3)
    def operators_onsert(self, s, p, base, d, g):
        """A part whose hole goes onto a placed peg (a washer onto a bolt) is onserted:
        the reverse of a peg-in-hole insertion."""
        self.record(Operator(first_step=s, last_step=s, kind="onsert", parts=(p,), base=base,
                             direction=d, signature=g))
        self.declare(Chosen(step=s))

    @Rule(State(step=MATCH.s, kind="part", new=MATCH.p),
          Entry(step=MATCH.s, part=MATCH.p, direction=MATCH.d, from_above=True),
          Supported(step=MATCH.s, part=MATCH.p, on=MATCH.on),
          Part(name=MATCH.p, signature=MATCH.g),
          NOT(Chosen(step=MATCH.s)), salience=1)
    def operators_place(self, s, p, d, g, on):
        """A part with no fit along its approach is placed: set down from above onto the
        parts (or the table) it rests on."""
        self.record(Operator(first_step=s, last_step=s, kind="place", parts=(p,),
                             base=tuple(x for x in on if x != "table"), direction=d, signature=g))
        self.declare(Chosen(step=s))

    @Rule(State(step=MATCH.s, kind="part", new=MATCH.p),
          NOT(Entry(step=MATCH.s, part=MATCH.p, from_above=True)), salience=20)
    def operators_no_entry(self, s, p):
        """A part can only be brought in from above (within the workcell's approach cone of
        straight down: a SCARA's is 0): when every such approach is blocked by the parts
        already placed, or it has none, the step cannot be done in this orientation."""
        self.record(Infeasible(step=s, kind="no_entry", part=p, reason=(
            f"{p} cannot come in from above: the parts already placed block every such approach, "
            "or it goes in along no direction the robot can move it")))

    @Rule(AS.first << Operator(last_step=MATCH.l, kind=MATCH.k1, signature=MATCH.g,
                               direction=MATCH.d, parts=MATCH.ps1, base=MATCH.b1),
          Placed(step=MATCH.s2, after=MATCH.l),
          AS.second << Operator(first_step=MATCH.s2, last_step=MATCH.l2, kind=MATCH.k2,
                                signature=MATCH.g, direction=MATCH.d, parts=MATCH.ps2, base=MATCH.b2),
          TEST(lambda k1, k2: k1 in SINGLE and k2 in ("insert", "onsert") and SINGLE[k1] == k2),
          TEST(lambda g: bool(g)), salience=-10)
    def operators_group_multi(self, first, second, k2, ps1, ps2, b1, b2, l2):
        """Identical parts inserted (or onserted) one after the other along the same
        direction are grouped into one multi-insert (multi-onsert) made at once."""
        self.modify(first, kind=f"multi-{k2}", parts=ps1 + ps2, last_step=l2,
                    base=tuple(sorted(set(b1) | set(b2))))
        self.retract(second)
        if self._current is not None:
            self._current.effects.append(f"multi-{k2} of {', '.join(ps1 + ps2)}")
