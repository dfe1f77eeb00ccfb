"""Relations deduced from geometry: contacts, blocking, precedence, kernel, orders."""

import itertools
import json
import math

import networkx as nx
import numpy as np
import pytest

from archimedes.model import load_assembly
from archimedes.model.generate import pin_stack
from archimedes.modeler import ManifoldModeler
from archimedes.relations import analyze, linear_extensions
from archimedes.relations.exploded import exploded_offsets

UP, DOWN = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)


def relations(name_or_asm):
    asm = load_assembly(name_or_asm) if isinstance(name_or_asm, str) else name_or_asm
    return asm, analyze(asm, ManifoldModeler(asm))


@pytest.fixture(scope="module")
def wheel():
    return relations("pattern_wheel")


def test_pattern_wheel_kernel_edge_by_edge(wheel):
    """The minimal constraints, derived by hand from the drawing:
    the top disk rests on the base disk; cogs and the arbor's collar rest on the top
    disk; the wheel rests on the collar and covers the pins and cogs; the washer rests on
    the wheel. The pins slide through both disks and constrain nothing below them."""
    _, rel = wheel
    expected = {("base_disk", "top_disk"), ("top_disk", "arbor"), ("arbor", "wheel"),
                ("wheel", "washer")}
    for i in range(1, 5):
        expected |= {("top_disk", f"cog_{i}"), (f"cog_{i}", "wheel"), (f"pin_{i}", "wheel")}
    assert set(rel.kernel.edges) == expected
    assert rel.unidirectional and rel.feasible
    assert all(d == UP for p, d in rel.removal_direction.items() if d is not None)


def test_pattern_wheel_contact_graph(wheel):
    _, rel = wheel
    g = rel.contacts
    fit = [c for c in g.edges["pin_1", "base_disk"]["contacts"] if c.kind == "cylindrical"]
    assert fit and fit[0].axis == pytest.approx(UP) and fit[0].radius == pytest.approx(0.75, abs=0.01)
    planar = [c for c in g.edges["top_disk", "base_disk"]["contacts"] if c.kind == "planar"]
    assert planar and abs(planar[0].normal[2]) == pytest.approx(1.0)
    assert not g.has_edge("pin_1", "pin_2")
    assert nx.is_connected(g)


def test_blocking_graphs_are_exact_collisions(wheel):
    asm, rel = wheel
    m = ManifoldModeler(asm)
    for d, g in rel.blocking.items():
        for a, b in g.edges:
            assert m.collides_along(a, b, d), (a, b, d)
    # a pin is free along its axis and blocked sideways
    assert rel.removable("pin_1", {"pin_1", "base_disk", "top_disk"}, UP)
    assert rel.removable("pin_1", {"pin_1", "base_disk", "top_disk"}, DOWN)
    assert not rel.removable("pin_1", {"pin_1", "base_disk"}, (1.0, 0.0, 0.0))
    assert rel.free_directions("pin_1", {"pin_1", "base_disk", "top_disk"}) == [UP, DOWN]


@pytest.mark.parametrize("n", [2, 3, 4, 7, 12, 200])
def test_generated_pin_stacks_give_the_expected_kernel(n):
    asm = pin_stack(n)
    _, rel = relations(asm)
    expected = {(f"disk_{k}", f"disk_{k + 1}") for k in range(1, n)}
    expected |= {(f"disk_{k}", f"pin_{k + 1}") for k in range(1, n - 1)}
    expected |= {(f"pin_{k}", f"disk_{k + 2}") for k in range(1, n - 1)}
    assert set(rel.kernel.edges) == expected
    assert rel.kernel.number_of_edges() == 3 * n - 5
    if n == 200:
        # the broad phase and the silhouette shortcuts leave few exact tests per part
        assert rel.exact_tests < 12 * len(asm.parts)


def test_gearbox_side_cover_direction_comes_from_the_geometry():
    _, rel = relations("gearbox")
    assert not rel.unidirectional
    assert rel.removal_direction["side_cover"] == (1.0, 0.0, 0.0)
    assert rel.removal_direction["input_shaft"] == (-1.0, 0.0, 0.0)   # out of the back
    assert rel.removal_direction["input_gear"] == (1.0, 0.0, 0.0)
    assert rel.removal_direction["housing"] is None                  # the base
    assert ("input_gear", "side_cover") in rel.kernel.edges


# a pin in a blind hole of a block, open to -x, with two plates standing in its way out:
# the near plate covers the pin but leaves upwards, so it cannot stand for the far one
SIDE_EXIT = {"units": "mm", "parts": [
    {"name": "block", "shape": {"box": [20, 20, 20], "holes": [
        {"diameter": 2.04, "at": [-10, 0, 10], "axis": [1, 0, 0], "depth": 8}]}},
    {"name": "pin", "category": "pin", "shape": {"stepped_cylinder": [[2.0, 12.0]]},
     "pose": {"translate": [-14, 0, 10], "rotate": [0, 90, 0]}},
    {"name": "near", "shape": {"box": [4, 10, 20]}, "pose": {"translate": [-20, 0, 0]}},
    {"name": "far", "shape": {"box": [4, 10, 20]}, "pose": {"translate": [-30, 0, 0]}}]}


@pytest.mark.parametrize("name", ["gearbox", "multi_48", "side_exit"])
def test_multi_direction_precedence_keeps_every_blocker_in_its_closure(name):
    """Pruned blockers (beyond a covering blocker that leaves the same way) are implied:
    the closure is that of every part's full blocker set along its own direction."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec

    spec = {"multi_48": FAMILIES["multi"](48), "side_exit": SIDE_EXIT}.get(name)
    asm = load_assembly(name) if spec is None else assembly_from_spec(spec, name)
    rel = analyze(asm, ManifoldModeler(asm))
    assert not rel.unidirectional
    full = nx.DiGraph()
    full.add_nodes_from(asm.names)
    first = rel.directions[0]
    for a, d in rel.removal_direction.items():
        full.add_edges_from((a, b) for b in rel.oracle.blockers(a, first if d is None else d))
    assert set(rel.precedence.edges) <= set(full.edges)
    assert set(nx.transitive_closure_dag(rel.precedence).edges) == set(nx.transitive_closure_dag(full).edges)
    if name == "multi_48":
        # the blocks stand apart in a row along y: each comes before its own three pins,
        # and nothing else orders them
        assert sorted(rel.precedence.edges) == sorted((f"block_{k}", f"pin_{k}_{side}") for k in range(12)
                                                      for side in ("left", "right", "top"))
    if name == "side_exit":
        assert rel.removal_direction["pin"] == (-1.0, 0.0, 0.0)
        assert {("pin", "near"), ("pin", "far")} <= set(rel.precedence.edges)


def test_interlocked_links_are_reported_with_their_names():
    _, rel = relations("chain_links")
    (group,) = rel.groups
    assert group.kind == "interlocked" and set(group.parts) == {"link_1", "link_2"}
    assert "link_1" in group.describe() and "non-translational" in group.describe()


def test_two_handed_case_needs_a_subassembly_split():
    _, rel = relations("two_handed")
    (group,) = rel.groups
    assert group.kind == "subassembly"
    halves = {frozenset(group.split[0]), frozenset(group.split[1])}
    assert halves == {frozenset({"channel_a", "pin_a"}), frozenset({"channel_b", "pin_b"})}
    assert abs(group.direction[0]) == 1.0
    # and indeed no single part can leave the full assembly in any candidate direction
    every = set(rel.contacts.nodes)
    assert not any(rel.removable(p, every, d) for p in every for d in rel.directions)


def test_relations_on_a_glb_scene_come_from_the_meshes():
    asm = load_assembly("plug_socket")
    raw = load_assembly(asm.source.replace("assembly.yaml", "plug_socket.glb"))
    _, rel = relations(raw)
    assert rel.removal_direction["plug"] == UP
    assert rel.free_distance("plug", UP) == math.inf
    assert rel.free_distance("plug", (1.0, 0.0, 0.0)) == pytest.approx(0.02, abs=1e-5)
    assert rel.free_distance("plug", DOWN) == pytest.approx(0.0, abs=1e-6)


def test_candidate_orders_are_lazy_deterministic_and_feasible(wheel):
    _, rel = wheel
    gen = linear_extensions(rel.precedence, list(reversed(rel.removal_order)))
    first = list(itertools.islice(gen, 50))
    again = list(itertools.islice(linear_extensions(rel.precedence, list(reversed(rel.removal_order))), 50))
    assert first == again and len({tuple(o) for o in first}) == 50
    for order in first:
        pos = {p: i for i, p in enumerate(order)}
        assert all(pos[u] < pos[v] for u, v in rel.precedence.edges)


def test_linear_extensions_of_a_small_order_are_all_of_them():
    g = nx.DiGraph([("a", "c"), ("b", "c"), ("c", "d")])
    g.add_node("e")
    orders = list(linear_extensions(g))
    brute = [p for p in itertools.permutations("abcde")
             if all(p.index(u) < p.index(v) for u, v in g.edges)]
    assert sorted(map(tuple, orders)) == sorted(brute) and len(orders) == len(brute)
    assert orders[0] == ["a", "b", "c", "d", "e"]


def test_linear_extensions_never_materialise_all_orders():
    g = nx.DiGraph()
    g.add_nodes_from(range(60))                  # 60! orders: only a lazy generator copes
    gen = linear_extensions(g)
    assert next(gen) == list(range(60))
    assert next(gen) == list(range(58)) + [59, 58]


def test_exploded_view_levels_follow_the_kernel(wheel):
    asm, rel = wheel
    off = exploded_offsets(asm, rel)
    z = {p: off[p][2] for p in asm.names}
    assert z["base_disk"] == z["top_disk"] == 0.0          # the welded pair is one unit
    for u, v in rel.kernel.edges:
        if {u, v} != {"base_disk", "top_disk"}:
            assert z[u] < z[v], (u, v)
    # nothing in the drawing intersects anything else
    boxes = {p: asm.parts[p].bounds + off[p] for p in asm.names}
    for a, b in itertools.combinations(asm.names, 2):
        if {a, b} <= {"base_disk", "top_disk"}:
            continue
        (la, ha), (lb, hb) = boxes[a], boxes[b]
        assert not (np.all(la < hb - 1e-6) and np.all(lb < ha - 1e-6)), (a, b)


def test_analyze_and_explode_commands(run_cli, tmp_path):
    out = tmp_path / "relations.json"
    code, text, err = run_cli("analyze", "pattern_wheel", "--out", out)
    assert code == 0, err
    assert "kernel 16 edges" in text and "base_disk before top_disk" in text
    data = json.loads(out.read_text())
    assert data["schema"] == "archimedes.relations/1" and len(data["kernel"]) == 16
    for ext in ("png", "glb", "html"):
        code, _, err = run_cli("explode", "pattern_wheel", "--out", tmp_path / f"x.{ext}")
        assert code == 0, err
    code, _, err = run_cli("explode", "chain_links", "--out", tmp_path / "links.png")
    assert code == 2 and "interlocked" in err and "link_1" in err
    assert not (tmp_path / "links.png").exists()


def test_relations_json_is_deterministic(run_cli, tmp_path):
    for name in ("a.json", "b.json"):
        run_cli("analyze", "gearbox", "--no-cache", "--out", tmp_path / name)    # computed each time
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_a_modelers_relations_are_computed_once():
    """The planner and the pipeline's toppling cross-check ask for the same relations."""
    from archimedes.model import load_assembly
    from archimedes.modeler import ManifoldModeler
    from archimedes.relations import analyze

    asm = load_assembly("tall_stack")
    m = ManifoldModeler(asm)
    rel = analyze(asm, m)
    assert analyze(asm, m) is rel
    assert analyze(asm, ManifoldModeler(asm)) is not rel          # another modeler computes its own
    assert analyze(load_assembly("tall_stack"), m) is not rel     # as does another assembly


# --- the content-addressed relations cache (issue 21) -------------------------------------

def test_cached_relations_give_the_same_plan_and_skip_the_stage(tmp_path, monkeypatch, run_cli):
    from archimedes.modeler import geometry, manifold_modeler
    from archimedes.relations import analysis

    monkeypatch.setenv("ARCHIMEDES_CACHE_DIR", str(tmp_path / "cache"))
    code, _, err = run_cli("plan", "pattern_wheel", "--no-cache", "--out", tmp_path / "fresh.yaml")
    assert code == 0, err
    assert not (tmp_path / "cache").exists()                               # --no-cache writes nothing
    code, _, err = run_cli("plan", "pattern_wheel", "--out", tmp_path / "first.yaml")
    assert code == 0, err
    assert len(list((tmp_path / "cache" / "relations").glob("*.json"))) == 1

    assert len(list((tmp_path / "cache" / "interference").glob("*.json"))) == 1
    assert list((tmp_path / "cache" / "fixtures").glob("*.json"))                # the nest plate, cradles tried

    def computed(*_):
        raise AssertionError("the relations were computed again")

    monkeypatch.setattr(analysis, "_analyze", computed)
    # nor are the parts intersected again for the loader's check, nor the fixtures designed
    from archimedes.model import loader
    from archimedes.planner import fixtures

    for owner, name in ((loader, "_interpenetrations"), (fixtures, "_design_nest"), (fixtures, "_design_cradle")):
        def again(*_, name=name):
            raise AssertionError(f"{name} was worked out again")

        monkeypatch.setattr(owner, name, again)
    # nor is the modeler asked again what it told the planner: free distances, fits, rays
    for owner, name in ((geometry, "free_distance"), (geometry, "collides"), (manifold_modeler, "sliding_fit"),
                        (manifold_modeler.ManifoldModeler, "_rays_miss")):
        def asked(*_, name=name):
            raise AssertionError(f"the modeler's {name} was asked again")

        asked.__name__ = name               # the modeler keeps answers by the query's name
        monkeypatch.setattr(owner, name, asked)
    code, _, err = run_cli("plan", "pattern_wheel", "--out", tmp_path / "again.yaml")
    assert code == 0, err
    fresh = (tmp_path / "fresh.yaml").read_bytes()
    assert (tmp_path / "first.yaml").read_bytes() == fresh == (tmp_path / "again.yaml").read_bytes()


def test_one_vertex_or_one_tolerance_misses_the_cache(monkeypatch):
    from archimedes import resources
    from archimedes.model import load_assembly
    from archimedes.modeler import ManifoldModeler
    from archimedes.relations import cache

    asm = load_assembly("tall_stack")
    base = cache.key(asm, ManifoldModeler(asm))
    assert cache.key(load_assembly("tall_stack"), ManifoldModeler(asm)) == base       # the same geometry
    moved = load_assembly("tall_stack")
    part = moved.parts["cap"]
    part.vertices[0, 0] += 1e-6
    part.__dict__.pop("design_vertices", None)
    assert cache.key(moved, ManifoldModeler(moved)) != base
    original = resources.knowledge
    tolerances = dict(original("tolerances"), contact={"gap_mm": 0.051})
    monkeypatch.setattr(resources, "knowledge", lambda name: tolerances if name == "tolerances" else original(name))
    assert cache.key(asm, ManifoldModeler(asm)) != base


def test_a_broken_or_oversized_cache_is_only_a_miss(tmp_path, monkeypatch):
    from archimedes.model import load_assembly
    from archimedes.modeler import ManifoldModeler
    from archimedes.relations import analyze, cache

    monkeypatch.setenv("ARCHIMEDES_CACHE_DIR", str(tmp_path))
    asm = load_assembly("tall_stack")
    rel = analyze(asm, ManifoldModeler(asm))
    entry = next((tmp_path / "relations").glob("*.json"))
    entry.write_text(entry.read_text()[:100])                                   # cut short
    again = analyze(asm, ManifoldModeler(asm))
    assert again.to_data() == rel.to_data() and json.loads(entry.read_text())["schema"] == cache.SCHEMA
    monkeypatch.setattr(cache, "LIMIT_BYTES", 1)                                # nothing fits: trimmed
    other = load_assembly("pattern_wheel")
    analyze(other, ManifoldModeler(other))
    assert len(list((tmp_path / "relations").glob("*.json"))) == 0


def test_an_entry_with_a_broken_answer_teaches_the_modeler_nothing(tmp_path, monkeypatch):
    from archimedes.planner import plan_assembly
    from archimedes.relations import cache

    monkeypatch.setenv("ARCHIMEDES_CACHE_DIR", str(tmp_path))
    asm = load_assembly("tall_stack")
    plan_assembly(asm)                                           # relations and answers cached
    entry = next((tmp_path / "relations").glob("*.json"))
    data = json.loads(entry.read_text())
    assert data["answers"]["along"]
    data["answers"]["poses"].append([["sig", "not hex"], []])    # the last answer cannot be read
    entry.write_text(json.dumps(data))
    fresh = ManifoldModeler(asm)
    assert cache.get(entry.stem, asm, fresh) is None             # a miss
    assert not fresh._local_along and not fresh._poses           # and nothing half learnt


def test_pairs_standing_alike_share_their_verdicts(monkeypatch):
    """The blocking oracle judges a pair of identical parts standing alike once (issue
    21): the relations are the same as when every pair is judged on its own."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.relations import analysis, blocking

    asm = assembly_from_spec(FAMILIES["stack"](40), "stack_40")
    shared = analysis._analyze(asm, ManifoldModeler(asm), blocking.BlockingOracle)
    monkeypatch.setattr(blocking.BlockingOracle, "_alike", lambda self, a, b, d: (a, b, d))
    alone = analysis._analyze(asm, ManifoldModeler(asm), blocking.BlockingOracle)
    assert shared.to_data() == alone.to_data() and shared.exact_tests == alone.exact_tests
    assert 3 * len(shared.oracle._verdicts) < len(alone.oracle._verdicts)


@pytest.mark.parametrize("model", ["stack_40", "pattern_wheel", "gearbox"])
def test_pairs_apart_along_a_direction_share_their_silhouettes_overlap(monkeypatch, model):
    """The silhouettes' overlap along a direction is worked out once for pairs that
    differ only in how far apart they stand along it (issue 21: a tower's disks, one
    over another at every distance): the relations are the same as when every pair's
    silhouettes are intersected on their own, and on the stack far fewer are."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.relations import analysis, blocking

    def make():
        return assembly_from_spec(FAMILIES["stack"](40), model) if model == "stack_40" else load_assembly(model)

    asm = make()
    shared = analysis._analyze(asm, ManifoldModeler(asm), blocking.BlockingOracle)
    across = blocking.BlockingOracle._across
    monkeypatch.setattr(blocking.BlockingOracle, "_across", lambda self, a, b, d: (a, b) + across(self, a, b, d))
    asm = make()
    alone = analysis._analyze(asm, ManifoldModeler(asm), blocking.BlockingOracle)
    assert shared.to_data() == alone.to_data() and shared.exact_tests == alone.exact_tests
    assert len(shared.oracle._common) <= len(alone.oracle._common)
    assert len(shared.oracle._covered) <= len(alone.oracle._covered)
    if model == "stack_40":
        assert 3 * len(shared.oracle._common) < 2 * len(alone.oracle._common)
        assert len(shared.oracle._covered) < len(alone.oracle._covered)


@pytest.mark.parametrize("model", ["stack_60", "pattern_wheel", "gearbox", "automate_00255"])
def test_the_swept_box_candidates_of_every_part_at_once_are_each_part_s_own(monkeypatch, model):
    """The broad phase finds every part's candidates along a direction at once (issue
    21), in chunks of rows: each part's are those of its own swept box, in the same
    order (by their near ends, then their place in the assembly), along every candidate
    direction and a slanted one, with chunks of one row, a few rows, and all."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.relations import blocking
    from archimedes.constants import tol

    asm = assembly_from_spec(FAMILIES["stack"](60), model) if model == "stack_60" else load_assembly(model)

    def own(oracle, a, d):
        _, ext, box = oracle._frame(d)
        i, eps = oracle.index[a], tol.contact
        lo = box[i]
        hit = ((box[:, 0] < lo[2] - eps) & (box[:, 2] > lo[0] + eps) & (box[:, 1] < lo[3] - eps)
               & (box[:, 3] > lo[1] + eps) & (ext[:, 1] > ext[i, 0] + eps))
        hit[i] = False
        idx = np.flatnonzero(hit)
        return tuple(oracle.names[j] for j in idx[np.lexsort((idx, ext[idx, 0]))])

    s = 1 / math.sqrt(3)
    directions = [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                  (0.0, -1.0, 0.0), (s, s, s)]
    n = len(asm.names)
    for pairs in (1, 5 * n, blocking.SWEEP_PAIRS):
        monkeypatch.setattr(blocking, "SWEEP_PAIRS", pairs)
        oracle = blocking.BlockingOracle(asm, ManifoldModeler(asm))
        for d in directions:
            d = blocking._key(d)
            for a in reversed(asm.names):
                assert oracle.candidates(a, d) == own(oracle, a, d), (pairs, a, d)
    assert any(oracle.candidates(a, blocking._key(d)) for a in asm.names for d in directions)


def test_a_silhouette_moved_from_an_identical_part_is_the_part_s_own():
    """Identical parts turned alike are projected once along a direction and the
    projection moved to each (issue 21): every pin's and disk's silhouette of a stack
    along each axis covers its own projection, to 1e-9 mm^2, and only one projection is
    made for each part model, turn and direction."""
    import manifold3d as mf

    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.relations.blocking import BlockingOracle

    asm = assembly_from_spec(FAMILIES["stack"](13), "stack_13")
    oracle = BlockingOracle(asm, ManifoldModeler(asm))
    for d in ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)):
        r, _, _ = oracle._frame(d)
        for name in asm.names:
            m = np.eye(4)[:3]
            m[:, :3] = r
            own = asm.parts[name].solid.transform(m.tolist()).project()
            moved = oracle.silhouette(name, d)
            assert isinstance(moved, mf.CrossSection) and abs(moved.area() - own.area()) < 1e-9
            assert (moved ^ own).area() == pytest.approx(own.area(), abs=1e-9), name
    kinds = {(asm.parts[n].signature, asm.parts[n].turn) for n in asm.names}
    assert len(oracle._projected) == 3 * len(kinds) < 3 * len(asm.names)


def test_the_transitive_reduction_is_networkx_s():
    """The kernel's transitive reduction (issue 21: descendants as one integer's bits,
    rather than networkx's walk from every node) keeps exactly the edges networkx keeps,
    on 400 random DAGs of up to 60 nodes, named in a shuffled order, sparse to complete,
    and on the precedence of every bundled model."""
    import random

    from archimedes.model.loader import library_names
    from archimedes.relations.analysis import transitive_reduction

    rng = random.Random(21)
    for _ in range(400):
        n, p = rng.randint(1, 60), rng.choice([0.02, 0.1, 0.3, 0.7, 1.0])
        names = [f"p{i}" for i in range(n)]
        rng.shuffle(names)
        g = nx.DiGraph()
        g.add_nodes_from(rng.sample(names, n))
        g.add_edges_from((names[i], names[j]) for i in range(n) for j in range(i + 1, n) if rng.random() < p)
        assert transitive_reduction(g) == set(nx.transitive_reduction(g).edges)
    for name in library_names():
        _, rel = relations(name)
        if not nx.is_directed_acyclic_graph(rel.precedence):
            continue
        assert transitive_reduction(rel.precedence) == set(nx.transitive_reduction(rel.precedence).edges) \
            == set(rel.kernel.edges), name


def test_the_kernels_edges_come_in_the_same_order_in_every_process():
    """The kernel's edges (issue 21: networkx's transitive reduction builds them from
    sets, whose order follows the interpreter's string hashing, so the relations cache
    differed from one run to the next) come in the precedence's order, whatever the
    hash seed."""
    import os
    import subprocess
    import sys

    code = ("from archimedes.model.generate import pin_stack; from archimedes.modeler import ManifoldModeler; "
            "from archimedes.relations.analysis import _analyze, BlockingOracle; a = pin_stack(8); "
            "print(list(_analyze(a, ManifoldModeler(a), BlockingOracle).kernel.edges))")
    runs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                           env=dict(os.environ, PYTHONHASHSEED=str(seed))).stdout for seed in (1, 2, 3, 4)}
    assert len(runs) == 1
    edges = eval(runs.pop())
    rel = analyze(pin_stack(8), ManifoldModeler(pin_stack(8)))
    assert edges == [e for e in rel.precedence.edges if e in set(rel.kernel.edges)]
