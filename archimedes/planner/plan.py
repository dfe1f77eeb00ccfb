"""The generic plan: the planner's output and the compiler's input.

Its schema is ``archimedes/planner/plan.schema.json`` (``archimedes.plan/2``). A plan is
a chain of steps, each one operator with its moving and base parts, its approach (a unit
vector in the design frame), the assembly's orientation, the fixture and weld surfaces
it uses and the rules that chose it; plus the DAG of which steps may run at the same
time, the subassembly tree, the fixtures and the cost.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

import networkx as nx
import numpy as np

from ..errors import InputError
from ..transforms import rotation_between

SCHEMA_ID = "archimedes.plan/2"
NAMES = {"+z": "upright", "-z": "inverted", "+x": "x up", "-x": "-x up", "+y": "y up", "-y": "-y up"}
UPS = {"+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0), "+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
       "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0)}


@lru_cache(maxsize=1)
def schema() -> dict:
    text = (resources.files("archimedes.planner") / "plan.schema.json").read_text(encoding="utf-8")
    return json.loads(text)


def validate(plan: dict, where: str = "plan") -> None:
    """Raise :class:`InputError` naming the first place where ``plan`` breaks the schema."""
    import jsonschema

    other = plan.get("schema") if isinstance(plan, dict) else None
    if isinstance(other, str) and other.startswith("archimedes.plan/") and other != SCHEMA_ID:
        raise InputError(f"a plan of schema {other}, from another version of archimedes (this one reads "
                         f"{SCHEMA_ID}): plan the assembly again", where)
    errors = sorted(jsonschema.Draft202012Validator(schema()).iter_errors(plan), key=lambda e: list(e.path))
    if errors:
        e = errors[0]
        path = "/".join(str(p) for p in e.path) or "(top)"
        raise InputError(f"not a valid {SCHEMA_ID} plan at {path}: {e.message}", where)


def write_plan(result: dict, path) -> dict:
    """Write a planning result: the plan at ``path`` (.yaml or .json) and each fixture's
    STL beside it, which the plan then names. Returns the plan."""
    from pathlib import Path

    from ..fileio import atomic_write, dump_data

    path = Path(path)
    plan = result["plan"]
    for fx, data in zip(result["fixtures"], plan["fixtures"]):
        atomic_write(path.parent / f"{fx.name}.stl", fx.stl_bytes())
        data["stl"] = f"{fx.name}.stl"
    validate(plan)
    atomic_write(path, dump_data(plan, path))
    return plan


def orientation_data(name: str) -> dict:
    """``{name, up, rotation}``: rotation is world_from_design, taking ``up`` to +z."""
    up = UPS[name]
    if name == "-z":
        rot = np.diag([1.0, -1.0, -1.0])      # half a turn about x
    else:
        rot = rotation_between(up, (0.0, 0.0, 1.0))
    rot = np.round(rot, 12) + 0.0
    return {"name": NAMES[name], "up": list(up), "rotation": rot.tolist()}


# --- cost -----------------------------------------------------------------------------

def tool_for(asm, part: str, params: dict) -> str:
    """The end effector for a part: the two-finger gripper when the part's width across
    the table fits its jaws, else the vacuum gripper."""
    g = params["tools"]["gripper"]
    v = asm.parts[part].design_vertices
    width = float(min(np.ptp(v[:, 0]), np.ptp(v[:, 1])))
    return "gripper" if g["min_width_mm"] <= width <= g["max_width_mm"] else "vacuum"


def operator_seconds(op: dict, params: dict) -> float:
    d = params["durations"]
    kind = op["kind"]
    if kind == "weld":
        return d["weld"] * max(1, len(op.get("surfaces") or ()))
    if kind.startswith("multi-"):
        single = kind[len("multi-"):]
        return d[single] + d[kind] * (len(op["parts"]) - 1)
    return d.get(kind, d["place"])


def step_operator(step: dict) -> dict:
    """A plan step as the operator record the cost model reads; a join of two
    subassemblies costs as a placement of the moving one."""
    return {"kind": "place" if step["operator"] == "join" else step["operator"],
            "parts": step["moving"] or step["base"],
            "surfaces": (step["weld"] or {}).get("surfaces", ())}


def plan_cost(asm, ops: list[dict], orientation: str, fixtures, params: dict, inversions: int | None = None) -> dict:
    """The cost breakdown of a plan's operators (seconds, and weighted counts)."""
    w = params["planner"]
    d = params["durations"]
    tools = []
    for op in ops:
        tools.append("welder" if op["kind"] == "weld" else tool_for(asm, op["parts"][0], params))
    changes = sum(1 for a, b in zip(tools, tools[1:]) if a != b)
    inv = (0 if orientation == "+z" else 1) if inversions is None else inversions
    makespan = sum(operator_seconds(op, params) for op in ops) + changes * d["tool_change"] + inv * d["invert"]
    regrasps = 0      # the grasp planner chooses presentations that need none (compiler)
    total = (makespan + w["weight_inversion"] * inv + w["weight_fixture"] * len(fixtures)
             + w["weight_tool_change"] * changes + w["weight_regrasp"] * regrasps)
    return {"total": round(total, 3), "inversions": inv, "fixtures": len(fixtures),
            "tool_changes": changes, "regrasps": regrasps, "makespan_s": round(makespan, 3),
            "tools": tools, "weights": dict(w)}


def estimate_ops(asm, steps: list[dict]) -> list[dict]:
    """Single-step operators grouped as the ``operators_group_multi`` rule groups them
    (consecutive identical insertions or onsertions along one direction); the search
    ranks candidates with this, and the final plan takes the rule engine's grouping."""
    out: list[dict] = []
    for op in steps:
        prev = out[-1] if out else None
        if (prev and op["kind"] in ("insert", "onsert") and prev["kind"].endswith(op["kind"])
                and op.get("signature") and op.get("signature") == prev.get("signature")
                and op.get("direction") == prev.get("direction")):
            prev = dict(prev, kind=f"multi-{op['kind']}", parts=tuple(prev["parts"]) + tuple(op["parts"]))
            out[-1] = prev
        else:
            out.append(dict(op))
    return out


# --- the plan -------------------------------------------------------------------------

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
    closure = nx.transitive_closure_dag(items_order) if nx.is_directed_acyclic_graph(items_order) else items_order
    owner = {}
    for s in steps:
        for item in s["_items"]:
            owner[item] = s["index"]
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
    red = nx.transitive_reduction(g)
    return sorted([list(e) for e in red.edges])


def build_plan(asm, outcome, params: dict, items_order: nx.DiGraph, fixture_files: dict[str, str],
               subassembly: str = "main") -> dict:
    """The plan data of a search outcome (one assembly in one orientation)."""
    ev = outcome.evaluation
    orient = orientation_data(outcome.orientation)
    fixture_names = [f.name for f in outcome.fixtures]
    steps = []
    for i, op in enumerate(ev.operators):
        items = [ev.sequence[k] for k in range(op["first_step"], op["last_step"] + 1)]
        fixture = None
        for f in outcome.fixtures:
            if f.kind == "nest" or set(f.holds) & set(op["parts"]):
                fixture = f.name
        weld = None
        if op["kind"] == "weld":
            weld = {"name": op["weld"], "surfaces": [list(p) for p in op["surfaces"]]}
        words, facts = _explanations(ev, op["first_step"], op["last_step"])
        steps.append({
            "index": i,
            "operator": op["kind"],
            "moving": list(op["parts"]) if op["kind"] != "weld" else [],
            "base": list(op["base"]) if op["kind"] != "weld" else list(op["parts"]),
            "direction": list(op["direction"]) if op.get("direction") else None,
            "orientation": orient,
            "fixture": fixture,
            "weld": weld,
            "subassembly": subassembly,
            "explanation": words,
            "facts": facts,
            "_items": items,
        })
    precedence = step_dag(items_order, steps)
    for s in steps:
        del s["_items"]
    cost = plan_cost(asm, ev.operators, outcome.orientation, outcome.fixtures, params)
    cost.pop("tools")
    plan = {
        "schema": SCHEMA_ID,
        "assembly": asm.name,
        "source": asm.source,
        "units": "mm",
        "orientation": orient,
        "steps": steps,
        "precedence": precedence,
        "subassemblies": {"name": asm.name, "parts": list(asm.names), "children": []},
        "fixtures": [f.to_data(fixture_files.get(f.name)) for f in outcome.fixtures],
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
    return plan


def order_explanation(outcome) -> list[str]:
    """Why this order and these fixtures: the infeasibilities the search met, by kind."""
    seen: dict[str, dict] = {}
    count: dict[str, int] = {}
    for f in outcome.failures:
        seen.setdefault(f["kind"], f)
        count[f["kind"]] = count.get(f["kind"], 0) + 1
    lines = []
    for kind in sorted(seen):
        f = seen[kind]
        lines.append(f"{count[kind]} candidate step(s) rejected for {kind}, e.g. {f['reason']}")
    for fx in outcome.fixtures:
        if fx.kind == "nest":
            lines.append(f"fixture {fx.name}: no order avoids parts through the support surface, upright "
                         f"or inverted; its pockets take {', '.join(sorted(fx.pockets))}")
        else:
            lines.append(f"fixture {fx.name}: holds {', '.join(fx.holds)} upright, which would topple")
    if outcome.first_cost is not None and outcome.best_cost is not None and outcome.best_cost < outcome.first_cost:
        lines.append(f"order: of {outcome.solutions} complete plans found, this one costs "
                     f"{outcome.best_cost:g} against {outcome.first_cost:g} for the first")
    return lines
