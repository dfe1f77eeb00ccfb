"""The planner's controller (paper §IV): candidates, reordering, backtracking, fixtures.

Candidates are built one item at a time in the precedence order, so every prefix is
geometrically feasible; each new step is judged by the rules. A step the rules reject
steers the search: their reorder suggestions raise (earliest) or lower (latest) the
priority of items, or ask for the inverted orientation. The search backtracks over the
tree of prefixes and remembers every state (orientation, fixtures, the part on the
table, the set of items placed) from which no plan exists, so no state is explored
twice. The ladder, cheapest first: upright; inverted, when a rule asked for it (the
reorder rules' ``invert``: disable them and no plan is ever inverted); then fixtures
designed for the infeasibilities met (nest plate, cradles); then a split into two
subassemblies. A rung without fixtures is given up ``escalate_nodes`` steps after its first
failure that a fixture would mend (the paper's controller designed the fixture at once):
proving that no fixture-free order exists can take time exponential in the number of
independent groups of parts.

Within a sequence the work may be turned between steps: when a step has no entry from
above, the rules' ``turn`` reorders name the axes that would bring one of its approaches
straight down; the turned work is judged again by the rules (``Evaluator.check_turn``)
before the step is, the turn is costed, and the orientation is part of the search state.
Fixtures belong to an orientation, and are designed for each one the search met.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..errors import ArchimedesError
from ..expert.evaluate import Evaluation, Evaluator
from ..expert.sequences import item_order
from .fixtures import FixtureDesign, design_cradle, design_nest


FIXTURE_ROUNDS = 3     # fixture designs tried, each from all the failures met before it
# the failures a fixture can mend: what the fixture designer designs for
MENDABLE = ("support_surface", "toppling", "unsupported", "side_push")


class PlanningError(ArchimedesError):
    """No plan exists under the rules; the message names the infeasibility."""

    exit_code = 3


@dataclass
class SearchOutcome:
    sequence: list[str] | None
    orientation: str
    fixtures: tuple[FixtureDesign, ...]
    evaluation: Evaluation | None
    first_sequence: list[str] | None = None
    first_cost: float | None = None
    best_cost: float | None = None
    nodes: int = 0
    first_nodes: int = 0
    exhaustive: bool = True
    solutions: int = 0
    seconds: float = 0.0
    failures: list[dict] = field(default_factory=list)
    inversions: list[str] = field(default_factory=list)     # why the rules asked to invert
    turns: list[tuple[int, str, str]] = field(default_factory=list)  # (step, orientation, why) of each turn


class Controller:
    """Searches the candidate sequences of one (sub)assembly."""

    def __init__(self, evaluator: Evaluator, signature: dict[str, str], cost_fn, budget_nodes: int = 400,
                 budget_seconds: float | None = None, turning: bool = True, escalate_nodes: int | None = None):
        self.ev = evaluator
        self.asm = evaluator.asm
        self.rel = evaluator.rel
        self.signature = signature
        self.cost_fn = cost_fn
        self.budget_nodes = budget_nodes
        self.budget_seconds = budget_seconds
        self.escalate_nodes = escalate_nodes    # see ``search``
        self.turning = turning          # the cell can turn a partial assembly (its flipper)
        self._checks = 0                # numbers each rejected check, over every search
        self.items = list(self.asm.names) + [f"weld:{w.name}" for w in self.asm.welds]

    # --- the orders per orientation ---------------------------------------------------
    def order_for(self, orientation: str) -> nx.DiGraph:
        """Precedence over items: the relations' order upright, reversed upside down,
        none otherwise (each step's approach is still checked exactly)."""
        base = item_order(self.asm, self.rel)
        if orientation == "+z":
            return base
        g = nx.DiGraph()
        g.add_nodes_from(base.nodes)
        if orientation == "-z":
            g.add_edges_from((v, u) for u, v in self.rel.precedence.edges)
        for w in self.asm.welds:
            for p in w.parts:
                g.add_edge(p, f"weld:{w.name}")
        return g

    def _priority(self, orientation: str) -> dict[str, float]:
        upright = list(reversed(self.rel.removal_order)) or list(self.asm.names)
        seq = upright if orientation == "+z" else list(reversed(upright))
        rank = {p: float(i) for i, p in enumerate(seq)}
        for p in self.asm.names:
            rank.setdefault(p, float(len(rank)))
        for w in self.asm.welds:        # a weld as soon as its parts are in
            rank[f"weld:{w.name}"] = max(rank[p] for p in w.parts) + 0.5
        return rank

    def _interchangeable(self, item: str, alike: tuple):
        """What ``item`` shares with the items that can stand for it in a search state:
        identical parts (``alike``: the signature and the items before and after it in
        the order) turned the same way in the design (a pin from above and one from the
        side are not interchangeable); a weld is its own."""
        if item not in self.signature:
            return item
        return alike, self.asm.parts[item].turn

    @staticmethod
    def _standing_on(fixtures, orientation: str, turns) -> tuple:
        """The fixtures of the orientations a plan stands in: its own and those it turns
        the work to (the others were designed for turns it did not make)."""
        from ..expert.evaluate import ORIENTATIONS

        used = [ORIENTATIONS[o] for o in {orientation, *(t[1] for t in turns)}]
        return tuple(f for f in fixtures if any(np.allclose(f.up, up) for up in used))

    @staticmethod
    def _turns(step, now: str) -> list[tuple[str, str]]:
        """The orientations the rules asked to turn the work to before ``step`` (their
        ``turn`` reorders, each an axis that comes up), with why; not the present one."""
        from ..expert.evaluate import ORIENTATIONS

        out = {}
        for r in step.reorders:
            if r["kind"] != "turn":
                continue
            for name, up in ORIENTATIONS.items():
                if name != now and np.dot(up, r["up"]) > 1.0 - 1e-9:
                    out.setdefault(name, r["cause"])
        return sorted(out.items())

    # --- search -----------------------------------------------------------------------
    def search(self, orientation: str, fixtures=(), optimise: bool = True) -> SearchOutcome:
        self.ev.retire()                # the engines of the searches before are used again
        ev = self.ev.with_fixtures(fixtures)
        order = self.order_for(orientation)
        rank = self._priority(orientation)
        hint: dict[str, float] = {}
        failed: set = set()
        out = SearchOutcome(None, orientation, tuple(fixtures), None)
        start = time.monotonic()
        sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(self.items) + 1000))

        class Budget(Exception):
            pass

        first_limit = max(5000, 20 * self.budget_nodes)
        mendable_at: list[int] = []      # the step at which a failure a fixture mends was met

        def over_budget() -> bool:
            """The budget bounds the search for a better plan; finding a first one may
            take up to ``first_limit`` steps (and then the search says it gave up).
            Without fixtures, once a step has failed for a reason a fixture mends, the
            search gets ``escalate_nodes`` more steps to find a way round it before the
            ladder designs the fixture (the paper's controller designed it at once):
            proving that no fixture-free order exists can take steps exponential in the
            number of independent groups of parts."""
            if out.sequence is None:
                if not fixtures and self.escalate_nodes is not None and mendable_at \
                        and out.nodes - mendable_at[0] >= self.escalate_nodes:
                    return True
                return out.nodes >= first_limit
            if out.nodes - out.first_nodes >= self.budget_nodes:
                return True
            return self.budget_seconds is not None and time.monotonic() - start > self.budget_seconds

        before = {x: frozenset(order.predecessors(x)) for x in self.items}
        successors = {x: frozenset(order.successors(x)) for x in self.items}
        # interchangeable items (identical parts turned alike, with the same place in the
        # order) stand for one another: trying one of them as the next step stands for
        # trying all, and a state names the items placed up to them, so that the search
        # does not explore a state again as a permutation of their names. Each item has
        # its class (a number), and the state holds (class, n) for the n-th of a class.
        classes: dict = {}
        class_of = {x: classes.setdefault(self._interchangeable(x, (self.signature.get(x), before[x], successors[x])),
                                          len(classes)) for x in self.items}
        in_state: dict[int, int] = {}       # how many of each class the path has placed
        items = frozenset(self.items)

        # the items whose predecessors are all placed and that are not, kept as the path
        # grows and shrinks (each item placed frees the successors it was the last
        # predecessor of), rather than every item gone over at each step
        waiting = {x: len(before[x]) for x in self.items}
        frontier = {x for x in self.items if not before[x]}

        def candidates():
            ready = sorted(frontier, key=lambda x: (rank[x] + hint.get(x, 0.0), x))
            seen, out_ = set(), []
            for x in ready:
                if class_of[x] not in seen:
                    seen.add(class_of[x])
                    out_.append(x)
            return out_

        ops: list[dict] = []        # the operator of each accepted step of the prefix
        taken: list = []            # the rules' judgement of each accepted step (its layer)
        best_steps: list = []       # those of the best plan, when it was not turned
        least = getattr(self.cost_fn, "least", None)     # a lower bound on a prefix's completions
        pruned = [0]                # prefixes cut because no completion could cost less
        bounded: dict[tuple, float] = {}    # a state searched from, at the least bound
        judged_turns: dict[tuple, object] = {}     # (prefix, orientation) -> the rules' verdict

        concluded: list = []        # each accepted step's conclusions (its layer), as taken's

        def layers():
            return concluded

        def check_turn(prefix, to):
            """The rules' verdict on turning ``prefix`` to ``to``: the same for every
            candidate that asks for it after that prefix, so judged once."""
            key = (tuple(prefix), to)
            if key not in judged_turns:
                judged_turns[key] = ev.check_turn(prefix, to, layers())
            return judged_turns[key]

        turns: list[tuple[int, str, str]] = []     # (step, orientation, why) of each turn made

        def note(result, now: str, steer: bool = True) -> None:
            """Keep a rejected step's failures (with the orientation they were met in, for
            fixture design) and apply its reorder suggestions to the priorities."""
            self._checks += 1
            out.failures.extend(dict(f, orientation=now, check=self._checks) for f in result.infeasible)
            if not mendable_at and any(f["kind"] in MENDABLE for f in result.infeasible):
                mendable_at.append(out.nodes)
            if not steer:
                return
            for r in result.reorders:
                if r["kind"] == "invert" and r["cause"] not in out.inversions:
                    out.inversions.append(r["cause"])
                elif r["kind"] == "earliest" and r["target"]:
                    hint[r["target"]] = hint.get(r["target"], 0.0) - 1000.0
                elif r["kind"] == "latest" and r["target"]:
                    hint[r["target"]] = hint.get(r["target"], 0.0) + 1000.0

        def extend(prefix, placed, state, x, result, now) -> bool:
            ops.append(dict(result.operator or {"kind": "place", "parts": (x,)}, orientation=now))
            taken.append(result)
            concluded.append(result.concluded)
            c = class_of[x]
            in_state[c] = n = in_state.get(c, 0) + 1
            frontier.discard(x)
            for y in successors[x]:
                waiting[y] -= 1
                if not waiting[y]:
                    frontier.add(y)
            found = dfs(prefix + [x], placed | {x}, state | {(c, n)}, now)
            for y in successors[x]:
                if not waiting[y]:
                    frontier.discard(y)
                waiting[y] += 1
            frontier.add(x)
            in_state[c] = n - 1
            concluded.pop()
            taken.pop()
            ops.pop()
            return found

        def dfs(prefix: list[str], placed: frozenset, state: frozenset, now: str) -> bool:
            if len(prefix) == len(self.items):
                cost = self.cost_fn(list(ops), orientation, self._standing_on(fixtures, orientation, turns))
                out.solutions += 1
                if out.first_sequence is None:
                    out.first_sequence, out.first_cost = list(prefix), cost
                    out.first_nodes = out.nodes
                if out.best_cost is None or cost < out.best_cost - 1e-9:
                    out.sequence, out.best_cost = list(prefix), cost
                    out.turns = list(turns)
                    best_steps[:] = [] if turns else taken
                return True
            key = (class_of[prefix[0]] if prefix else None, state, now)
            if key in failed:
                return False
            # branch and bound (the cost model's ``least``): a prefix that cannot end below
            # the best plan found is not extended (and not remembered as a dead end); nor
            # is one that reaches, at no lower bound, a state searched before (the same
            # parts in, the same last operator and turns: the same costs to come, so the
            # bounds differ by the costs so far): every way on from it was either tried,
            # and no completion here can cost less than those did, or cut
            bound, bounded_key = None, None
            if least is not None and prefix:
                bound = least(list(ops), items - placed, orientation,
                              self._standing_on(fixtures, orientation, turns), successors)
                # the costs to come depend on the last operator (the tool in hand, whether
                # the next one joins it in a multi-operator), and on whether a turn came
                # after it (then none does)
                last = next((op for op in reversed(ops) if op["kind"] != "reorient"), {})
                # (a multi-operator goes on as its single one does, and its parts count
                # by their kind, as the state's do)
                bounded_key = (key, ops[-1]["kind"] == "reorient", last.get("kind", "").removeprefix("multi-"),
                               tuple(sorted({class_of.get(p, -1) for p in last.get("parts", ())})),
                               last.get("direction"), last.get("orientation"), tuple(sorted({t[1] for t in turns})))
                if bound is not None and ((out.sequence is not None and bound >= out.best_cost - 1e-9)
                                          or bound >= bounded.get(bounded_key, np.inf) - 1e-9):
                    pruned[0] += 1
                    return False
            cut_before = pruned[0]
            found = False
            for x in candidates():
                if out.sequence is not None and not optimise:
                    raise Budget
                if over_budget():
                    out.exhaustive = False
                    raise Budget
                out.nodes += 1
                step = ev.check_step(prefix, x, now, layers())
                if step.feasible:
                    found = extend(prefix, placed, state, x, step, now) or found
                    continue
                note(step, now)
                # the rules may ask to turn the work first, so that x comes in from above
                for to, why in self._turns(step, now) if prefix and self.turning else ():
                    out.nodes += 1
                    # with only the base placed, and never turned, it is placed that way
                    # instead: no turn at all
                    first = len(prefix) == 1 and not turns
                    turned = ev.check_step([], prefix[0], to, []) if first else check_turn(prefix, to)
                    if not turned.feasible:
                        note(turned, to, steer=False)
                        continue
                    after = ev.check_step(prefix, x, to, [turned.concluded] if first else layers())
                    if not after.feasible:
                        note(after, to, steer=False)
                        continue
                    if first:
                        base_op, base_step = ops[0], taken[0]
                        ops[0] = dict(turned.operator or base_op, orientation=to)
                        taken[0], concluded[0] = turned, turned.concluded
                        turns.append((0, to, why))
                    else:
                        ops.append({"kind": "reorient", "parts": tuple(p for p in prefix if p in self.asm.parts),
                                    "orientation": to, "from": now})
                        turns.append((len(prefix), to, why))
                    found = extend(prefix, placed, state, x, after, to) or found
                    turns.pop()
                    if first:
                        ops[0], taken[0], concluded[0] = base_op, base_step, base_step.concluded
                    else:
                        ops.pop()
            if not found and pruned[0] == cut_before:
                failed.add(key)
            elif bound is not None:
                bounded[bounded_key] = min(bound, bounded.get(bounded_key, np.inf))
            return found

        try:
            dfs([], frozenset(), frozenset(), orientation)
        except Budget:
            pass
        out.seconds = time.monotonic() - start
        if out.sequence is not None and best_steps:
            # the search judged every step of the plan: those judgements are its evaluation
            out.evaluation = ev.conclude(out.sequence, orientation, best_steps)
        elif out.sequence is not None:
            ev.retire()             # the final evaluation takes a step-judging engine, reset
            out.evaluation = ev.evaluate(out.sequence, orientation, turns={k: o for k, o, _ in out.turns})
        return out

    def ladder(self, optimise: bool = True) -> SearchOutcome:
        """Upright; inverted, if the rules asked for it (a ``Reorder(kind="invert")``);
        then with fixtures for the infeasibilities met."""
        tried = [self.search("+z", (), optimise)]
        if tried[0].sequence is not None:
            return tried[0]
        if tried[0].inversions:
            tried.append(self.search("-z", (), optimise))
            tried[-1].inversions = tried[0].inversions
            if tried[-1].sequence is not None:
                return tried[-1]
        failures = [f for o in tried for f in o.failures]
        spent = sum(o.nodes for o in tried)
        for outcome in tried:
            orientation = outcome.orientation
            met, designed = list(outcome.failures), None
            # fixtures for what was met; a search with them may get further (past a turn)
            # and meet more, so design again, up to FIXTURE_ROUNDS times
            for _ in range(FIXTURE_ROUNDS):
                fixtures = self.design_fixtures(orientation, met)
                key = [(f.name, sorted(f.pockets.items()), f.holds, f.floors) for f in fixtures]
                if not fixtures or key == designed:
                    break
                designed = key
                fixed = self.search(orientation, fixtures, optimise)
                spent += fixed.nodes
                fixed.nodes = spent
                fixed.fixtures = self._standing_on(fixed.fixtures, orientation, fixed.turns)
                fixed.inversions = outcome.inversions if orientation == "-z" else []
                if fixed.sequence is not None:
                    return fixed
                failures += fixed.failures
                met += fixed.failures
        best = tried[0]
        best.failures = failures
        return best

    def design_fixtures(self, orientation: str, failures: list[dict]) -> tuple[FixtureDesign, ...]:
        """A nest plate for the parts that reach through the support surface, cradles for
        the parts that topple (paper §IV: fixtures for instability and support): for the
        search's ``orientation`` and for each one it turned the work to, from the
        failures met in each. The base part (the first one placed) stands on all of them;
        in a nest the work is turned onto, a part that nothing holds from below stands on
        its pocket's floor."""
        from ..expert.evaluate import ORIENTATIONS

        upright = list(reversed(self.rel.removal_order)) or self.asm.names
        base = upright[0] if orientation == "+z" else upright[-1]
        out = []
        met = sorted({f.get("orientation", orientation) for f in failures}, key=lambda o: (o != orientation, o))
        for o in met:
            here = [f for f in failures if f.get("orientation", orientation) == o]
            up = np.array(ORIENTATIONS[o])
            table = self.ev.state.low(base, up)
            suffix = "" if o == orientation else "_" + o.replace("+", "p").replace("-", "m")
            if any(f["kind"] == "support_surface" for f in here):
                # every part that reaches below the base gets a pocket (a geometric fact);
                # in an orientation the work is turned to, those met there: a pocket for a
                # part that comes in after the next turn could swallow the base
                # (and only from a check that a fixture could mend: not one where a part
                # could not come in, or one that nothing would hold up anyway)
                reach = {f["part"] for f in here if f["kind"] == "support_surface"}
                hopeless = {f.get("check") for f in here
                            if f["kind"] not in MENDABLE
                            or (f["kind"] == "unsupported" and f["part"] not in reach)}
                met_here = {f["part"] for f in here if f["kind"] == "support_surface"
                            and f.get("check") not in hopeless}
                protruding = {}
                for p in self.asm.names if o == orientation else sorted(met_here & set(self.asm.names)):
                    low = self.ev.state.low(p, up)
                    if low < table - 1e-6:
                        protruding[p] = table - low
                # the work turned onto this nest: a part nothing holds from below (a shaft
                # whose head was above) would drop onto its pocket's floor, so the pocket
                # is as deep as it reaches
                everything = set(self.asm.names)
                falling = set() if o == orientation else {
                    p for p in protruding if self.rel.removable(p, everything, tuple(float(-x) for x in up))}
                if protruding:
                    out.append(design_nest(self.asm, protruding, tuple(up), table, f"nest_plate{suffix}",
                                           floors=tuple(sorted(falling & set(protruding)))))
            # a part that topples, and the base a side insertion pushes, get a cradle
            toppling = {f["part"] for f in here if f["kind"] in ("toppling", "side_push") and f["part"] in self.asm.parts}
            toppling |= {p for p in self.asm.names for q in toppling if self.signature.get(p) == self.signature.get(q)}
            for p in sorted(toppling):
                cradle = design_cradle(self.asm, p, tuple(up), table, f"cradle_{p}{suffix}")
                if cradle is not None:
                    out.append(cradle)
        return tuple(out)
