"""Part relationships deduced from the geometry alone (paper section III).

:func:`analyze` returns :class:`Relations`: the contact graph, the candidate directions,
the directional blocking graphs, a disassembly by single translations with each part's
removal direction, the interlocked groups (if any), the precedence order and its kernel.
Nothing here is declared by hand in the model.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..constants import tol
from ..boxes import overlapping_pairs
from ..model.assembly import Assembly
from ..modeler.protocol import Modeler
from ..transforms import direction_name
from .blocking import BlockingOracle, _key

SCHEMA = "archimedes.relations/1"
AXES = [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0),
        (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)]
UP = (0.0, 0.0, 1.0)


@dataclass
class Group:
    """Parts that no single translation takes apart one at a time.

    ``kind`` is ``"subassembly"`` when two translating subassemblies separate them (the
    split and its direction are given) or ``"interlocked"`` when no candidate
    translation separates any subset: it needs a non-translational motion, or it cannot
    be assembled at all.
    """

    parts: tuple[str, ...]
    kind: str
    split: tuple[tuple[str, ...], tuple[str, ...]] | None = None
    direction: tuple[float, float, float] | None = None

    def describe(self) -> str:
        names = ", ".join(self.parts)
        if self.kind == "subassembly":
            a, b = self.split
            return (f"{{{names}}} cannot be taken apart one part at a time, but "
                    f"{{{', '.join(a)}}} separates from {{{', '.join(b)}}} along "
                    f"{direction_name(self.direction)}: build them as two subassemblies")
        return (f"{{{names}}} is interlocked: no translation along any candidate direction "
                "separates any of its parts; it needs a non-translational motion "
                "(or cannot be assembled)")

    def to_data(self) -> dict:
        return {"parts": list(self.parts), "kind": self.kind,
                "split": [list(s) for s in self.split] if self.split else None,
                "direction": list(self.direction) if self.direction else None,
                "explanation": self.describe()}


@dataclass
class Relations:
    """The relations stage's output; plain and serialisable (:meth:`to_data`)."""

    assembly: str
    contacts: nx.Graph
    directions: list[tuple[float, float, float]]
    blocking: dict[tuple, nx.DiGraph]
    removal_order: list[str]                       # disassembly: first removed first
    removal_direction: dict[str, tuple | None]      # None: the base, never moved
    groups: list[Group]
    precedence: nx.DiGraph                          # edge u -> v: u is assembled before v
    kernel: nx.DiGraph
    unidirectional: bool                            # every part goes in along one direction
    exact_tests: int = 0
    oracle: BlockingOracle | None = field(default=None, repr=False)
    digest: str | None = field(default=None, repr=False, compare=False)   # its relations-cache entry

    @property
    def feasible(self) -> bool:
        """Whether a one-part-at-a-time translational sequence exists."""
        return not self.groups

    # --- the general case: state queries ---------------------------------------------
    def removable(self, part: str, state, direction) -> bool:
        """Whether ``part`` leaves the set ``state`` along ``direction`` without collision
        (a part never blocks itself: the oracle's candidates are the other parts)."""
        within = state if isinstance(state, (set, frozenset)) else set(state)
        return not self.oracle.blockers(part, direction, within=within, first=True)

    def free_distance(self, part: str, direction, state=None) -> float:
        """How far ``part`` moves along ``direction`` before it meets another part of
        ``state`` (default: the whole assembly); exact, ``inf`` when it never does."""
        state = set(self.contacts.nodes if state is None else state) - {part}
        hits = self.oracle.blockers(part, direction, within=state)
        return min((self.oracle.modeler.free_distance(part, b, direction) for b in hits),
                   default=float("inf"))

    def mobility(self) -> dict[str, dict[str, float]]:
        """Free distance of every part along every candidate direction, in the assembled
        state (``inf``: free to leave)."""
        return {p: {direction_name(d): self.free_distance(p, d) for d in self.directions}
                for p in self.removal_order or list(self.contacts.nodes)}

    def free_directions(self, part: str, state) -> list[tuple]:
        """The candidate directions along which ``part`` can leave (or enter) ``state``."""
        return [d for d in self.directions if self.removable(part, state, d)]

    def to_data(self) -> dict:
        def edges(g):
            return sorted([list(e) for e in g.edges()])

        contacts = []
        for a, b, data in sorted(self.contacts.edges(data=True)):
            for c in data["contacts"]:
                contacts.append(c.to_data())
        return {
            "schema": SCHEMA,
            "assembly": self.assembly,
            "units": "mm",
            "contacts": contacts,
            "directions": [list(d) for d in self.directions],
            "blocking": [{"direction": list(d), "edges": edges(g)} for d, g in self.blocking.items()],
            "removal_order": self.removal_order,
            "removal_direction": {p: (list(d) if d else None) for p, d in self.removal_direction.items()},
            "assembly_order": list(reversed(self.removal_order)),
            "unidirectional": self.unidirectional,
            "precedence": edges(self.precedence),
            "kernel": edges(self.kernel),
            "groups": [g.to_data() for g in self.groups],
        }


# --- building the relations -----------------------------------------------------------

def contact_graph(asm: Assembly, modeler: Modeler) -> nx.Graph:
    """Parts as nodes; an edge per touching pair, carrying its contact patches."""
    g = nx.Graph()
    names = asm.names
    g.add_nodes_from(names)
    boxes = np.array([asm.parts[n].bounds for n in names])
    for i, j in overlapping_pairs(boxes, margin=tol.fit_clearance + tol.contact):
        patches = modeler.contacts(names[i], names[j])
        if patches:
            kinds = sorted({c.kind for c in patches})
            g.add_edge(names[i], names[j], contacts=patches, kinds=kinds,
                       area=round(sum(c.area for c in patches), 6))
    return g


def candidate_directions(contacts: nx.Graph) -> list[tuple]:
    """The design frame's six axes, then contact normals and fit axes (both senses)."""
    dirs = [tuple(d) for d in AXES]
    extra = []
    for _, _, data in sorted(contacts.edges(data=True), key=lambda e: (e[0], e[1])):
        for c in data["contacts"]:
            v = c.normal if c.kind == "planar" else c.axis
            if v is not None:
                extra += [tuple(v), tuple(-x for x in v)]
    for v in extra:
        v = _key(v)
        if all(np.dot(v, u) < np.cos(np.radians(1.0)) for u in dirs):
            dirs.append(tuple(0.0 + x for x in v))
    return dirs


_ANALYZED: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # modeler -> (assembly, relations)


def analyze(asm: Assembly, modeler: Modeler, oracle_type=BlockingOracle) -> Relations:
    """Deduce the relations of ``asm`` from its geometry (see the module docstring);
    ``oracle_type`` is the benchmark's hook for its naive baseline.

    A modeler answers for one assembly, so its relations are computed once: asked again
    with the same modeler and assembly (the planner, then the pipeline's toppling
    cross-check), this returns the same :class:`Relations`. Across runs they come from
    the content-addressed cache (:mod:`.cache`) when the geometry has not changed."""
    if oracle_type is BlockingOracle:
        try:
            seen = _ANALYZED.get(modeler)
        except TypeError:                      # a modeler that cannot be weakly referenced
            seen = None
        if seen is not None and seen[0] is asm:
            return seen[1]
    from . import cache

    digest = cache.key(asm, modeler) if oracle_type is BlockingOracle and cache.enabled() else None
    rel = cache.get(digest, asm, modeler) if digest else None
    if rel is None:
        rel = _analyze(asm, modeler, oracle_type)
        if digest:
            cache.put(digest, rel, modeler)
    rel.digest = digest
    if oracle_type is BlockingOracle:
        try:
            _ANALYZED[modeler] = (asm, rel)
        except TypeError:
            pass
    return rel


def _analyze(asm: Assembly, modeler: Modeler, oracle_type) -> Relations:
    contacts = contact_graph(asm, modeler)
    directions = candidate_directions(contacts)
    oracle = oracle_type(asm, modeler)
    names = asm.names

    blocking = {}
    for d in directions:
        g = nx.DiGraph()
        g.add_nodes_from(names)
        for a in names:
            for b in oracle.direct_blockers(a, d):
                g.add_edge(a, b)
        blocking[d] = g

    # the base rests on the table: the heaviest part, the first listed among equals;
    # parts that stand on the table apart from it (a row of blocks) are foundations too
    base = max(names, key=lambda n: (round(modeler.properties(n).mass, 3), -names.index(n)))
    floor = float(asm.parts[base].design_vertices[:, 2].min())
    standing = {n for n in names if n != base and not contacts.has_edge(n, base)
                and abs(float(asm.parts[n].design_vertices[:, 2].min()) - floor) <= tol.contact}
    order, removal_dir, stuck = _disassemble(names, directions, oracle, blocking, base, standing)
    groups = _classify(stuck, directions, oracle) if stuck else []

    precedence, unidirectional = _precedence(order, removal_dir, oracle, blocking)
    precedence.add_nodes_from(names)        # parts of a locked group have no order yet
    kernel = precedence.copy()
    if nx.is_directed_acyclic_graph(precedence):
        # the reduction's edges in the precedence's order (networkx builds them from sets,
        # whose order differs from one run to the next, and the cache would too)
        kept = transitive_reduction(precedence)
        kernel.remove_edges_from([e for e in precedence.edges if e not in kept])
    return Relations(asm.name, contacts, directions, blocking, order, removal_dir, groups,
                     precedence, kernel, unidirectional, oracle.exact_tests, oracle)


def _disassemble(names, directions, oracle, blocking, base, standing=frozenset()):
    """Take parts away one at a time by translation; the base (the heaviest part, which
    rests on the table) goes last, and the ``standing`` parts (on the table beside it)
    after every part that is neither, where they can (a block of a row keeps its pins
    until they are gone, so none of them is left floating in the assembly order). The candidate directions are tried in order, +z (the
    paper's z-assembly) first, and along each the later-listed parts first, so that one
    direction serves every part that it can.

    Removing a part never hinders another, so this greedy search finds a complete
    sequence whenever one exists. Each part and direction keeps the blocker that last
    stopped it (its witness), and is looked at again only when that blocker leaves.
    """
    index = {n: i for i, n in enumerate(names)}
    state = set(names)
    witness: dict[tuple, str | None] = {}
    waiting: dict[str, list[tuple]] = {}          # blocker -> the (part, direction) it stops
    free = [set() for _ in directions]            # per direction: the parts that can leave

    def look(a, k):
        hit = oracle.blockers(a, directions[k], within=state - {a}, first=True)
        witness[a, k] = hit[0] if hit else None
        if hit:
            waiting.setdefault(hit[0], []).append((a, k))
        else:
            free[k].add(a)

    for k in range(len(directions)):
        for a in names:
            look(a, k)
    order, removal_dir = [], {}
    while len(state) > 1:
        moved = None
        # two or more remain: the base stays; so does a part standing on the table
        # beside it while a part it could carry remains (its pins go first)
        keep = {base} | (standing if state - standing - {base} else set())
        for held in (keep, {base}):          # (a standing part may have to go first)
            for k, d in enumerate(directions):
                movable = free[k] - held
                if movable:
                    moved = (max(movable, key=index.get), k)
                    break
            if moved is not None:
                break
        if moved is None:
            return order, removal_dir, [n for n in names if n in state]
        a, k = moved
        order.append(a)
        removal_dir[a] = directions[k]
        state.discard(a)
        for s in free:
            s.discard(a)
        for x, j in waiting.pop(a, []):
            if x in state and witness.get((x, j)) == a:
                look(x, j)
    last = next(iter(state))
    order.append(last)
    removal_dir[last] = None
    return order, removal_dir, []


def _classify(stuck, directions, oracle) -> list[Group]:
    """Explain a set no part of which can leave by itself."""
    state = set(stuck)
    for d in directions:
        g = nx.DiGraph()
        g.add_nodes_from(stuck)
        for a in stuck:
            for b in oracle.blockers(a, d, within=state - {a}):
                g.add_edge(a, b)
        # a set with no edge leaving it moves off along d as a unit
        cond = nx.condensation(g)
        for comp in nx.topological_sort(cond):
            members = cond.nodes[comp]["members"]
            closed = set(members) | {m for n in members for m in nx.descendants(g, n)}
            if len(closed) < len(stuck):
                part = tuple(p for p in stuck if p in closed)
                rest = tuple(p for p in stuck if p not in closed)
                # the moving set is the one that nothing of the rest blocks
                if not any(g.has_edge(x, y) for x in closed for y in rest):
                    return [Group(tuple(stuck), "subassembly", (part, rest), d)]
    return [Group(tuple(stuck), "interlocked")]


def _precedence(order, removal_dir, oracle, blocking):
    """Assembly precedence, as a DAG whose edge u -> v means u goes in before v.

    Each part goes in along the reverse of its removal direction, so every part that
    its removal sweep meets must come after it. When all parts share one direction
    (the paper's z-assembly) the direct blocking graph of that direction is the order;
    otherwise each part's blockers along its own direction, less those beyond a blocker
    that covers it and leaves the same way (that blocker's own edges imply them).
    """
    prec = nx.DiGraph()
    prec.add_nodes_from(reversed(order))
    dirs = {d for d in removal_dir.values() if d is not None}
    unidirectional = len(dirs) <= 1
    first = next(iter(blocking))
    # the base is put down first, from above: its sweep is along the first direction
    sweep = {a: (next(iter(dirs)) if unidirectional and dirs else first) if d is None else d
             for a, d in removal_dir.items()}
    for a, d in sweep.items():
        if unidirectional:
            hits = list(blocking[d].successors(a))
        else:
            # a blocker leaving along the same direction stands for the parts beyond it
            # that it covers: their edges follow from its own (see direct_blockers)
            hits = oracle.direct_blockers(a, d, covers=lambda c: sweep.get(c) == d)
        prec.add_edges_from((a, b) for b in hits)
    return prec, unidirectional


def transitive_reduction(dag: nx.DiGraph) -> set[tuple]:
    """The edges of ``dag``'s transitive reduction (its kernel): the edges ``(u, v)`` with
    no other path from u to v. networkx's walks the graph from every node's successors;
    here each node's descendants are one integer's bits, gathered in reverse topological
    order, and a node's successors are taken nearest first in that order, so that every
    successor that could reach ``v`` is gathered before ``v`` is looked at: O(edges x
    nodes / 64) word operations. ``dag`` must be acyclic."""
    order = list(nx.topological_sort(dag))
    position = {n: i for i, n in enumerate(order)}
    below: dict = {}                 # a node's descendants, by position
    kept = set()
    for u in reversed(order):
        reach = 0
        for v in sorted(dag.successors(u), key=position.__getitem__):
            bit = 1 << position[v]
            if not reach & bit:
                kept.add((u, v))
            reach |= below[v] | bit
        below[u] = reach
    return kept


def linear_extensions(order: nx.DiGraph, priority: list[str] | None = None):
    """Yield the topological orders of ``order`` lazily, in a fixed lexicographic order.

    ``priority`` ranks the parts (default: sorted names); among the parts that may come
    next, the higher-ranked is tried first. Depth-first with an explicit stack: memory
    is O(n), and no order is built before it is asked for.
    """
    nodes = list(priority) if priority is not None else sorted(order.nodes)
    rank = {n: i for i, n in enumerate(nodes)}
    indeg = {n: order.in_degree(n) for n in nodes}
    prefix: list[str] = []
    # each frame: the sorted candidates at that depth and the index of the next to try
    frames = [[sorted((n for n in nodes if indeg[n] == 0), key=rank.get), 0]]
    while frames:
        cands, i = frames[-1]
        if len(prefix) == len(nodes):
            yield list(prefix)
        if i >= len(cands) or len(prefix) == len(nodes):
            frames.pop()
            if prefix:
                last = prefix.pop()
                for s in order.successors(last):
                    indeg[s] += 1
            continue
        frames[-1][1] = i + 1
        n = cands[i]
        prefix.append(n)
        for s in order.successors(n):
            indeg[s] -= 1
        placed = set(prefix)
        frames.append([sorted((m for m in nodes if indeg[m] == 0 and m not in placed), key=rank.get), 0])
