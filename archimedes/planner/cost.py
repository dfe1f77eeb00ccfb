"""The cost model of plans: operator durations, the tool each part needs, tool changes,
inversions and fixtures, weighted by ``knowledge_base/planner.yaml``."""

from __future__ import annotations

from ..model.grasping import candidates
from .plan import UPS


def tool_for(asm, part: str, params: dict, up=(0.0, 0.0, 1.0)) -> str:
    """The end effector for a part standing with ``up`` up: the first whose grasp its
    top allows (:func:`~archimedes.model.grasping.candidates`, as the compiler's grasp
    planner asks), else the vacuum gripper."""
    allowed = candidates(asm.parts[part], up, params["tools"])
    return allowed[0][0] if allowed else "vacuum"


def operator_seconds(op: dict, params: dict) -> float:
    d = params["durations"]
    kind = op["kind"]
    if kind == "reorient":
        return d["reorient"]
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


def plan_cost(asm, ops: list[dict], orientation: str, fixtures, params: dict, inversions: int | None = None,
              memo: dict | None = None) -> dict:
    """The cost breakdown of a plan's operators (seconds, and weighted counts). ``ops``
    may hold the search's ``reorient`` records (turns of the partial assembly), and an
    operator may name the ``orientation`` it is made in (else ``orientation``): its
    tool is chosen for the part standing that way. ``tools`` has one entry an operator
    that is not a turn. ``memo`` keeps each part's tool in each orientation, by
    ``(part, orientation)``, from one call to the next (the search costs every plan it
    finds and bounds every prefix)."""
    w = params["planner"]
    memo = {} if memo is None else memo
    tools, tally = [], _EMPTY
    for op in ops:
        tally = _add(tally, op, asm, orientation, params, memo)
        if op["kind"] != "reorient":
            tools.append(tally[2])
    seconds, changes, _, turns = tally
    inv = (0 if orientation == "+z" else 1) if inversions is None else inversions
    makespan, total = _totals(seconds, changes, turns, inv, len(fixtures), params)
    regrasps = 0      # the grasp planner chooses presentations that need none (compiler)
    return {"total": round(total, 3), "inversions": inv, "reorientations": turns, "fixtures": len(fixtures),
            "tool_changes": changes, "regrasps": regrasps, "makespan_s": round(makespan, 3),
            "tools": tools, "weights": dict(w)}


# (seconds, tool changes, the last tool or None, turns) of no operator
_EMPTY = (0, 0, None, 0)


def _add(tally: tuple, op: dict, asm, orientation: str, params: dict, memo: dict) -> tuple:
    """The tally of a plan's operators (see :data:`_EMPTY`) with ``op`` after them."""
    seconds, changes, tool, turns = tally
    seconds = seconds + operator_seconds(op, params)
    if op["kind"] == "reorient":
        return seconds, changes, tool, turns + 1
    mine = "welder" if op["kind"] == "weld" else _tool_in(asm, op["parts"][0], op.get("orientation", orientation),
                                                          params, memo)
    return seconds, changes + (tool is not None and mine != tool), mine, turns


def _totals(seconds, changes: int, turns: int, inv: int, fixtures: int, params: dict) -> tuple[float, float]:
    """The makespan and the weighted total of a tally (the regrasps are none)."""
    d, w = params["durations"], params["planner"]
    makespan = seconds + changes * d["tool_change"] + inv * d["invert"]
    total = (makespan + w["weight_inversion"] * inv + w["weight_fixture"] * fixtures
             + w["weight_tool_change"] * changes + w["weight_regrasp"] * 0
             + w["weight_reorientation"] * turns)
    return makespan, total


class _Prefixes:
    """The tallies of the search's operator prefixes, grouped as :func:`estimate_ops`
    groups them, kept along its path: ``states[i]`` is that of ``ops[:i + 1]``, the
    groups before the last one tallied and the last one open (the next operator may
    join it). The search only appends to its path and takes from its end, and never
    changes an operator in place, so a prefix is known while its operators are the
    same objects: each bound adds one operator's tally, not the whole plan's."""

    def __init__(self):
        self.ops: list[dict] = []
        self.states: list[tuple] = []

    def state(self, ops: list[dict], asm, orientation: str, params: dict, memo: dict) -> tuple:
        """``(tally of the closed groups, the open group or None, groups, the last group
        that is not a turn or None)`` of ``ops``."""
        keep = 0
        for mine, theirs in zip(self.ops, ops):
            if mine is not theirs:
                break
            keep += 1
        del self.ops[keep:], self.states[keep:]
        state = self.states[-1] if self.states else (_EMPTY, None, 0, None)
        for op in ops[keep:]:
            closed, group, count, last = state
            if group is not None and _joins(group, op):
                group = _joined(group, op)
            else:
                if group is not None:
                    closed = _add(closed, group, asm, orientation, params, memo)
                group, count = op, count + 1
            state = (closed, group, count, group if group["kind"] != "reorient" else last)
            self.ops.append(op)
            self.states.append(state)
        return state


def least_cost(asm, ops: list[dict], remaining, orientation: str, fixtures, params: dict,
               memo: dict | None = None, after: dict | None = None) -> float | None:
    """A lower bound on the cost of every plan that goes on from the operators ``ops``
    with the items ``remaining`` (the search's branch and bound), or ``None`` when no
    bound holds (a negative duration or weight: then a cost may fall as steps are added).

    A plan's cost never falls as steps are added. Of the items to come, a weld adds the
    weld of each of its seam's spots (the bundled operator rule welds them all); of k
    identical parts, the first adds at least the shortest
    single operator and each other one a multi-operator's increment (all k increments
    when the last operator so far is one of theirs); and every tool that some item
    still to come needs whichever way the work stands (the welder for a weld; a part
    whose tool is the same in all six orientations) and that is not the one in hand
    costs a change. While the work stays as it stands, the tools the items to come need
    that way are known, and with ``after`` (each item's successors in the search's
    precedence order) so are the chains of items that must come one after the other:
    along a chain every change of tool is a change in the plan too, and every tool off
    the chain costs a change more (:func:`tool_changes_along`). The bound takes the
    lesser of those changes and a turn's cost (the flipper's) plus the changes of the
    tools needed whichever way; with only the base placed the search may still set it
    down another way at no cost, and only the latter holds. ``memo`` keeps each part's
    tool in all orientations (None: they differ), its tool in each, and the chains,
    from one call to the next.
    """
    d, w = params["durations"], params["planner"]
    memo = {} if memo is None else memo
    if min(list(d.values()) + [v for k, v in w.items() if k.startswith("weight_")]) < 0:
        return None
    now_total, tool, in_hand, standing, free_turn = so_far(asm, ops, orientation, fixtures, params, memo)
    single = min(d["place"], d["insert"], d["onsert"])
    increment = min(d["multi-insert"], d["multi-onsert"])
    spots = {w.name: max(1, len(w.points)) for w in asm.welds}

    def kind_of(item: str) -> tuple:
        # a weld by its spots; a part by its signature, its tool whichever way (None: it
        # differs) and its tool the way the work stands
        if item.startswith("weld:"):
            return ("weld", spots.get(item[5:], 1))
        if item not in memo:
            tools = {_tool_in(asm, item, name, params, memo) for name in UPS}
            memo[item] = tools.pop() if len(tools) == 1 else None
        return ("part", asm.parts[item].signature, memo[item], _tool_in(asm, item, standing, params, memo))

    # (a key no part's name makes)
    key = ("items to come", standing, None)
    if key not in memo:
        memo[key] = _Tally(kind_of)
    tally = memo[key].of(remaining)
    alike: dict = {}
    needed, staying, least = set(), set(), now_total
    for kind, k in sorted(tally.items(), key=repr):
        if kind[0] == "weld":
            least += d["weld"] * kind[1] * k
            needed.add("welder")
            staying.add("welder")
            continue
        _, signature, everywhere, here = kind
        alike[signature] = alike.get(signature, 0) + k
        if everywhere is not None:
            needed.add(everywhere)
        staying.add(here)
    for signature, k in alike.items():
        least += k * increment if signature and signature == in_hand else single + (k - 1) * increment

    def changes(tools: set) -> int:
        return len(tools - {tool}) if tool is not None else max(0, len(tools) - 1)

    change = d["tool_change"] + w["weight_tool_change"]
    least_changes = changes(needed) * change
    if not free_turn and standing in UPS:
        staying_changes = changes(staying)
        if after is not None:
            staying_changes = max(staying_changes, tool_changes_along(
                asm, after, remaining, standing, tool, staying, params, memo))
        turn = d["reorient"] + w["weight_reorientation"]
        least_changes = min(staying_changes * change, turn + least_changes)
    # (to the thousandth that totals are rounded to)
    return least + least_changes


def so_far(asm, ops: list[dict], orientation: str, fixtures, params: dict, memo: dict) -> tuple:
    """What the bound needs of the plan so far, ``ops`` grouped as :func:`estimate_ops`
    groups them: its cost (:func:`plan_cost`'s total), the tool in hand (None: none
    yet), the signature of the parts the last operator can go on with in a
    multi-operator (None), the way up the work stands, and whether it may still be set
    down another way at no cost (only the base placed, never turned). Tallied one
    operator a bound along the search's path (:class:`_Prefixes`, kept in ``memo``)."""
    path = memo.setdefault(("operator prefixes", orientation, None), _Prefixes())
    closed, group, groups, last = path.state(ops, asm, orientation, params, memo)
    now = closed if group is None else _add(closed, group, asm, orientation, params, memo)
    total = _totals(now[0], now[1], now[3], 0 if orientation == "+z" else 1, len(fixtures), params)[1]
    in_hand = last.get("signature") if last and last["kind"].endswith(("insert", "onsert")) else None
    standing = group.get("orientation", orientation) if group is not None else orientation
    return round(total, 3), now[2], in_hand, standing, groups == 1 and group["kind"] != "reorient"


def tool_changes_along(asm, after: dict, remaining, standing: str, tool, tools: set, params: dict,
                       memo: dict) -> int:
    """The fewest tool changes of every order of ``remaining`` (a set closed under
    ``after``, each item's successors) made with the work standing ``standing`` up and
    ``tool`` in hand (None: none yet), the items needing ``tools`` between them.

    Along any chain of items that precede one another, each change of tool between
    consecutive items of the chain is a change in the order too, and the changes
    between different pairs are different ones; a tool needed by no item of the chain
    (nor in hand) takes a run of its own, one change more each. So for each item the
    chain from it with the most changes is found once (and its tools), and the bound
    is the best over the items to come."""
    key = ("chains", standing, id(after))
    if key not in memo or memo[key][0] is not after:
        tool_of = {x: _tool_in(asm, x, standing, params, memo) for x in after}
        best: dict[str, tuple[int, frozenset]] = {}
        for x in reversed(list(_topological(after))):
            options = [(0, frozenset((tool_of[x],)))]
            for y in after[x]:
                n, used = best[y]
                options.append((n + (tool_of[y] != tool_of[x]), used | {tool_of[x]}))
            best[x] = max(options, key=lambda o: (o[0], len(o[1]), sorted(o[1])))
        memo[key] = (after, _Tally(lambda x: best[x] + (tool_of[x],)))
    out = 0
    for (n, used, first), _ in memo[key][1].of(remaining).items():
        n += tool is not None and tool != first
        out = max(out, n + len(tools - used - {tool}))
    return out


class _Tally:
    """How many of the items to come are of each kind (``kind_of(item)``, hashable),
    kept from one bound to the next: between two bounds the search places an item or
    takes a few back, so the tally changes by those items rather than being counted
    anew over every item to come."""

    def __init__(self, kind_of):
        self.kind_of = kind_of
        self.items: frozenset = frozenset()
        self.count: dict = {}

    def of(self, remaining) -> dict:
        new = frozenset(remaining)
        gone, came = self.items - new, new - self.items
        if len(gone) > len(new):
            self.count, gone, came = {}, (), new
        for x in gone:
            k = self.kind_of(x)
            self.count[k] -= 1
            if not self.count[k]:
                del self.count[k]
        for x in came:
            k = self.kind_of(x)
            self.count[k] = self.count.get(k, 0) + 1
        self.items = new
        return self.count


def _tool_in(asm, item: str, orientation: str, params: dict, memo: dict) -> str:
    """The tool for ``item`` with the work standing ``orientation`` up (an unknown name:
    upright), the welder for a weld, kept in ``memo`` by ``(item, orientation)``."""
    if item.startswith("weld:"):
        return "welder"
    name = orientation if orientation in UPS else "+z"
    if (item, name) not in memo:
        memo[item, name] = tool_for(asm, item, params, UPS[name])
    return memo[item, name]


def _topological(after: dict):
    """Items in an order where each comes before its successors."""
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(sorted(after))
    g.add_edges_from((x, y) for x in sorted(after) for y in sorted(after[x]))
    return nx.lexicographical_topological_sort(g)


def estimate_ops(asm, steps: list[dict]) -> list[dict]:
    """Single-step operators grouped as the ``operators_group_multi`` rule groups them
    (consecutive identical insertions or onsertions along one direction); the search
    ranks candidates with this, and the final plan takes the rule engine's grouping."""
    out: list[dict] = []
    for op in steps:
        if out and _joins(out[-1], op):
            out[-1] = _joined(out[-1], op)
        else:
            out.append(op)                 # read, never changed, by the costs
    return out


def _joined(prev: dict, op: dict) -> dict:
    """The multi-operator of ``prev`` with ``op`` joining it (see :func:`_joins`)."""
    return dict(prev, kind=f"multi-{op['kind']}", parts=tuple(prev["parts"]) + tuple(op["parts"]))


def _joins(prev: dict, op: dict) -> bool:
    """Whether ``op`` joins the operator ``prev`` before it in a multi-operator."""
    return bool(op["kind"] in ("insert", "onsert") and prev["kind"].endswith(op["kind"])
                and op.get("signature") and op.get("signature") == prev.get("signature")
                and op.get("direction") == prev.get("direction"))


