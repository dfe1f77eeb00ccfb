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
subassemblies.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import networkx as nx

from ..errors import ArchimedesError
from ..expert.evaluate import Evaluation, Evaluator
from ..expert.sequences import item_order
from .fixtures import FixtureDesign, design_cradle, design_nest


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


class Controller:
    """Searches the candidate sequences of one (sub)assembly."""

    def __init__(self, evaluator: Evaluator, signature: dict[str, str], cost_fn, budget_nodes: int = 400,
                 budget_seconds: float | None = None):
        self.ev = evaluator
        self.asm = evaluator.asm
        self.rel = evaluator.rel
        self.signature = signature
        self.cost_fn = cost_fn
        self.budget_nodes = budget_nodes
        self.budget_seconds = budget_seconds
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

    # --- search -----------------------------------------------------------------------
    def search(self, orientation: str, fixtures=(), optimise: bool = True) -> SearchOutcome:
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

        def over_budget() -> bool:
            """The budget bounds the search for a better plan; finding a first one may
            take up to ``first_limit`` steps (and then the search says it gave up)."""
            if out.sequence is None:
                return out.nodes >= first_limit
            if out.nodes - out.first_nodes >= self.budget_nodes:
                return True
            return self.budget_seconds is not None and time.monotonic() - start > self.budget_seconds

        def candidates(prefix, placed):
            ready = [x for x in self.items if x not in placed and all(p in placed for p in order.predecessors(x))]
            ready.sort(key=lambda x: (rank[x] + hint.get(x, 0.0), x))
            # identical parts with the same place in the order are interchangeable:
            # trying one of them stands for trying all
            seen, out_ = set(), []
            for x in ready:
                key = (self.signature.get(x, x), frozenset(order.predecessors(x)), frozenset(order.successors(x)))
                if x in self.signature and key in seen:
                    continue
                seen.add(key)
                out_.append(x)
            return out_

        ops: list[dict] = []        # the operator of each accepted step of the prefix

        def dfs(prefix: list[str], placed: frozenset) -> bool:
            if len(prefix) == len(self.items):
                cost = self.cost_fn(list(ops), orientation, fixtures)
                out.solutions += 1
                if out.first_sequence is None:
                    out.first_sequence, out.first_cost = list(prefix), cost
                    out.first_nodes = out.nodes
                if out.best_cost is None or cost < out.best_cost - 1e-9:
                    out.sequence, out.best_cost = list(prefix), cost
                return True
            key = (prefix[0] if prefix else None, placed)
            if key in failed:
                return False
            found = False
            for x in candidates(prefix, placed):
                if out.sequence is not None and not optimise:
                    raise Budget
                if over_budget():
                    out.exhaustive = False
                    raise Budget
                out.nodes += 1
                step = ev.check_step(prefix, x, orientation)
                if not step.feasible:
                    out.failures.extend(step.infeasible)
                    for r in step.reorders:
                        if r["kind"] == "invert" and r["cause"] not in out.inversions:
                            out.inversions.append(r["cause"])
                        elif r["kind"] == "earliest" and r["target"]:
                            hint[r["target"]] = hint.get(r["target"], 0.0) - 1000.0
                        elif r["kind"] == "latest" and r["target"]:
                            hint[r["target"]] = hint.get(r["target"], 0.0) + 1000.0
                    continue
                ops.append(step.operator or {"kind": "place", "parts": (x,)})
                if dfs(prefix + [x], placed | {x}):
                    found = True
                ops.pop()
            if not found:
                failed.add(key)
            return found

        try:
            dfs([], frozenset())
        except Budget:
            pass
        out.seconds = time.monotonic() - start
        if out.sequence is not None:
            out.evaluation = ev.evaluate(out.sequence, orientation)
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
        for outcome in tried:
            orientation = outcome.orientation
            fixtures = self.design_fixtures(orientation, [f for f in outcome.failures])
            if not fixtures:
                continue
            fixed = self.search(orientation, fixtures, optimise)
            fixed.nodes += sum(o.nodes for o in tried)
            fixed.inversions = outcome.inversions if orientation == "-z" else []
            if fixed.sequence is not None:
                return fixed
            failures += fixed.failures
        best = tried[0]
        best.failures = failures
        return best

    def design_fixtures(self, orientation: str, failures: list[dict]) -> tuple[FixtureDesign, ...]:
        """A nest plate for the parts that reach through the support surface, cradles for
        the parts that topple (paper §IV: fixtures for instability and support)."""
        from ..expert.evaluate import ORIENTATIONS
        import numpy as np

        up = np.array(ORIENTATIONS[orientation])
        base = (list(reversed(self.rel.removal_order)) or self.asm.names)
        base = base[0] if orientation == "+z" else base[-1]
        table = float((self.asm.parts[base].design_vertices @ up).min())
        out = []
        if any(f["kind"] == "support_surface" for f in failures):
            # every part that reaches below the base gets a pocket (a geometric fact)
            protruding = {}
            for p in self.asm.names:
                low = float((self.asm.parts[p].design_vertices @ up).min())
                if low < table - 1e-6:
                    protruding[p] = table - low
            if protruding:
                out.append(design_nest(self.asm, protruding, tuple(up), table))
        toppling = {f["part"] for f in failures if f["kind"] == "toppling" and f["part"] in self.asm.parts}
        toppling |= {p for p in self.asm.names for q in toppling if self.signature.get(p) == self.signature.get(q)}
        toppling = sorted(toppling)
        for p in toppling:
            cradle = design_cradle(self.asm, p, tuple(up), table)
            if cradle is not None:
                out.append(cradle)
        return tuple(out)
