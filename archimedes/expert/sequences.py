"""Candidate sequences with welds, and the reorderings the rules suggest.

A sequence's items are part names and ``weld:<name>``; a weld comes after both of its
parts. The precedence of a sequence is the relations' part order plus those weld edges.
"""

from __future__ import annotations

import networkx as nx

from ..model.assembly import Assembly
from ..relations.analysis import Relations


def item_order(asm: Assembly, rel: Relations) -> nx.DiGraph:
    """The precedence over items: parts as the relations give, each weld after its parts."""
    g = rel.precedence.copy()
    for w in asm.welds:
        for p in w.parts:
            g.add_edge(p, f"weld:{w.name}")
    return g


def move_earliest(seq: list[str], target: str, order: nx.DiGraph) -> list[str]:
    """``seq`` with ``target`` moved to the first place the order allows."""
    rest = [x for x in seq if x != target]
    preds = set(nx.ancestors(order, target)) if target in order else set()
    pos = max((i + 1 for i, x in enumerate(rest) if x in preds), default=0)
    return rest[:pos] + [target] + rest[pos:]


def move_latest(seq: list[str], target: str, order: nx.DiGraph) -> list[str]:
    """``seq`` with ``target`` moved to the last place the order allows."""
    rest = [x for x in seq if x != target]
    succs = set(nx.descendants(order, target)) if target in order else set()
    pos = min((i for i, x in enumerate(rest) if x in succs), default=len(rest))
    return rest[:pos] + [target] + rest[pos:]


def invert(seq: list[str], order: nx.DiGraph) -> list[str]:
    """The sequence for assembling upside down: the parts in reverse, each weld as early
    as its parts allow."""
    out = [x for x in reversed(seq) if not x.startswith("weld:")]
    for w in (x for x in seq if x.startswith("weld:")):
        needs = nx.DiGraph()
        needs.add_edges_from((u, w) for u in order.predecessors(w)) if w in order else None
        out = move_earliest(out + [w], w, needs)
    return out
