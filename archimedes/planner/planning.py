"""Planning a whole assembly: the controller's ladder, then subassemblies when no single
sequence exists (an operator's split, or one discovered automatically)."""

from __future__ import annotations

from contextlib import contextmanager

from ..errors import InputError
from ..expert.evaluate import Evaluator, load_params
from ..expert.sequences import item_order
from ..model.assembly import Assembly
from ..modeler import ManifoldModeler
from ..relations import analyze, cache, direction_name
from ..timing import StageClock, stage_of
from .build import build_plan, fit_of, orientation_data
from .cost import estimate_ops, least_cost, operator_seconds, plan_cost, step_operator
from .plan import Plan
from .search import Controller, PlanningError


def _controller(asm, params, rule_dirs, disabled, budget, open_modeler=ManifoldModeler, clock=None,
                approach_cone_deg: float = 0.0, can_turn: bool = True):
    with stage_of(clock)("relations"):
        modeler = open_modeler(asm)
        rel = analyze(asm, modeler)
    ev = Evaluator(asm, rel, modeler, params, rule_dirs, disabled, approach_cone_deg=approach_cone_deg)
    sig = {p: asm.parts[p].signature for p in asm.names}

    tools: dict = {}            # each part's tool, by orientation (and in all of them)

    def cost_fn(step_ops, orientation, fixtures):
        return plan_cost(asm, estimate_ops(asm, step_ops), orientation, fixtures, params, memo=tools)["total"]

    def least(step_ops, remaining, orientation, fixtures, after=None):
        return least_cost(asm, step_ops, remaining, orientation, fixtures, params, tools, after)

    cost_fn.least = least           # the search's bound

    ctl = Controller(ev, sig, cost_fn, budget_nodes=budget, turning=can_turn,
                     escalate_nodes=int(params["planner"]["escalate_nodes"]))
    return ctl, rel, modeler


def plan_assembly(asm: Assembly, params: dict | None = None, rule_dirs=(), disabled=(),
                  budget: int | None = None, split=None, ask=None, discovery: bool = True,
                  open_modeler=ManifoldModeler, clock: StageClock | None = None,
                  approach_cone_deg: float = 0.0, can_turn: bool = True) -> Plan:
    """Plan ``asm``: the :class:`~archimedes.planner.plan.Plan`, with the geometry of
    the fixtures it designed.

    When no single sequence exists: ``split`` (two lists of part names) is used if
    given; else ``ask(asm, reason)`` if given (the interactive prompt); else, with
    ``discovery``, the split the relations found; else :class:`PlanningError`.
    ``open_modeler(asm)`` gives the modeler (in-process by default, or a TCP client);
    ``clock`` times the "relations" and "plan" stages. ``approach_cone_deg`` and
    ``can_turn`` are the workcell's: how far off straight down its robot moves a part,
    and whether a flipper may turn the work between steps.
    """
    params = params or load_params()
    budget = int(budget if budget is not None else params["planner"]["budget_nodes"])
    ctl, rel, modeler = _controller(asm, params, rule_dirs, disabled, budget, open_modeler, clock, approach_cone_deg,
                                    can_turn)
    with stage_of(clock)("plan"), _remembered(rel, modeler):
        if any(g.kind == "interlocked" for g in rel.groups):
            raise PlanningError("no plan: " + "; ".join(g.describe() for g in rel.groups), asm.source)
        # when the relations proved that no part-by-part sequence exists, go to the split
        locked = any(g.kind == "subassembly" for g in rel.groups)
        outcome = ctl.ladder() if not split and not locked else None
        if outcome is not None and outcome.sequence is not None:
            return build_plan(asm, outcome, params, item_order(asm, rel), modeler)
        if outcome is not None:
            reason = _reason(outcome)
        elif locked:
            reason = "; ".join(g.describe() for g in rel.groups)
        else:
            reason = "a split was given"
        halves = None
        if split:
            halves = _check_split(asm, split, "--split")
        elif ask is not None:
            halves = _check_split(asm, ask(asm, reason), "the operator's answer")
        elif discovery:
            group = next((g for g in rel.groups if g.kind == "subassembly"), None)
            if group is not None and set(group.parts) == set(asm.names):
                halves = (list(group.split[0]), list(group.split[1]))
        if halves is None:
            raise PlanningError(f"no plan: {reason}; give --split A,B,... or plan --interactive", asm.source)
        return _plan_two_halves(asm, halves, params, rule_dirs, disabled, budget, rel, reason, open_modeler,
                                approach_cone_deg=approach_cone_deg, can_turn=can_turn)


@contextmanager
def _remembered(rel, modeler):
    """On the way out, however planning ended, the relations cache takes the modeler's
    new answers (a re-plan after a rule edit then asks it nothing again)."""
    try:
        yield
    finally:
        cache.remember(rel, modeler)


def _reason(outcome) -> str:
    if outcome is None:
        return "no sequence"
    if not outcome.exhaustive:
        return f"the search gave up after {outcome.nodes} steps without a plan"
    kinds = {}
    for f in outcome.failures:
        kinds.setdefault(f["kind"], f)
    if not kinds:
        return "no candidate sequence"
    worst = sorted(kinds.values(), key=lambda f: f["kind"])
    return "every candidate sequence fails: " + "; ".join(f"{f['kind']} ({f['reason']})" for f in worst[:3])


def _check_split(asm, split, where) -> tuple[list[str], list[str]]:
    """Validate a split: two non-empty, disjoint groups that together cover the parts."""
    if not isinstance(split, (list, tuple)) or len(split) != 2:
        raise InputError("a split is two groups of parts", where)
    a, b = [list(x) for x in split]
    names = set(asm.names)
    for n in a + b:
        if n not in names:
            import difflib

            near = difflib.get_close_matches(n, sorted(names), n=1)
            raise InputError(f"unknown part '{n}'" + (f" (did you mean '{near[0]}'?)" if near else ""), where)
    if not a or not b:
        raise InputError("both subassemblies need at least one part", where)
    if set(a) & set(b):
        raise InputError(f"part '{sorted(set(a) & set(b))[0]}' is in both subassemblies", where)
    missing = names - set(a) - set(b)
    if missing:
        raise InputError(f"part '{sorted(missing)[0]}' is in neither subassembly", where)
    order = asm.names
    return sorted(a, key=order.index), sorted(b, key=order.index)


def _sub(asm: Assembly, parts, name) -> Assembly:
    welds = [w for w in asm.welds if set(w.parts) <= set(parts)]
    subs = [s for s in asm.subassemblies if set(s.parts) <= set(parts)]
    return Assembly(name=name, parts={p: asm.parts[p] for p in parts}, subassemblies=subs, welds=welds,
                    source=asm.source, input_units=asm.input_units)


def _plan_two_halves(asm, halves, params, rule_dirs, disabled, budget, rel, reason, open_modeler,
                     approach_cone_deg: float = 0.0, can_turn: bool = True) -> Plan:
    """Plan each half on its own, then join them: the half that can move off the other
    along some direction is brought in along the reverse, from above."""
    a, b = halves
    # which half moves, and along what: the one no part of the other blocks
    move, stay, direction = None, None, None
    for d in rel.directions:
        for m, s in ((a, b), (b, a)):
            if all(not rel.oracle.blockers(p, d, within=set(s)) for p in m):
                move, stay, direction = m, s, d
                break
        if move:
            break
    if move is None:
        raise PlanningError(f"the split {a} | {b} does not come apart by any translation "
                            f"({reason})", asm.source)
    sub_plans, meshes = [], {}
    for parts, name in ((stay, f"{asm.name}_base"), (move, f"{asm.name}_moving")):
        half = plan_assembly(_sub(asm, parts, name), params, rule_dirs, disabled, budget, discovery=False,
                             open_modeler=open_modeler, approach_cone_deg=approach_cone_deg, can_turn=can_turn)
        sub_plans.append(half.to_data())
        meshes.update({f.name: f.stl_data for f in half.fixtures})
    base_plan, moving_plan = sub_plans
    # for the join, the staying half is turned so the moving one comes down from above
    up = direction_name(direction)
    join_orientation = orientation_data(up)
    steps = []
    for plan in (base_plan, moving_plan):
        for s in plan["steps"]:
            steps.append(dict(s, index=len(steps), subassembly=plan["assembly"]))
    approach = [0.0 - x for x in direction]
    join = {
        "index": len(steps), "operator": "join", "moving": list(move), "base": list(stay),
        "direction": approach, "orientation": join_orientation, "fixture": None, "weld": None,
        "subassembly": asm.name,
        **fit_of(asm, rel.oracle.modeler, move, stay, approach),
        "explanation": [f"subassembly split: {reason}",
                        f"{{{', '.join(move)}}} comes off {{{', '.join(stay)}}} along {up}, so it "
                        f"joins along the reverse, with the base subassembly turned {up} up"],
    }
    steps.append(join)
    n_base = len(base_plan["steps"])
    precedence = [list(e) for e in base_plan["precedence"]]
    precedence += [[i + n_base, j + n_base] for i, j in moving_plan["precedence"]]
    precedence += [[n_base - 1, join["index"]], [len(steps) - 2, join["index"]]]
    inversions = base_plan["cost"]["inversions"] + moving_plan["cost"]["inversions"] + (0 if up == "+z" else 1)
    ops = [step_operator(s) for s in steps]
    cost = plan_cost(asm, ops, "+z", list(meshes), params, inversions=inversions)
    join["tool"], join["duration_s"] = cost.pop("tools")[-1], operator_seconds(ops[-1], params)
    return Plan.from_data({
        "schema": base_plan["schema"], "assembly": asm.name, "source": asm.source, "units": "mm",
        "orientation": join_orientation, "steps": steps, "precedence": sorted(precedence),
        "subassemblies": {"name": asm.name, "parts": list(asm.names), "children": [
            dict(base_plan["subassemblies"], orientation=join_orientation),
            moving_plan["subassemblies"]]},
        "fixtures": base_plan["fixtures"] + moving_plan["fixtures"],
        "cost": cost,
        "search": {"split": [list(stay), list(move)], "join_direction": approach,
                   "halves": [base_plan["search"], moving_plan["search"]]},
        "explanation": [f"subassemblies: {reason}"] + base_plan.get("explanation", [])
        + moving_plan.get("explanation", []),
    }, asm.source, meshes)
