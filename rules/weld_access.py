"""Weld access: the laser spot beam must see the weld (paper §IV)."""

from archimedes.expert import RuleSet
from archimedes.experta_compat import MATCH, Rule
from archimedes.knowledge_base.facts import Infeasible, WeldVisibility


class WeldAccess(RuleSet):
    @Rule(WeldVisibility(step=MATCH.s, weld=MATCH.w, visible=False, blockers=MATCH.b), salience=20)
    def weld_access_blocked(self, s, w, b):
        """Every spot of a weld must be visible to the laser from some direction inside
        the welder's approach cone (``welder.cone_half_angle_deg``) that the arm can
        hold (``welder.max_tilt_deg`` from vertical), past the partial assembly and the
        fixtures."""
        what = ", ".join(b) if b else "the partial assembly"
        self.record(Infeasible(step=s, kind="weld_access", part=f"weld:{w}", reason=(
            f"the laser cannot reach every spot of weld {w}: {what} in the way")))
