"""The naive baseline the benchmark measures side by side with the real pipeline.

Blocking is decided for every ordered pair and direction by the modeler's exact test,
with no broad phase, no silhouettes and no reuse of the symmetric answer; planning
generates whole candidate sequences and judges each from its first step (a restart for
every failure), instead of backtracking over shared prefixes.
"""

from __future__ import annotations

from ..relations.blocking import BlockingOracle, _key


class NaiveBlockingOracle(BlockingOracle):
    """All pairs, each by the exact translational test."""

    def candidates(self, a: str, d: tuple) -> list[str]:
        _, ext, _ = self._frame(d)
        others = [j for j in range(len(self.names)) if self.names[j] != a]
        return [self.names[j] for j in sorted(others, key=lambda j: (ext[j, 0], j))]   # nearest first

    def blocked(self, a: str, b: str, d) -> bool:
        self.exact_tests += 1
        return self.modeler.collides_along(a, b, _key(d))


def naive_plan(asm, rel, modeler, params, first_limit: int = 5000):
    """Generate and test: every candidate sequence is judged from its first step, the
    cheapest feasible one kept, with the planner's step budget (``budget_nodes`` steps
    after the first plan, ``first_limit`` to find one). Returns ``(sequence or None,
    steps judged)``."""
    from ..expert.evaluate import Evaluator
    from ..expert.sequences import item_order
    from ..planner.cost import estimate_ops, plan_cost
    from ..relations.analysis import linear_extensions

    ev = Evaluator(asm, rel, modeler, params)
    budget = int(params["planner"]["budget_nodes"])
    best, best_cost, steps, first_at = None, None, 0, None
    for seq in linear_extensions(item_order(asm, rel)):
        evaluation = ev.evaluate(seq, "+z")
        steps += len(evaluation.steps)
        if evaluation.feasible:
            cost = plan_cost(asm, estimate_ops(asm, evaluation.operators), "+z", (), params)["total"]
            if best_cost is None or cost < best_cost:
                best, best_cost = seq, cost
            first_at = steps if first_at is None else first_at
        if (first_at is None and steps >= first_limit) or (first_at is not None and steps - first_at >= budget):
            break
    return best, steps
