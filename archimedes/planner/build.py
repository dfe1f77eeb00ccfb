"""The plan data of a search outcome: the steps with their operators, tools, durations
and explanations, the precedence DAG of the steps, the fixtures and the cost."""

from __future__ import annotations

import networkx as nx
import numpy as np

from ..constants import model_tolerances
from ..modeler.press import press_of
from ..relations.analysis import transitive_reduction
from ..transforms import rotation_between
from .cost import operator_seconds, plan_cost
from .plan import NAMES, SCHEMA_ID, UPS, Plan


def orientation_data(name: str) -> dict:
    """``{name, up, rotation}``: rotation is world_from_design, taking ``up`` to +z."""
    up = UPS[name]
    if name == "-z":
        rot = np.diag([1.0, -1.0, -1.0])      # half a turn about x
    else:
        rot = rotation_between(up, (0.0, 0.0, 1.0))
    rot = np.round(rot, 12) + 0.0
    return {"name": NAMES[name], "up": list(up), "rotation": rot.tolist()}


def _explanations(evaluation, first: int, last: int) -> tuple[list[str], list[str]]:
    """The rules that chose a step's operator: in sentences, and with their raw facts."""
    words, facts = [], []
    for s in evaluation.steps[first:last + 1]:
        for f in s.firings:
            if f.effects and not f.rule.startswith("reorder"):
                words.append(f.sentence())
                facts.append(f"{f.rule}: [{'; '.join(f.facts)}]")
    return words, facts


def step_dag(items_order: nx.DiGraph, steps: list[dict]) -> list[list[int]]:
    """Which steps must precede which, so that steps with no path between them may run
    at the same time. Step i comes before step j (i < j) when an item of i precedes an
    item of j in the geometric order, when j builds on parts that i placed (its base), or
    when either is a weld (the rules place welds between the steps around them: pins
    before, covering parts after). The transitive reduction of that."""
    owner = {}
    for s in steps:
        for item in s["_items"]:
            owner[item] = s["index"]
    # the reduction depends on the paths alone: when every item is a step's and the steps
    # follow the order one way (upright) or the other (inverted), the order's own edges
    # give the steps the paths its closure would, without the closure's n^2 edges
    ways = {owner[u] < owner[v] for u, v in items_order.edges if u in owner and v in owner and owner[u] != owner[v]}
    closure = items_order
    if (len(ways) > 1 or not set(items_order) <= set(owner)) and nx.is_directed_acyclic_graph(items_order):
        closure = nx.transitive_closure_dag(items_order)
    g = nx.DiGraph()
    g.add_nodes_from(s["index"] for s in steps)
    for u, v in closure.edges:
        if u in owner and v in owner and owner[u] != owner[v]:
            a, b = sorted((owner[u], owner[v]))
            g.add_edge(a, b)
    placed_by = {p: s["index"] for s in steps for p in s["moving"]}
    for s in steps:
        for p in s["base"]:
            if p in placed_by and placed_by[p] < s["index"]:
                g.add_edge(placed_by[p], s["index"])
        if s["operator"] == "weld":
            for t in steps:
                if t["index"] != s["index"]:
                    g.add_edge(*sorted((t["index"], s["index"])))
    return sorted([list(e) for e in transitive_reduction(g)])


FITTED = ("insert", "multi-insert", "onsert", "multi-onsert")


def fit_of(asm, modeler, moving, base, direction) -> dict:
    """``engagement_mm``, ``clearance_mm`` and ``force_n`` of parts ``moving`` fitted
    along ``direction`` (the approach) into or onto ``base``, from the modeler's sliding
    fits along the way back out: the largest engagement (how far a part travels out
    before it is free of the parts it fits), the smallest clearance, and for a press fit
    (walls overlapping by more than ``interference.press_mm``) the largest force that
    presses one moving part in (:func:`~archimedes.modeler.press.press_of`, summed over what it is
    pressed into). All ``None`` when no moving part is guided by the base."""
    out = tuple(0.0 - float(x) for x in direction)
    limits = model_tolerances()
    found = {}
    for p in moving:
        mates = asm.fit_mates(p, limits)
        found[p] = [c for q in base if q in mates for c in [modeler.fit(p, q, out)] if c is not None]
    fits = [c for cs in found.values() for c in cs]
    if not fits:
        return {"engagement_mm": None, "clearance_mm": None, "force_n": None}
    r = (lambda x: None if x is None else round(x, 4) + 0.0)
    gaps = [c.clearance for c in fits if c.clearance is not None]
    forces = []
    for p, cs in found.items():
        pressed = [f for f in (press_of(asm, p, c) for c in cs) if f is not None]
        if pressed:
            forces.append(sum(pressed))
    return {"engagement_mm": r(max(c.engagement for c in fits)), "clearance_mm": r(min(gaps) if gaps else None),
            "force_n": round(max(forces), 1) + 0.0 if forces else None}


def build_plan(asm, outcome, params: dict, items_order: nx.DiGraph, modeler,
               subassembly: str = "main") -> Plan:
    """The plan of a search outcome (one assembly in one orientation); ``modeler``
    answers each fit's engagement and clearance."""
    ev = outcome.evaluation
    turns = {k: (o, why) for k, o, why in outcome.turns}
    # a turn before the first step is the base placed that way: the plan starts in it
    now = turns.pop(0, (outcome.orientation, ""))[0]
    orient = orientation_data(now)
    steps, costed = [], []
    for i, op in enumerate(ev.operators):
        items = [ev.sequence[k] for k in range(op["first_step"], op["last_step"] + 1)]
        reorient = None
        if op["first_step"] in turns:
            to, why = turns[op["first_step"]]
            turn = np.array(orientation_data(to)["rotation"]) @ np.array(orientation_data(now)["rotation"]).T
            reorient = {"from": NAMES[now], "to": NAMES[to], "rotation": (np.round(turn, 12) + 0.0).tolist(),
                        "duration_s": operator_seconds({"kind": "reorient"}, params),
                        "fixture": next((f.name for f in outcome.fixtures
                                         if f.kind == "nest" and np.allclose(f.up, UPS[to])), None),
                        "why": why}
            costed.append({"kind": "reorient", "parts": (), "orientation": to})
            now = to
        costed.append(dict(op, orientation=now))
        fixture = None
        for f in outcome.fixtures:
            if np.allclose(f.up, UPS[now]) and (f.kind == "nest" or set(f.holds) & set(op["parts"])):
                fixture = f.name
        weld = None
        if op["kind"] == "weld":
            weld = {"name": op["weld"], "surfaces": [list(p) for p in op["surfaces"]]}
        words, facts = _explanations(ev, op["first_step"], op["last_step"])
        fit = (fit_of(asm, modeler, op["parts"], op["base"], op["direction"])
               if op["kind"] in FITTED and op.get("direction") else {})
        if fit.get("force_n") is not None:
            words = [*words, f"a press fit: the walls overlap {-fit['clearance_mm']:g} mm a side, so "
                             f"{', '.join(op['parts'])} goes in with about {fit['force_n']:g} N"]
        steps.append({
            "index": i,
            "operator": op["kind"],
            "moving": list(op["parts"]) if op["kind"] != "weld" else [],
            "base": list(op["base"]) if op["kind"] != "weld" else list(op["parts"]),
            "direction": list(op["direction"]) if op.get("direction") else None,
            "orientation": orientation_data(now),
            "fixture": fixture,
            "weld": weld,
            "subassembly": subassembly,
            "engagement_mm": fit.get("engagement_mm"),
            "clearance_mm": fit.get("clearance_mm"),
            "force_n": fit.get("force_n"),
            "explanation": words,
            "facts": facts,
            "_items": items,
            **({"reorient": reorient} if reorient else {}),
        })
    precedence = step_dag(items_order, steps)
    for s in steps:
        del s["_items"]
    cost = plan_cost(asm, costed, outcome.orientation, outcome.fixtures, params)
    for s, op, tool in zip(steps, ev.operators, cost.pop("tools")):
        s["tool"], s["duration_s"] = tool, operator_seconds(op, params)
    plan = {
        "schema": SCHEMA_ID,
        "assembly": asm.name,
        "source": asm.source,
        "units": "mm",
        "orientation": orient,
        "steps": steps,
        "precedence": precedence,
        "subassemblies": {"name": asm.name, "parts": list(asm.names), "children": []},
        "fixtures": [f.to_data() for f in outcome.fixtures],
        "cost": cost,
        "search": {
            "nodes": outcome.nodes,
            "solutions": outcome.solutions,
            "exhaustive": outcome.exhaustive,
            "first_feasible_cost": outcome.first_cost,
            "best_cost": outcome.best_cost,
            "improvement": (round(outcome.first_cost - outcome.best_cost, 3)
                            if outcome.first_cost is not None and outcome.best_cost is not None else None),
            "sequence": outcome.sequence,
            "first_sequence": outcome.first_sequence,
        },
    }
    for s in asm.subassemblies:
        plan["subassemblies"]["children"].append({"name": s.name, "parts": list(s.parts), "children": []})
    plan["explanation"] = order_explanation(outcome)
    return Plan.from_data(plan, asm.source, fixture_meshes(outcome.fixtures), built=True)


def fixture_meshes(fixtures) -> dict:
    """``{name: STL bytes}`` of fixture designs, for :meth:`Plan.from_data`."""
    return {f.name: f.stl_bytes() for f in fixtures}


def order_explanation(outcome) -> list[str]:
    """Why this order and these fixtures: the infeasibilities the search met, by kind."""
    seen: dict[str, dict] = {}
    count: dict[str, int] = {}
    for f in outcome.failures:
        seen.setdefault(f["kind"], f)
        count[f["kind"]] = count.get(f["kind"], 0) + 1
    lines = []
    if outcome.inversions:
        lines.append(f"inverted, as the reorder rules asked: {'; '.join(outcome.inversions[:3])}")
    for k, to, why in outcome.turns:
        if k == 0:
            lines.append(f"the base placed {NAMES[to]}, as the reorder rules asked for the next step: {why}")
        else:
            lines.append(f"turned {NAMES[to]} before step {k} ({outcome.sequence[k]}), as the reorder rules "
                         f"asked: {why}; the turned work was judged again for support and toppling")
    for kind in sorted(seen):
        f = seen[kind]
        lines.append(f"{count[kind]} candidate step(s) rejected for {kind}, e.g. {f['reason']}")
    for fx in outcome.fixtures:
        if fx.kind == "nest":
            lines.append(f"fixture {fx.name}: no order avoids parts through the support surface in the "
                         f"orientations tried; its pockets take {', '.join(sorted(fx.pockets))}"
                         + (f", and {', '.join(fx.floors)} stand on their floors" if fx.floors else ""))
        else:
            lines.append(f"fixture {fx.name}: holds {', '.join(fx.holds)} upright, which would topple")
    if outcome.first_cost is not None and outcome.best_cost is not None and outcome.best_cost < outcome.first_cost:
        lines.append(f"order: of {outcome.solutions} complete plans found, this one costs "
                     f"{outcome.best_cost:g} against {outcome.first_cost:g} for the first")
    return lines
