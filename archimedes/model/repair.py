"""Turning an exported triangle soup into a solid, and saying what it took.

Real CAD exports are rarely closed the way a mesh library checks it. In order:

1. **Merge** vertices closer than a tolerance scaled to the model (``merge_fraction`` of
   its bounding-box diagonal, ``knowledge_base/tolerances.yaml``): float32 exports and
   per-face vertex lists leave copies a few ulps apart.
2. **Split T-junctions**: a vertex of one face lying on the edge of its neighbour (a
   subdivided wall against an unsubdivided cap) leaves that edge open although the
   surface has no gap. The neighbour is split at the vertex.
3. **Fill holes** that are really open: with pymeshfix when it is installed (the
   ``repair`` extra; it is AGPL-licensed), else with trimesh's hole filler; but only
   while what is filled in is a small part of the surface (``max_fill_fraction``): an
   open sheet or a shell missing a face is not a solid with a hole.

A mesh is a solid when manifold3d builds a valid manifold from it. Every step that
changes the mesh is reported as a warning; a mesh that stays open is refused with its
number of open edges and where they are.
"""

from __future__ import annotations

import numpy as np

from ..arrays import unique_rows
from ..errors import InputError


def merge_close(vertices: np.ndarray, faces: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices within ``tolerance`` of each other become one (the lowest index of each
    cluster); faces that collapse are dropped, and so are exact duplicates."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64)
    pairs = cKDTree(v).query_pairs(tolerance, output_type="ndarray")
    if len(pairs):
        n = len(v)
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, label = connected_components(graph, directed=False)
        first = np.full(label.max() + 1, n)
        np.minimum.at(first, label, np.arange(n))
        f = first[label][f]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
    f = f[keep]
    f = f[np.sort(unique_rows(np.sort(f, axis=1), return_index=True)[1])]
    used, f = np.unique(f, return_inverse=True)
    return v[used], f.reshape(-1, 3)


def open_edges(faces: np.ndarray) -> np.ndarray:
    """Directed edges ``(k, 2)`` (as the faces run) that no face runs the other way."""
    f = np.asarray(faces, np.int64)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(f.max()) + 1 if len(f) else 0
    code = np.sort(e[:, 0] * n + e[:, 1])
    twin = e[:, 1] * n + e[:, 0]
    # an edge is open when its reverse is not among the edges: looked up in them sorted
    # (np.isin sorts both arrays together, four times the work)
    at = np.minimum(np.searchsorted(code, twin), len(code) - 1)
    return e[code[at] != twin] if len(code) else e


def split_t_junctions(vertices: np.ndarray, faces: np.ndarray, tolerance: float,
                      passes: int = 8) -> tuple[np.ndarray, int]:
    """Faces split where a vertex on the boundary lies inside one of their open edges;
    returns the new faces and how many triangles were added."""
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64)
    added = 0
    for _ in range(passes):
        edges = open_edges(f)
        if len(edges) == 0:
            break
        ends = np.unique(edges)
        tree = cKDTree(v[ends])
        a, b = v[edges[:, 0]], v[edges[:, 1]]
        length = np.linalg.norm(b - a, axis=1)
        near = tree.query_ball_point((a + b) / 2, length / 2 + tolerance)
        splits: dict[tuple[int, int], list[tuple[float, int]]] = {}
        for k, cands in enumerate(near):
            if length[k] <= tolerance:
                continue
            p = ends[np.asarray(cands, np.int64)]
            p = p[(p != edges[k, 0]) & (p != edges[k, 1])]
            if len(p) == 0:
                continue
            t = (v[p] - a[k]) @ (b[k] - a[k]) / length[k] ** 2
            off = np.linalg.norm(v[p] - (a[k] + np.outer(t, b[k] - a[k])), axis=1)
            on = (off <= tolerance) & (t * length[k] > tolerance) & ((1 - t) * length[k] > tolerance)
            if on.any():
                splits[(int(edges[k, 0]), int(edges[k, 1]))] = sorted(zip(t[on].tolist(), p[on].tolist()))
        if not splits:
            break
        out = []
        for tri in f.tolist():
            for i in range(3):                     # one split edge per face and pass
                key = (tri[i], tri[(i + 1) % 3])
                if key in splits:
                    apex = tri[(i + 2) % 3]
                    chain = [key[0]] + [p for _, p in splits[key]] + [key[1]]
                    out += [[chain[j], chain[j + 1], apex] for j in range(len(chain) - 1)]
                    added += len(chain) - 2
                    break
            else:
                out.append(tri)
        f = np.asarray(out, np.int64)
    return f, added


def describe_openings(vertices: np.ndarray, faces: np.ndarray, limit: int = 3) -> str:
    """'N open edges in K boundary loops, around (x, y, z) mm, ...' for a refusal."""
    import networkx as nx

    edges = open_edges(faces)
    g = nx.Graph()
    g.add_edges_from(edges.tolist())
    loops = sorted((sorted(c) for c in nx.connected_components(g)), key=lambda c: (-len(c), c[0]))
    where = []
    for comp in loops[:limit]:
        c = np.asarray(vertices)[comp].mean(axis=0)
        where.append("(" + ", ".join(f"{x:.2f}" for x in c) + ")")
    more = f" and {len(loops) - limit} more" if len(loops) > limit else ""
    return (f"{len(edges)} open edges in {len(loops)} boundary loop{'s' if len(loops) != 1 else ''}, "
            f"around {', '.join(where)}{more} mm")


def _fill_holes(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    try:
        import pymeshfix
    except ImportError:
        import trimesh

        mesh = trimesh.Trimesh(v, f, process=False)
        trimesh.repair.fill_holes(mesh)
        return np.asarray(mesh.vertices), np.asarray(mesh.faces), "trimesh"
    v2, f2 = pymeshfix.clean_from_arrays(np.ascontiguousarray(v, float), np.ascontiguousarray(f, np.int32),
                                         remove_smallest_components=False)
    return np.asarray(v2, float), np.asarray(f2, np.int64), "pymeshfix"


def solidify(vertices, faces, where: str, warnings: list[str], merge_fraction: float,
             max_fill_fraction: float) -> tuple[np.ndarray, np.ndarray, object]:
    """The mesh made a solid by the steps in the module docstring, as its vertices, its
    triangles and the manifold3d solid of those very arrays (which tells a solid turned
    inside out by its negative volume); or an ``InputError`` that names ``where``, the
    open edges and where they are. Holes are filled only while the filling adds at most
    ``max_fill_fraction`` of the surface."""
    from .csg import arrays_to_manifold

    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64)
    if len(f) == 0:
        raise InputError("mesh has no triangles", where)
    bad = ~np.all(np.isfinite(v), axis=1)
    if bad.any():
        raise InputError(f"mesh has {int(bad.sum())} vertices whose coordinates are not finite "
                         "numbers (NaN or infinity)", where)
    if f.min() < 0 or f.max() >= len(v):
        raise InputError("mesh has triangles that name vertices it does not have", where)
    diag = float(np.linalg.norm(np.ptp(v, axis=0)))
    tolerance = max(merge_fraction * diag, 1e-9)
    v, f = merge_close(v, f, tolerance)
    if len(f) == 0:
        raise InputError("mesh has no triangles of non-zero size", where)
    done = []
    f = _consistent_winding(v, f, done)
    opening = open_edges(f)
    if len(opening):
        f, added = split_t_junctions(v, f, tolerance * 10)
        if added:
            done.append(f"split {added} T-junction{'s' if added != 1 else ''}")
            opening = open_edges(f)
    if len(opening):
        before = describe_openings(v, f)
        n_before, area = len(f), _area(v, f)
        v2, f2, tool = _fill_holes(v, f)
        closed = len(f2) and not len(open_edges(f2)) and _solid(v2, f2)
        added = _area(v2, f2) - area if closed else 0.0
        if not closed:
            raise InputError(f"mesh is not a closed solid: {before}; neither the T-junction "
                             f"repair nor {tool} closed it (close the solid in the CAD tool)", where)
        if added > max_fill_fraction * area:
            raise InputError(f"mesh is not a closed solid: {before}; closing it would add "
                             f"{100 * added / area:.0f}% of its surface (at most "
                             f"{100 * max_fill_fraction:g}% is filled in: knowledge_base/tolerances.yaml), "
                             "so it is a sheet or a shell, not a solid with a small hole", where)
        done.append(f"{tool} closed {before} ({len(f2) - n_before:+d} triangles, "
                    f"{100 * added / area:.2g}% of the surface)")
        v, f = v2, f2
    try:
        solid = arrays_to_manifold(v, f)
    except ValueError as exc:
        raise InputError(f"mesh is not a valid solid after merging vertices within "
                         f"{tolerance:.2g} mm: {exc}", where) from None
    united = _union_of_shells(solid, v, f, done)
    if united is not None:
        v, f = united
        solid = arrays_to_manifold(v, f)
    if done:
        warnings.append(f"{where}: mesh repaired: {'; '.join(done)}")
    return v, f, solid


def _union_of_shells(solid, v, f, done: list[str]):
    """A file of several closed shells that overlap (two cubes exported as one body)
    stands for their union, not their sum: the shells are united with manifold3d, and
    said so (their vertices and triangles; ``None`` for shells apart, or one inside
    another's cavity, which are left as they are)."""
    import manifold3d as mf

    from .csg import manifold_to_arrays

    pieces = solid.decompose()
    if len(pieces) < 2:
        return None
    total = sum(p.volume() for p in pieces)
    union = mf.Manifold.batch_boolean(pieces, mf.OpType.Add)
    overlap = total - union.volume()
    if overlap <= 1e-9 * max(total, 1.0):
        return None
    done.append(f"{len(pieces)} shells that overlap by {overlap:.4g} mm^3 united into one solid")
    return manifold_to_arrays(union)


def winds_consistently(faces: np.ndarray) -> bool:
    """Whether every edge that two faces share (exactly two) runs one way in one and the
    other way in the other: trimesh's ``is_winding_consistent`` of a mesh with faces,
    without building the mesh and its caches (true of no faces: none share an edge)."""
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    if len(f) == 0:
        return True
    e = f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    n = int(f.max()) + 1
    lo, hi = e.min(axis=1), e.max(axis=1)
    order = np.argsort(lo * n + hi, kind="stable")
    shared = (lo * n + hi)[order]
    starts = np.flatnonzero(np.r_[True, shared[1:] != shared[:-1]])
    counts = np.diff(np.r_[starts, len(shared)])
    pairs = starts[counts == 2]
    first, second = e[order[pairs]], e[order[pairs + 1]]
    return bool(np.all(first[:, 1] == second[:, 0]))


def _consistent_winding(v, f, done: list[str]) -> np.ndarray:
    """Faces turned so that neighbours agree (trimesh), before open edges are counted:
    an edge run twice the same way is a flipped face, not an opening."""
    if winds_consistently(f):
        return f
    import trimesh

    mesh = trimesh.Trimesh(v, f, process=False)
    before = np.asarray(mesh.faces).copy()
    trimesh.repair.fix_winding(mesh)
    flipped = int(np.sum(np.any(np.asarray(mesh.faces) != before, axis=1)))
    if flipped:
        done.append(f"turned {flipped} inward-facing triangle{'s' if flipped != 1 else ''}")
    return np.asarray(mesh.faces, np.int64)


def _area(v, f) -> float:
    t = np.asarray(v, float)[np.asarray(f)]
    return float(0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())


def _solid(v, f) -> bool:
    from .csg import arrays_to_manifold

    try:
        arrays_to_manifold(v, f)
    except ValueError:
        return False
    return True
