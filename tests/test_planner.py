"""The planner: plans that honour every rule (checked by replaying them with the modeler,
independently of the planner), fixtures, subassembly splits three ways, the schema."""

import json
import math
import os
import pty
import select
import subprocess
import sys
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import trimesh

from archimedes.model import library_names, load_assembly
from archimedes.model.csg import arrays_to_manifold
from archimedes.modeler import ManifoldModeler
from archimedes.expert import load_params
from archimedes.planner import PlanningError, plan_assembly, validate

PINS = ["pin_1", "pin_2", "pin_3", "pin_4"]


@pytest.fixture(scope="module")
def wheel_plan():
    asm = load_assembly("pattern_wheel")
    return asm, plan_assembly(asm, budget=120)


def replay(asm, plan):
    """Check a plan with the modeler alone: every moving part travels into place without
    cutting into anything already there; no part stands free and slender (the paper's
    height/diameter rule, re-derived here); the pins are in before the weld; the weld's
    spots can be seen from above by the laser."""
    m = ManifoldModeler(asm)
    placed: list[str] = []
    up = np.array(plan["orientation"]["up"])
    for step in plan["steps"]:
        if step["operator"] == "weld":
            weld = next(w for w in asm.welds if w.name == step["weld"]["name"])
            a, b = weld.parts
            through = [p for p in asm.names if p in placed and p not in (a, b)
                       and any(c.kind == "cylindrical" for c in m.contacts(p, a))
                       and any(c.kind == "cylindrical" for c in m.contacts(p, b))]
            assert set(PINS) <= set(through), "the pins must be in before the weld"
            cone = [np.array(weld.approach)] + [
                np.array([math.sin(t) * math.cos(f), math.sin(t) * math.sin(f), math.cos(t)])
                for t in (0.25, 0.5) for f in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
            seen = np.array(m.visibility(weld.points, cone, placed))
            assert seen.any(axis=1).all(), "the laser must reach every spot"
            continue
        travel = -np.array(step["direction"])          # back out along the approach
        for p in step["moving"]:
            for q in placed:
                assert not m.collides_along(p, q, travel), (p, "hits", q)
        placed += step["moving"]
        for p in step["moving"]:
            fits = [q for q in placed if q != p and any(
                c.kind == "cylindrical" and abs(np.dot(c.axis, up)) > 0.9 for c in m.contacts(p, q))]
            if not fits:
                v = asm.parts[p].design_vertices
                h = np.ptp(v @ up)
                w = min(np.ptp(v[:, 0]), np.ptp(v[:, 1]))
                assert h / w <= 1.5, f"{p} stands free and slender"
    assert sorted(placed) == sorted(asm.names)


def test_pattern_wheel_plan_honours_every_rule(wheel_plan):
    asm, result = wheel_plan
    plan = result.to_data()
    validate(plan)
    replay(asm, plan)
    ops = [s["operator"] for s in plan["steps"]]
    assert ops.count("weld") == 1 and "multi-insert" in ops and "multi-onsert" in ops


def test_pattern_wheel_needs_a_nest_plate_and_gets_one(wheel_plan, tmp_path, run_cli):
    asm, result = wheel_plan
    (nest,) = result.fixtures
    assert nest.kind == "nest" and set(dict(nest.pockets)) == set(PINS)
    assert all(d == pytest.approx(0.8 + 0.3) for d in dict(nest.pockets).values())
    solid = arrays_to_manifold(nest.vertices, nest.faces)
    for p in asm.names:                      # the fixture cuts into no part
        assert (solid ^ asm.parts[p].solid).volume() < 1e-3
    code, out, err = run_cli("plan", "pattern_wheel", "--budget", "20", "--out", tmp_path / "plan.yaml")
    assert code == 0, err
    mesh = trimesh.load(tmp_path / "nest_plate.stl")
    assert mesh.is_watertight and mesh.volume > 100
    assert "nest_plate.stl" in (tmp_path / "plan.yaml").read_text()


def test_fixture_stl_files_are_the_bytes_trimesh_writes(wheel_plan):
    """The fixtures' STL writer (numpy, so that planning never imports trimesh) writes
    what trimesh's export does, a triangle with no area included (its normal is 0)."""
    from archimedes.planner.fixtures import binary_stl

    (nest,) = wheel_plan[1].fixtures
    v = np.vstack([nest.vertices, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]])
    f = np.vstack([nest.faces, [[len(v) - 3, len(v) - 2, len(v) - 1]]])
    assert binary_stl(v, f) == trimesh.Trimesh(v, f, process=False).export(file_type="stl")
    back = trimesh.load_mesh(trimesh.util.wrap_as_stream(binary_stl(nest.vertices, nest.faces)), file_type="stl")
    assert back.is_watertight and back.volume == pytest.approx(nest.volume_mm3, rel=1e-4)


def test_fixtures_cost_more_than_reorderings(wheel_plan):
    _, result = wheel_plan
    cost = result.cost
    assert cost["weights"]["weight_fixture"] > cost["weights"]["weight_inversion"]
    assert cost["total"] >= cost["makespan_s"] + cost["weights"]["weight_fixture"]


def test_the_optimised_plan_is_cheaper_than_the_first_feasible(wheel_plan):
    _, result = wheel_plan
    s = result.search
    assert s["best_cost"] < s["first_feasible_cost"]
    assert s["improvement"] == pytest.approx(s["first_feasible_cost"] - s["best_cost"])
    # the weld moves after the cogs: one tool change fewer
    assert s["sequence"].index("weld:disk_weld") > s["sequence"].index("cog_4")
    assert s["first_sequence"].index("weld:disk_weld") < s["first_sequence"].index("cog_1")


def test_the_bound_kept_along_the_search_path_is_the_bound_worked_out_afresh():
    """The bound tallies the cost so far one operator at a time along the search's path
    (issue 21), and the items to come by their kinds: walking a path forth and back, with
    turns, identical pins that group and an operator replaced at the root, with and
    without chains of tools, it is at every prefix, to the bit, what a fresh memo works
    out from the whole prefix and every item to come, and the plan so far is what plan_cost makes
    of the operators as estimate_ops groups them."""
    import random

    from archimedes.planner.cost import estimate_ops, least_cost, plan_cost, so_far

    asm = load_assembly("pattern_wheel")
    params = load_params()
    pins = [p for p in asm.names if p.startswith("pin_")]
    kinds = {p: ("insert" if p in pins else "place") for p in asm.names}
    pool = [{"kind": kinds[p], "parts": (p,), "signature": asm.parts[p].signature, "direction": (0.0, 0.0, -1.0),
             "orientation": "+z"} for p in asm.names]
    pool += [{"kind": "reorient", "parts": ("base_disk",), "orientation": up} for up in ("-z", "+x")]
    pool += [{"kind": "weld", "parts": ("base_disk", "top_disk"), "surfaces": ("a", "b"), "orientation": "+z"}]
    pin_ops = [op for op in pool if op["parts"][0] in pins]
    rng = random.Random(3)
    # a precedence order for the chains of tools (each part before some that follow it)
    order = list(asm.names)
    rng.shuffle(order)
    dag = {x: frozenset(y for y in order[i + 1:] if rng.random() < 0.3) for i, x in enumerate(order)}
    grouped = 0
    for orientation, after in (("+z", None), ("-z", None), ("+z", dag)):
        memo, ops = {}, []
        for _ in range(400):
            move = rng.random()
            if ops and move < 0.3:
                ops.pop()
            elif ops and move < 0.35:
                ops[0] = dict(rng.choice(pool))                 # a new operator at the root
            else:
                ops.append(dict(rng.choice(pin_ops if rng.random() < 0.4 else pool)))
            remaining = [p for p in asm.names if not any(p in op["parts"] for op in ops)]
            kept = least_cost(asm, list(ops), remaining, orientation, (), params, memo, after)
            assert kept == least_cost(asm, list(ops), remaining, orientation, (), params, {}, after), ops
            # the plan so far, as plan_cost costs the operators estimate_ops groups
            grouping = estimate_ops(asm, ops)
            last = next((op for op in reversed(grouping) if op["kind"] != "reorient"), None)
            tools = plan_cost(asm, grouping, orientation, (), params)["tools"]
            assert so_far(asm, list(ops), orientation, (), params, memo) == (
                plan_cost(asm, grouping, orientation, (), params)["total"], tools[-1] if tools else None,
                last["signature"] if last and last["kind"].endswith(("insert", "onsert")) else None,
                grouping[-1].get("orientation", orientation) if grouping else orientation,
                len(grouping) == 1 and grouping[0]["kind"] != "reorient"), ops
            grouped += len(estimate_ops(asm, ops)) < len(ops)
    assert grouped > 100                                  # the paths had pins in a row


@pytest.mark.parametrize("name", ["tall_stack", "bracket"])
def test_the_bound_cuts_the_search_but_never_a_cheaper_plan(name, monkeypatch):
    """Branch and bound (issue 21): an exhaustive search finds the same cheapest plan
    whether or not prefixes that cannot beat it are cut, in fewer steps."""
    from archimedes.planner import planning

    budget = 100_000                                  # both searches run to the end
    bounded = plan_assembly(load_assembly(name), budget=budget).search
    monkeypatch.setattr(planning, "least_cost", lambda *_: None)
    unbounded = plan_assembly(load_assembly(name), budget=budget).search
    assert bounded["exhaustive"] and unbounded["exhaustive"]
    assert bounded["best_cost"] == unbounded["best_cost"]
    assert bounded["sequence"] == unbounded["sequence"]
    assert bounded["nodes"] < unbounded["nodes"]


# three identical pins and a thicker post through a plate, all standing on a base: the
# pins go in in any order, before the plate or after it
PINS_AND_POST = """
  - {name: base, shape: {stepped_cylinder: [[30, 2]]}}
  - {name: plate, shape: {stepped_cylinder: [[30, 2]], holes: [{diameter: 2.04, at: [8, 0]},
      {diameter: 2.04, at: [-4, 6.9282]}, {diameter: 2.04, at: [-4, -6.9282]}, {diameter: 3.04, at: [0, 0]}]},
     pose: {translate: [0, 0, 2]}}
  - {name: pin_a, shape: {stepped_cylinder: [[2.0, 4]]}, pose: {translate: [8, 0, 2]}}
  - {name: pin_b, shape: {stepped_cylinder: [[2.0, 4]]}, pose: {translate: [-4, 6.9282, 2]}}
  - {name: pin_c, shape: {stepped_cylinder: [[2.0, 4]]}, pose: {translate: [-4, -6.9282, 2]}}
  - {name: post, shape: {stepped_cylinder: [[3.0, 4]]}, pose: {translate: [0, 0, 2]}}
"""


def test_interchangeable_parts_cut_the_search_but_never_a_cheaper_plan(write, monkeypatch):
    """Interchangeable parts (issue 21): one of them is tried as the next step for all,
    and a search state counts them rather than naming them, so a permutation of their
    names is not searched again. Searches that run to the end find the same cheapest
    plan with them and with every part its own, in fewer steps."""
    from archimedes.planner.search import Controller

    path = write("pins/assembly.yaml", "units: mm\nparts:" + PINS_AND_POST)
    counted = plan_assembly(load_assembly(path), budget=100_000).search
    monkeypatch.setattr(Controller, "_interchangeable", lambda self, item, alike: item)
    named = plan_assembly(load_assembly(path), budget=100_000).search
    assert counted["exhaustive"] and named["exhaustive"]
    assert (counted["best_cost"], counted["sequence"]) == (named["best_cost"], named["sequence"])
    assert counted["nodes"] < named["nodes"]


@pytest.mark.parametrize("name", ["shaft_housing", "stack_12"])
def test_no_fit_is_worked_out_along_a_way_the_mate_blocks(name, monkeypatch):
    """The state facts' fits (issue 21): a part its mate blocks along a direction is in
    no sliding fit with it along that direction, so the search does not ask the modeler;
    and the modeler, asked afterwards, finds no fit there either."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.planner.planning import _controller

    asm = assembly_from_spec(FAMILIES["stack"](12), name) if name == "stack_12" else load_assembly(name)
    asked = set()
    fit = ManifoldModeler.fit

    def recorded(self, a, b, d):
        asked.add((a, b, tuple(d)))
        return fit(self, a, b, d)

    monkeypatch.setattr(ManifoldModeler, "fit", recorded)
    ctl, rel, modeler = _controller(asm, load_params(), (), (), 150)
    assert ctl.ladder().sequence is not None
    blocked = [key for key in ctl.ev.state._fits if rel.oracle.blocked(*key)]
    assert blocked and not asked.intersection(blocked)
    assert all(fit(modeler, *key) is None for key in blocked)


def test_identical_parts_turned_differently_are_not_interchangeable():
    """A block's top pin and its side pins are the same part with the same place in the
    order, but they come in along different directions: trying one as the next step
    does not stand for trying the others."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.planner.planning import _controller

    asm = assembly_from_spec(FAMILIES["multi"](8), "multi_8")
    ctl, _, _ = _controller(asm, load_params(), (), (), 10)
    alike = ("same signature", frozenset({"block_0"}), frozenset())
    kinds = {side: ctl._interchangeable(f"pin_0_{side}", alike) for side in ("top", "left", "right")}
    assert len(set(kinds.values())) == 3
    assert ctl._interchangeable("pin_1_top", alike) == kinds["top"]


# two identical bars 40 x 4 mm, the second turned 45 degrees about z: across the design
# frame's axes the first is 4 mm wide (the gripper takes it), the second 31 mm (it does not)
TURNED_BARS = {"units": "mm", "parts": [
    {"name": "bar_a", "shape": {"box": [40, 4, 4]}},
    {"name": "bar_b", "shape": {"box": [40, 4, 4]}, "pose": {"translate": [0, 0, 4], "rotate": [0, 0, 45]}}]}


@pytest.mark.parametrize("name", ["pattern_wheel", "gearbox", "stack_12", "turned_bars"])
def test_identical_parts_turned_alike_share_the_grasps_each_one_would_have(name):
    """The grasps are worked out once for identical parts in the same orientation
    (issue 21): they are each part's own, for every part and side up, and so is the
    tool the cost model chooses."""
    from archimedes.model import grasping
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.planner.cost import tool_for

    asm = (assembly_from_spec(FAMILIES["stack"](12), "stack_12") if name == "stack_12" else
           assembly_from_spec(TURNED_BARS, name) if name == "turned_bars" else load_assembly(name))
    params = load_params()
    grasping._SHARED.clear()
    ups = [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)]
    for up in ups:
        for p in asm.names:
            own = grasping._candidates(asm.parts[p], up, params["tools"])
            shared = grasping.candidates(asm.parts[p], up, params["tools"])
            assert [c[0] for c in shared] == [c[0] for c in own], (p, up)
            assert np.allclose([c[1:] for c in shared], [c[1:] for c in own], rtol=1e-9, atol=1e-9), (p, up)
            assert tool_for(asm, p, params, up) == (own[0][0] if own else "vacuum"), (p, up)
    if name in ("pattern_wheel", "stack_12"):      # their pins and cogs, its blocks: worked out once
        assert len(grasping._SHARED) < len(ups) * len(asm.names)
    if name == "turned_bars":
        assert [tool_for(asm, p, params) for p in ("bar_a", "bar_b")] == ["gripper", "vacuum"]


def test_the_bound_counts_the_tool_changes_that_the_order_forces(wheel_plan):
    """The bound's tool changes (issue 21): after the wheel's base disk (vacuum), the
    chain top disk, pins, cogs (gripper), wheel (vacuum), washer (gripper) forces three
    changes, and the welder, off that chain, one more: the four the cheapest plan makes."""
    from archimedes.expert.sequences import item_order
    from archimedes.planner.cost import tool_changes_along
    from archimedes.relations import analyze

    asm, result = wheel_plan
    order = item_order(asm, analyze(asm, ManifoldModeler(asm)))
    after = {x: frozenset(order.successors(x)) for x in order.nodes}
    params = load_params()
    remaining = [x for x in order.nodes if x != "base_disk"]
    tools = {"gripper", "vacuum", "welder"}
    assert tool_changes_along(asm, after, remaining, "+z", "vacuum", tools, params, {}) == 4
    assert result.cost["tool_changes"] == 4
    # with the gripper in hand and only the cogs, wheel and washer to come: two
    assert tool_changes_along(asm, after, ["cog_1", "cog_2", "wheel", "washer"], "+z", "gripper",
                              {"gripper", "vacuum"}, params, {}) == 2


def test_plan_steps_carry_what_the_compiler_needs(wheel_plan):
    _, result = wheel_plan
    plan = result.to_data()
    step = next(s for s in plan["steps"] if s["operator"] == "multi-insert")
    assert step["moving"] == PINS and step["base"] == ["base_disk", "top_disk"]
    assert step["direction"] == [0.0, 0.0, -1.0] and step["fixture"] == "nest_plate"
    assert step["orientation"]["rotation"] == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    assert any("operators_insert" in e for e in step["explanation"])
    weld = next(s for s in plan["steps"] if s["operator"] == "weld")
    assert len(weld["weld"]["surfaces"]) == 4
    # the precedence DAG: the pins before the weld and before the cogs go onto them,
    # the disks before the pins; and it is its own transitive reduction (the kernel)
    idx = {s["operator"] + ":" + ",".join(s["moving"]): s["index"] for s in plan["steps"]}
    dag = nx.DiGraph([tuple(e) for e in plan["precedence"]])
    pins, cogs = idx["multi-insert:" + ",".join(PINS)], idx["multi-onsert:cog_1,cog_2,cog_3,cog_4"]
    assert nx.has_path(dag, pins, weld["index"]) and nx.has_path(dag, pins, cogs)
    assert nx.has_path(dag, idx["place:top_disk"], pins)
    assert set(nx.transitive_reduction(dag).edges) == set(dag.edges)
    assert plan["subassemblies"]["children"][0]["parts"] == ["base_disk", "top_disk"]


def test_plans_are_deterministic(tmp_path):
    """Byte-identical across processes with different string hashing (a set's order
    must never reach the plan)."""
    for seed in ("1", "2"):
        subprocess.run([sys.executable, "-m", "archimedes.cli", "plan", "tall_stack", "--budget", "10", "--no-cache",
                        "--out", str(tmp_path / f"{seed}.json")], check=True, capture_output=True,
                       env=dict(os.environ, PYTHONHASHSEED=seed))
    assert (tmp_path / "1.json").read_bytes() == (tmp_path / "2.json").read_bytes()
    validate(json.loads((tmp_path / "1.json").read_text()))


def test_subassembly_case_by_automatic_discovery():
    asm = load_assembly("two_handed")
    plan = plan_assembly(asm, budget=10).to_data()
    validate(plan)
    join = plan["steps"][-1]
    assert join["operator"] == "join"
    assert {frozenset(join["moving"]), frozenset(join["base"])} == {
        frozenset({"channel_a", "pin_a"}), frozenset({"channel_b", "pin_b"})}
    assert plan["cost"]["inversions"] >= 1          # the base half is turned for the join
    assert len(plan["subassemblies"]["children"]) == 2


def test_subassembly_case_by_split_flag(run_cli):
    code, out, err = run_cli("plan", "two_handed", "--no-discovery", "--split", "channel_b,pin_b",
                             "--budget", "10")
    assert code == 0, err and "join" in out
    code, out, err = run_cli("plan", "two_handed", "--no-discovery", "--budget", "10")
    assert code == 3 and "cannot be taken apart one part at a time" in err and "--split" in err


def test_bad_splits_are_refused(run_cli, tmp_path):
    code, _, err = run_cli("plan", "two_handed", "--split", "channel_a,pin_z")
    assert code == 2 and "unknown part 'pin_z'" in err
    code, _, err = run_cli("plan", "two_handed", "--split", "channel_a,pin_a,channel_b,pin_b")
    assert code == 2 and "both subassemblies need at least one part" in err
    answers = tmp_path / "answers.yaml"
    answers.write_text("split: [channel_a, pin_a]\n")
    code, out, err = run_cli("plan", "two_handed", "--no-discovery", "--answers", answers, "--budget", "5")
    assert code == 0, err


def test_subassembly_case_at_the_interactive_prompt(tmp_path):
    """The operator answers at a real terminal (a pty): a wrong answer first, then the split."""
    out = tmp_path / "plan.json"
    pid, fd = pty.fork()
    if pid == 0:
        os.execv(sys.executable, [sys.executable, "-m", "archimedes", "plan", "two_handed",
                                  "--interactive", "--no-discovery", "--budget", "5", "--out", str(out)])
    text, answered = b"", 0
    while True:
        r, _, _ = select.select([fd], [], [], 120)
        if not r:
            break
        try:
            chunk = os.read(fd, 4096)
        except OSError:
            break
        if not chunk:
            break
        text += chunk
        if text.count(b"or q to stop:") > answered:
            os.write(fd, b"9\n" if answered == 0 else b"3-4\n")
            answered += 1
    _, status = os.waitpid(pid, 0)
    screen = text.decode(errors="replace")
    assert "1  channel_a" in screen and "not understood" in screen
    assert os.waitstatus_to_exitcode(status) == 0, screen
    plan = json.loads(out.read_text())
    assert plan["search"]["split"] == [["channel_a", "pin_a"], ["channel_b", "pin_b"]] or \
        plan["search"]["split"] == [["channel_b", "pin_b"], ["channel_a", "pin_a"]]


def test_interactive_without_a_terminal_never_waits(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "archimedes", "plan", "two_handed", "--interactive",
                           "--no-discovery"], capture_output=True, text=True, stdin=subprocess.DEVNULL,
                          timeout=120)
    assert proc.returncode == 2 and "needs a terminal" in proc.stderr


def test_the_interlocked_case_fails_with_a_reason():
    with pytest.raises(PlanningError) as info:
        plan_assembly(load_assembly("chain_links"))
    assert "interlocked" in str(info.value) and "link_1" in str(info.value)


def test_every_library_entry_plans_or_fails_with_a_named_reason(run_cli, tmp_path):
    outcomes = {}
    for name in library_names():
        code, out, err = run_cli("plan", name, "--budget", "5", "--out", tmp_path / name / "plan.json")
        outcomes[name] = code
        if code == 0:
            validate(json.loads((tmp_path / name / "plan.json").read_text()))
        else:
            assert code == 3 and err.startswith("archimedes: ") and "no plan:" in err, err
            assert not (tmp_path / name / "plan.json").exists()
    assert outcomes["pattern_wheel"] == 0 and outcomes["tall_stack"] == 0
    assert outcomes["two_handed"] == 0 and outcomes["chain_links"] == 3
    assert outcomes["gearbox"] == 0         # by turning the work between steps


def test_a_plan_that_breaks_the_schema_is_named(wheel_plan):
    from archimedes.errors import InputError

    bad = wheel_plan[1].to_data()
    bad["steps"][0]["operator"] = "hammer"
    with pytest.raises(InputError, match="steps/0/operator"):
        validate(bad)


def test_a_part_that_would_topple_gets_a_cradle(write, tmp_path, run_cli):
    path = write("pin/assembly.yaml", """
        units: mm
        parts:
          - {name: dowel, category: pin, shape: {stepped_cylinder: [[3.0, 12.0]]}}
    """)
    code, out, err = run_cli("plan", path, "--budget", "5", "--out", tmp_path / "out" / "plan.json")
    assert code == 0, err
    plan = json.loads((tmp_path / "out" / "plan.json").read_text())
    (fx,) = plan["fixtures"]
    assert fx["kind"] == "cradle" and fx["holds"] == ["dowel"]
    assert plan["steps"][0]["fixture"] == fx["name"]
    sleeve = trimesh.load(tmp_path / "out" / fx["stl"])
    assert sleeve.is_watertight
    assert sleeve.bounds[1][2] == pytest.approx(6.0)            # half the dowel's height
    from archimedes.planner.fixtures import CLEARANCE, design_cradle

    asm = load_assembly(path)
    cradle = design_cradle(asm, "dowel", (0.0, 0.0, 1.0), 0.0)
    # the sleeve clears the dowel all round by the clearance (less the facets' sagitta)
    assert asm.parts["dowel"].solid.min_gap(cradle.solid(), 1.0) == pytest.approx(CLEARANCE, abs=0.02)


def test_a_part_on_a_rounded_underside_gets_a_seat_in_its_cradle():
    """00768's socket stands on two legs curved underneath: it touches the table along a
    line, and rocked 1.2 deg in a plain sleeve. 00537's stands on a flat foot."""
    from pathlib import Path

    from archimedes.planner.fixtures import CLEARANCE, design_cradle

    data = Path(__file__).parent / "data" / "realcad"
    rocker = load_assembly(str(data / "00768.glb"))
    seated = design_cradle(rocker, "socket", (0.0, 0.0, 1.0), 0.0).solid()
    assert (seated ^ rocker.parts["socket"].solid).volume() < 1e-6     # it cuts into nothing
    assert rocker.parts["socket"].solid.min_gap(seated, 1.0) < 1e-3    # and holds the part from below
    footed = load_assembly(str(data / "00537.glb"))
    sleeve = design_cradle(footed, "socket", (0.0, 0.0, 1.0), 0.0).solid()
    assert footed.parts["socket"].solid.min_gap(sleeve, 1.0) == pytest.approx(CLEARANCE, abs=0.05)


@pytest.mark.parametrize("name", ["pattern_wheel", "shaft_housing", "gearbox", "automate_00255", "automate_00014"])
def test_a_cradle_is_the_first_sleeve_that_cuts_into_nothing(name):
    """A cradle's design (issue 21) rejects at once a part whose lowest sleeve cuts into
    another part, since every taller sleeve holds the lowest: for every part of these
    models, upright on the table, it gives what trying each sleeve from the tallest down
    gives (the real pairs' sockets get one; the wheel's cogs, whose sleeves rise from
    the table through the disks they stand on, none)."""
    import manifold3d as mf

    from archimedes.model.csg import manifold_to_arrays
    from archimedes.modeler.seat import seat
    from archimedes.planner import fixtures as fx

    asm = load_assembly(name)
    up = (0.0, 0.0, 1.0)
    table = min(float(p.design_vertices[:, 2].min()) for p in asm.parts.values())

    def tried_in_turn(part):
        to = fx._to_frame(up)
        s = fx._apply(asm.parts[part].solid, to)
        lo, hi = s.bounding_box()[2], s.bounding_box()[5]
        sil = s.project()
        ring = sil.offset(fx.CLEARANCE + fx.WALL, mf.JoinType.Round) - sil.offset(fx.CLEARANCE, mf.JoinType.Round)
        for share in (0.5, 0.3, 0.15):
            height = max(share * (hi - lo), min(fx.MIN_CRADLE_MM, hi - lo)) + (lo - table)
            if height <= 0:
                return None
            solid = fx._apply(mf.Manifold.extrude(ring, height).translate((0, 0, table)) + seat(s, table, height),
                              np.linalg.inv(to))
            if all(fx._apart(solid, asm.parts[o].solid) or (solid ^ asm.parts[o].solid).volume() <= 1e-3
                   for o in asm.names):
                return manifold_to_arrays(solid)
        return None

    designed = []
    for part in asm.names:
        got, want = fx._design_cradle(asm, part, up, table, None), tried_in_turn(part)
        assert (got is None) == (want is None), part
        if got is not None:
            designed.append(part)
            assert np.array_equal(got.vertices, want[0]) and np.array_equal(got.faces, want[1]), part
    if name.startswith("automate"):
        assert designed
    if name == "pattern_wheel":
        assert not {"cog_1", "cog_2", "cog_3", "cog_4"} & set(designed)


def test_only_the_rules_invert_a_plan():
    """00077's socket topples upright; a rule asks for the inverted sequence and gets it.
    With the invert rules disabled the controller never inverts: it designs a cradle."""
    asm = load_assembly("automate_00077")
    plan = plan_assembly(asm)
    assert plan.orientation.name == "inverted"
    assert "inverted, as the reorder rules asked: socket topples upright" in plan.explanation
    invert_rules = ("reorder_invert_for_support", "reorder_invert_for_entry", "reorder_invert_for_toppling")
    upright = plan_assembly(asm, disabled=invert_rules)
    assert upright.orientation.name == "upright"
    assert [fx.kind for fx in upright.fixtures] == ["cradle"]


def test_the_planner_asks_the_workcell_which_way_a_part_can_come_in():
    """A pin in a hole drilled 20 deg off vertical can only go in along it. The SCARA moves
    parts straight down (robot.approach_cone_deg 0), so there is no plan; the planner
    used to accept any approach within 26 deg of vertical, and the compiler then
    refused the step."""
    path = Path(__file__).parent / "data" / "tilted_pin" / "assembly.yaml"
    from archimedes.pipeline import plan_assembly as plan_for_cell

    with pytest.raises(PlanningError, match="pin cannot come in from above"):
        plan_for_cell(load_assembly(path), discovery=False)


def test_the_gearbox_is_planned_by_turning_the_work_between_steps():
    """The shafts go in from the back (+x), the bearings, gears and cover from the open
    side (-x); the SCARA only moves straight down. The housing is placed -x up (on a nest
    for the shafts' ends) for the shafts, then the work is turned x up for the rest, onto
    a nest of that orientation, and every step comes straight down in the cell."""
    asm = load_assembly("gearbox")
    plan = plan_assembly(asm)
    assert plan.orientation.name == plan.steps[0].orientation.name == "-x up"
    turns = [s for s in plan.steps if s.reorient]
    assert [(s.reorient.start, s.reorient.to) for s in turns] == [("-x up", "x up")]
    assert plan.cost["reorientations"] == 1 and plan.cost["inversions"] == 0
    assert {tuple(s.direction) for s in plan.steps} == {(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)}
    for s in plan.steps:
        down = np.asarray(s.orientation.rotation) @ np.asarray(s.direction)
        assert np.allclose(down, (0.0, 0.0, -1.0)), (s.index, down)
    assert max(s.index for s in plan.steps if "input_shaft" in s.moving) < min(
        s.index for s in plan.steps if "input_bearing" in s.moving)
    # the turn is onto the fixture of its orientation, and its rotation takes the old
    # world_from_design to the new one
    for s in turns:
        fx = next(f for f in plan.fixtures if f.name == s.reorient.fixture)
        assert np.allclose(fx.up, s.orientation.up)
        before = next(t for t in plan.steps if t.index == s.index - 1).orientation.rotation
        assert np.allclose(np.asarray(s.reorient.rotation) @ np.asarray(before), s.orientation.rotation)
    # turned head down, the shafts stand on the floors of the x-up nest: nothing else holds them
    assert set(next(f for f in plan.fixtures if f.up == (1.0, 0.0, 0.0)).floors) == {"input_shaft", "output_shaft"}
    assert any(e.startswith("the base placed -x up") for e in plan.explanation)
    assert any("turned x up before step 3 (input_bearing)" in e for e in plan.explanation)
    again = type(plan).from_data(plan.to_data(), plan.source)
    assert again.steps == plan.steps
    # the turn is the rules' to ask for
    with pytest.raises(PlanningError, match="cannot come in from above"):
        plan_assembly(asm, disabled=("reorder_turn_for_entry",), discovery=False)


def test_a_turned_work_is_judged_again_for_support_and_toppling():
    """Turned x up, the housing rests on its back wall and the shafts' heads reach 3 mm
    below it: the support-surface rule refuses the turn on the bare station."""
    from archimedes.expert.evaluate import Evaluator
    from archimedes.relations import analyze

    asm = load_assembly("gearbox")
    m = ManifoldModeler(asm)
    ev = Evaluator(asm, analyze(asm, m), m)
    turned = ev.check_turn(["housing", "input_shaft", "output_shaft"], "+x")
    assert {(f["kind"], f["part"]) for f in turned.infeasible} == {
        ("support_surface", "input_shaft"), ("support_surface", "output_shaft")}
    assert ev.check_turn(["housing"], "+x").feasible


def test_a_shaft_through_a_housing_is_planned_in_two_directions():
    """The gear drops in from above; the shaft can only travel along x, so the work is
    turned x up for it and its collar, onto a nest whose pocket floor the shaft's far
    end stands on. The nest designed for the turn not made is not kept."""
    plan = plan_assembly(load_assembly("shaft_housing"))
    assert [s.moving for s in plan.steps] == [("housing",), ("gear",), ("shaft",), ("collar_a",)]
    assert {tuple(s.direction) for s in plan.steps} == {(0.0, 0.0, -1.0), (-1.0, 0.0, 0.0)}
    assert [s.index for s in plan.steps if s.reorient] == [2]
    assert [(f.name, f.floors) for f in plan.fixtures] == [("nest_plate_px", ("shaft",))]
    assert plan.cost["fixtures"] == 1 and plan.search["best_cost"] == plan.cost["total"]


def test_a_cell_without_a_flipper_never_turns_the_work(tmp_path):
    """The planner asks the workcell whether it can turn the work: without a flipper the
    gearbox, which needs a turn, has no plan."""
    import re

    from archimedes.pipeline import plan_assembly as plan_for_cell
    from archimedes.resources import data_dir

    text = (data_dir("knowledge_base") / "workcell.yaml").read_text()
    cell = tmp_path / "no_flipper.yaml"
    cell.write_text(re.sub(r"\n  flipper: \{[^\n]*\}", "", text))
    assert "flipper:" not in cell.read_text()
    with pytest.raises(PlanningError, match="cannot come in from above"):
        plan_for_cell(load_assembly("gearbox"), workcell=cell, discovery=False)


def test_the_benchs_multi_family_plans_in_both_cells():
    """A row of blocks pinned from the top and both sides. Each block stands on the
    table apart from the base, so the disassembly keeps it until its pins are out (it
    used to slide a block off its last pin, which left the pin floating first in the
    assembly order), and the row runs along y, so no side pin's way out meets the next
    block. The SCARA turns the work for the side pins; the six-axis arm pushes them in
    from the side with each block in a cradle."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.pipeline import plan_assembly as plan_for_cell
    from archimedes.relations import analyze

    asm = assembly_from_spec(FAMILIES["multi"](8), "multi_8")
    rel = analyze(asm, ManifoldModeler(asm))
    for k in (0, 1):                        # each block before its pins
        assert all(nx.has_path(rel.precedence, f"block_{k}", f"pin_{k}_{side}") for side in ("top", "left", "right"))
    scara = plan_for_cell(asm, discovery=False)
    assert scara.cost["reorientations"] >= 2
    arm = plan_for_cell(asm, workcell="ur5e_cell", discovery=False)
    assert arm.cost["reorientations"] == 0
    assert sorted(f.name for f in arm.fixtures) == ["cradle_block_0", "cradle_block_1"]


def test_a_plan_checked_when_made_is_not_checked_again_unless_changed(tmp_path, monkeypatch):
    """Writing the planner's plan does not check it against the schema a second time
    (issue 21: seconds on 1000 parts), but a plan changed since its check is checked,
    and refused, before anything is written."""
    from archimedes.errors import InputError
    from archimedes.planner import plan as plan_module

    plan = plan_assembly(load_assembly("plug_socket"))
    checks = []
    real = plan_module.validate
    monkeypatch.setattr(plan_module, "validate", lambda data, where="plan": checks.append(1) or real(data, where))
    plan.to_file(tmp_path / "plan.yaml")
    assert checks == [] and (tmp_path / "plan.yaml").is_file()
    plan.cost["total"] = "cheap"                     # changed in place, past the check
    with pytest.raises(InputError, match="cost/total"):
        plan.to_file(tmp_path / "changed.yaml")
    assert checks == [1] and not (tmp_path / "changed.yaml").exists()
