"""Toppling: parts and free-standing columns that would fall over (paper §IV)."""

from archimedes.expert import RuleSet
from archimedes.experta_compat import MATCH, TEST, Rule
from archimedes.knowledge_base.facts import Column, Infeasible, Param, Supported


class Toppling(RuleSet):
    @Rule(Param(section="toppling", key="method", value="ratio"),
          Param(section="toppling", key="ratio_threshold", value=MATCH.limit),
          Column(step=MATCH.s, top=MATCH.p, parts=MATCH.parts, height=MATCH.h, diameter=MATCH.d,
                 on_table=MATCH.ground),
          TEST(lambda h, d, limit, ground: (d <= 0 and ground) or (d > 0 and h / d > limit)), salience=20)
    def toppling_ratio(self, s, p, parts, h, d, limit, ground):
        """A free-standing column topples when its height exceeds ``toppling.ratio_threshold``
        times the diameter of its footprint: the paper's height-to-diameter rule, "crude
        but effective" for the stronglink's disks and pins (§IV). A column that stands on
        the table on a point or a line (a round end, an edge) has no footprint at all; one
        that lies in other parts on a line (a shaft in its bores) is theirs to hold."""
        if d <= 0:
            why = f"{' on '.join(parts)} would stand free, {h:.3g} mm high on a point or a line (no footprint area)"
        else:
            why = (f"{' on '.join(parts)} would stand free, {h:.3g} mm high on a {d:.3g} mm footprint: "
                   f"height/diameter {h / d:.2f} exceeds {limit}")
        self.record(Infeasible(step=s, kind="toppling", part=p, reason=why))

    @Rule(Param(section="toppling", key="method", value="com"),
          Param(section="toppling", key="min_tip_angle_deg", value=MATCH.limit),
          Column(step=MATCH.s, top=MATCH.p, parts=MATCH.parts, tip_angle_deg=MATCH.tip, margin=MATCH.m),
          TEST(lambda tip, limit: tip < limit), salience=20)
    def toppling_center_of_mass(self, s, p, parts, tip, m, limit):
        """A free-standing column topples when tilting it by less than
        ``toppling.min_tip_angle_deg`` carries its centre of mass outside its support footprint
        (static stability, the measurement the paper names as the exact alternative)."""
        self.record(Infeasible(step=s, kind="toppling", part=p, reason=(
            f"{' on '.join(parts)}: the centre of mass is {m:.3g} mm inside the footprint, "
            f"so a tilt of {tip:.1f} deg topples it (at least {limit} deg is required)")))

    @Rule(Supported(step=MATCH.s, part=MATCH.p, on=()), salience=20)
    def toppling_unsupported(self, s, p):
        """A part that nothing holds from below (no part under it, not on the table)
        falls as soon as it is released."""
        self.record(Infeasible(step=s, kind="unsupported", part=p, reason=(
            f"{p} rests on nothing: nothing is under it and it is above the table")))
