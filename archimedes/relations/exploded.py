"""The automatic exploded view (the paper's Figure 2).

Unidirectional case: each part (or designer subassembly, drawn as one unit) is put at
the lowest level above every part that constrains it from below, and each level is
lifted along the assembly direction just enough to clear the levels beneath it where
their silhouettes overlap. General case: each part is pulled out along its own removal
direction, further the more parts it must clear.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from ..model.assembly import Assembly
from .analysis import Relations


def _span(box: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    """Least and greatest value of ``x . d`` over the box ``[lo, hi]``."""
    a, b = box[0] * d, box[1] * d
    return float(np.minimum(a, b).sum()), float(np.maximum(a, b).sum())


def _units(asm: Assembly, rel: Relations) -> dict[str, tuple[str, ...]]:
    """Drawing units: each designer subassembly whose contraction keeps the order acyclic,
    and every other part alone."""
    unit_of = {p: p for p in asm.names}
    for sub in asm.subassemblies:
        trial = dict(unit_of)
        for p in sub.parts:
            trial[p] = sub.name
        g = nx.DiGraph()
        g.add_nodes_from(set(trial.values()))
        g.add_edges_from((trial[u], trial[v]) for u, v in rel.precedence.edges if trial[u] != trial[v])
        if nx.is_directed_acyclic_graph(g):
            unit_of = trial
    units: dict[str, list[str]] = {}
    for p in asm.names:
        units.setdefault(unit_of[p], []).append(p)
    return {u: tuple(ps) for u, ps in units.items()}


def exploded_offsets(asm: Assembly, rel: Relations, gap: float | None = None) -> dict[str, np.ndarray]:
    """Displacement (mm, design frame) of each part in the exploded view."""
    bounds = {p: asm.parts[p].bounds for p in asm.names}
    size = float(np.linalg.norm(asm.bounds[1] - asm.bounds[0]))
    gap = 0.2 * size if gap is None else gap
    if rel.unidirectional and not rel.groups:
        d = next((x for x in rel.removal_direction.values() if x is not None), (0.0, 0.0, 1.0))
        return _stacked(asm, rel, np.asarray(d), bounds, gap)
    return _radial(asm, rel, bounds, size)


def _stacked(asm, rel, d, bounds, gap):
    units = _units(asm, rel)
    unit_of = {p: u for u, ps in units.items() for p in ps}
    g = nx.DiGraph()
    g.add_nodes_from(units)
    g.add_edges_from((unit_of[u], unit_of[v]) for u, v in rel.precedence.edges if unit_of[u] != unit_of[v])
    def extent(parts):
        lo = np.min([bounds[p][0] for p in parts], axis=0)
        hi = np.max([bounds[p][1] for p in parts], axis=0)
        return lo, hi

    keep = np.abs(d) < 0.5          # the box axes across d

    def across_overlap(a, b):
        (la, ha), (lb, hb) = a, b
        return bool(np.all(la[keep] < hb[keep] - 1e-6) and np.all(lb[keep] < ha[keep] - 1e-6))

    def along_overlap(a, b):
        (lo_a, hi_a), (lo_b, hi_b) = _span(np.array(a), d), _span(np.array(b), d)
        return bool(lo_a < hi_b - 1e-6 and lo_b < hi_a - 1e-6)

    # levels: above every unit that constrains it from below; and a unit that would be
    # drawn inside another of its level (a peg standing in its hole) goes up one
    level: dict[str, int] = {}
    order = list(nx.lexicographical_topological_sort(g, key=lambda n: asm.names.index(units[n][0])))
    for u in order:
        lvl = 1 + max((level[p] for p in g.predecessors(u)), default=-1)
        box = extent(units[u])
        while any(level[v] == lvl and across_overlap(box, extent(units[v])) and
                  along_overlap(box, extent(units[v])) for v in level):
            lvl += 1
        level[u] = lvl
    placed: list[tuple[str, float]] = []

    offsets_by_level: dict[int, float] = {}
    max_level = max(level.values(), default=0)
    shift = {}
    for lvl in range(max_level + 1):
        members = [u for u in units if level[u] == lvl]
        if lvl == 0:
            offsets_by_level[0] = 0.0
        else:
            need = offsets_by_level[lvl - 1]
            for u in members:
                lo_u, hi_u = extent(units[u])
                for v, off in placed:
                    lo_v, hi_v = extent(units[v])
                    if across_overlap((lo_u, hi_u), (lo_v, hi_v)):
                        # lift u until its low side clears v's high side by the gap
                        need = max(need, off + _span(np.array([lo_v, hi_v]), d)[1]
                                   - _span(np.array([lo_u, hi_u]), d)[0] + gap)
            offsets_by_level[lvl] = need
        for u in members:
            shift[u] = offsets_by_level[lvl]
            placed.append((u, shift[u]))
    return {p: d * shift[unit_of[p]] for p in asm.names}


def _radial(asm, rel, bounds, size):
    """General case: in assembly order, each part moves out along its removal direction
    until it clears, by a gap, every part already drawn that lies across its path."""
    gap = 0.12 * size
    offsets: dict[str, np.ndarray] = {}
    moves = [(p, rel.removal_direction.get(p)) for p in reversed(rel.removal_order)]
    for g in rel.groups:
        # a part group no single part leaves: it stays, but for the half of a
        # two-subassembly split, which moves off as one unit
        for p in g.parts:
            offsets[p] = np.zeros(3)
        if g.kind == "subassembly":
            moves = [(g.split[0], g.direction)] + moves
    for p, d in moves:
        if d is None:
            offsets[p] = np.zeros(3)
            continue
        if isinstance(p, tuple):                        # a subassembly moving as one
            unit = np.array([bounds[q] for q in p])
            box = np.array([unit[:, 0].min(axis=0), unit[:, 1].max(axis=0)])
            others = {q: o for q, o in offsets.items() if q not in p}
            shift = _clear(box, np.asarray(d), others, bounds, gap)
            for q in p:
                offsets[q] = shift
            continue
        offsets[p] = _clear(bounds[p], np.asarray(d), offsets, bounds, gap)
    return {p: offsets[p] for p in asm.names}


def _clear(box, d, offsets, bounds, gap) -> np.ndarray:
    """The shift along d that takes ``box`` past every drawn part across its path."""
    keep = np.abs(d) < 0.5
    lo_p, hi_p = box
    back_p = _span(box, d)[0]
    need = 0.0
    for q, off in offsets.items():
        lo_q, hi_q = bounds[q] + off
        across = np.all(lo_p[keep] < hi_q[keep] - 1e-6) and np.all(lo_q[keep] < hi_p[keep] - 1e-6)
        front_q = _span(bounds[q] + off, d)[1]
        if across and front_q > back_p + 1e-6:
            need = max(need, front_q - back_p + gap)
    return d * need
