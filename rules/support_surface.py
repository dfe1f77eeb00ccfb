"""Support surface: nothing may pass through the table (paper §IV)."""

from archimedes.expert import RuleSet
from archimedes.experta_compat import MATCH, Rule
from archimedes.knowledge_base.facts import BelowSupport, Infeasible


class SupportSurface(RuleSet):
    @Rule(BelowSupport(step=MATCH.s, part=MATCH.p, depth=MATCH.d), salience=20)
    def support_surface_below_base(self, s, p, d):
        """A part cannot be placed through the support surface: its bottom may not lie
        below the base of the part that rests on the table (the paper's pin that reaches
        below the disk it is inserted in)."""
        self.record(Infeasible(step=s, kind="support_surface", part=p, reason=(
            f"{p} would reach {d:.3g} mm below the table, under the base of the part that rests on it")))
