"""Pure geometric predicates over triangle meshes, in numpy (and manifold3d's booleans).

Every function takes plain arrays and returns plain values; none keeps state, but for
what is derived from a mesh alone (its edges, an eroded copy, its manifold3d solid),
which a pair's queries along each direction would otherwise derive again: that is kept
for the last meshes seen, by the arrays themselves (see :func:`_derived`). Meshes are
given as ``vertices : (n, 3) float`` and ``faces : (m, 3) int`` with outward-facing,
counter-clockwise triangles (the convention of manifold3d and trimesh). Lengths are mm.

The central query is :func:`free_distance`: how far solid A can translate along ``d``
before its interior meets the interior of solid B. It is exact for the polyhedra given:
the first contact of two translating polyhedra is a vertex of one meeting a face of the
other, or an edge meeting an edge, so those events are enumerated in closed form, and
each candidate is confirmed by a penetration test just past it: manifold3d's boolean
decides the clear cases (no common volume, or a plainly positive one) and a strict
numpy test the slivers in between. :func:`collides` answers only whether A ever meets
B, trying a few translations with the boolean before the events. Touching and sliding
contact (a face grazed by the motion) is not a collision; see :mod:`archimedes.constants`
for the tolerance model.
"""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from ..arrays import unique_rows
from ..boxes import box_pairs
from ..constants import tol
from ..model.csg import arrays_to_manifold
from ..transforms import basis, cross

_CHUNK = 1 << 20  # pair evaluations per numpy block
_DERIVED = 16     # meshes whose derived data is kept, per function (a pair's, and then some)


def _derived(fn):
    """``fn`` of mesh arrays (and plain values), answered once for the same arrays: the
    key is the arrays' identity, each kept with its answer so that it cannot be reused
    for another array, and answers that are arrays are made read-only. The modeler's
    meshes are never changed in place. Only what is asked of the same meshes again is
    worth it: a bisection over depths, or meshes made for one query, go to the function
    itself."""
    from collections import OrderedDict
    from functools import wraps

    cache: OrderedDict = OrderedDict()

    @wraps(fn)
    def wrapper(*args):
        key = tuple(id(a) if isinstance(a, np.ndarray) else a for a in args)
        hit = cache.get(key)
        # the arrays the very ones (an id can be reused), the plain values equal (a depth
        # worked out anew each call is another float object)
        if hit is not None and all(x is y if isinstance(y, np.ndarray) else x == y for x, y in zip(hit[0], args)):
            cache.move_to_end(key)
            return hit[1]
        out = fn(*args)
        if isinstance(out, np.ndarray):
            out.flags.writeable = False
        remember(args, out)
        return out

    def remember(args: tuple, out) -> None:
        """Keep ``out`` as the answer for ``args`` (the most recently used)."""
        key = tuple(id(a) if isinstance(a, np.ndarray) else a for a in args)
        cache[key] = (args, out)
        cache.move_to_end(key)
        if len(cache) > _DERIVED:
            cache.popitem(last=False)

    wrapper.remember = remember
    return wrapper


def unit(v) -> np.ndarray:
    """Return ``v`` scaled to unit length (a zero vector raises ``ValueError``)."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise ValueError("zero-length direction")
    return v / n


def distance_inside(q: np.ndarray, ring: np.ndarray) -> float:
    """Distance from 2D point ``q`` to the boundary of the convex polygon ``ring : (k, 2)``
    (either winding); negative when ``q`` is outside."""
    return distance_within(q, inward_edges(ring))


def inward_edges(ring: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The edges of the convex polygon ``ring : (k, 2)`` (either winding) as
    :func:`distance_within` takes them: each edge's first corner and its unit normal
    pointing in (edges of zero length left out). Worked out once for a polygon that
    many points are measured against."""
    ring = np.asarray(ring, float)
    area2 = np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
    if area2 < 0:
        ring = ring[::-1]
    p0 = ring
    e = np.roll(ring, -1, axis=0) - p0
    length = np.linalg.norm(e, axis=1)
    ok = length > 1e-12
    inward = np.c_[-e[ok, 1], e[ok, 0]] / length[ok, None]      # counter-clockwise: left is in
    return p0[ok], inward


def distance_within(q: np.ndarray, edges: tuple[np.ndarray, np.ndarray]) -> float:
    """:func:`distance_inside` of 2D point ``q`` from the polygon's :func:`inward_edges`."""
    corners, inward = edges
    return float(np.min(np.einsum("ij,ij->i", np.asarray(q, float) - corners, inward)))


def triangles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Corner coordinates, ``(m, 3, 3)`` float."""
    return np.asarray(vertices, float)[np.asarray(faces)]


def face_normals(tris: np.ndarray) -> np.ndarray:
    """Unit outward normals of ``tris : (m, 3, 3)``, ``(m, 3)``; degenerate faces get 0."""
    n = cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 1e-15)


def face_areas(tris: np.ndarray) -> np.ndarray:
    """Areas of ``tris : (m, 3, 3)``, ``(m,)``."""
    return 0.5 * np.linalg.norm(cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)


@_derived
def mesh_edges(faces: np.ndarray) -> np.ndarray:
    """Unique undirected edges ``(e, 2)`` of a triangle mesh, sorted."""
    f = np.asarray(faces)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e.sort(axis=1)
    return unique_rows(e)


@_derived
def feature_edges(vertices: np.ndarray, faces: np.ndarray, cos_flat: float = 1 - 1e-9) -> np.ndarray:
    """Edges ``(e, 2)`` between faces that are not coplanar (drops triangulation diagonals)."""
    f = np.asarray(faces)
    tris = triangles(vertices, f)
    normals = face_normals(tris)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    owner = np.tile(np.arange(len(f)), 3)
    e_sorted = np.sort(e, axis=1)
    order = np.lexsort((e_sorted[:, 1], e_sorted[:, 0]))
    e_sorted, owner = e_sorted[order], owner[order]
    same = np.all(e_sorted[1:] == e_sorted[:-1], axis=1)
    pair_a = np.flatnonzero(same)
    flat = np.einsum("ij,ij->i", normals[owner[pair_a]], normals[owner[pair_a + 1]]) > cos_flat
    keep = np.ones(len(e_sorted), bool)
    keep[pair_a[flat]] = False
    keep[pair_a[flat] + 1] = False
    return unique_rows(e_sorted[keep])


def ray_hits(origins: np.ndarray, direction: np.ndarray, tris: np.ndarray, eps: float = 1e-9):
    """Intersect rays with triangles (Moller-Trumbore, both sides, boundary inclusive).

    Parameters
    ----------
    origins : (k, 3) float
    direction : (3,) or (k, 3) float
        One direction for all rays, or one per ray; ``t`` is in units of its length.
    tris : (m, 3, 3) float

    Returns
    -------
    ray, tri : (h,) int
        Index pairs of the hits.
    t : (h,) float
        Ray parameter of each hit (may be negative: the line, not only the ray).
    """
    origins = np.asarray(origins, float)
    d = np.broadcast_to(np.asarray(direction, float), origins.shape)
    if len(origins) == 0 or len(tris) == 0:
        empty = np.zeros(0, int)
        return empty, empty, np.zeros(0)
    # Moller-Trumbore's triple products, each split into a part of the ray and a part of
    # the triangle, so that every ray meets every triangle in a matrix product:
    # det = -d.n, u det = (o x d).e2 - d.(e2 x v0), v det = (d x o).e1 - d.(v0 x e1),
    # t det = o.n - v0.n, with n = e1 x e2 and o, v0 taken from the triangles' centre
    centre = 0.5 * (tris.min(axis=(0, 1)) + tris.max(axis=(0, 1)))
    v0 = tris[:, 0] - centre
    e1 = tris[:, 1] - tris[:, 0]
    e2 = tris[:, 2] - tris[:, 0]
    n = cross(e1, e2)
    e2_v0, v0_e1, v0_n = cross(e2, v0).T, cross(v0, e1).T, np.einsum("ij,ij->i", v0, n)
    e1, e2, n = e1.T, e2.T, n.T
    rays, tri_idx, ts = [], [], []
    step = max(1, _CHUNK // max(1, len(tris)))
    for start in range(0, len(origins), step):
        o, dk = origins[start:start + step] - centre, d[start:start + step]
        det = -(dk @ n)
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        u = (cross(o, dk) @ e2 - dk @ e2_v0) * inv
        v = (cross(dk, o) @ e1 - dk @ v0_e1) * inv
        t = (o @ n - v0_n) * inv
        hit = ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps)
        k, m = np.nonzero(hit)
        rays.append(k + start)
        tri_idx.append(m)
        ts.append(t[k, m])
    return np.concatenate(rays), np.concatenate(tri_idx), np.concatenate(ts)


def ray_passes_through(origins: np.ndarray, direction: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Whether each ray from ``origins : (k, 3)`` along ``direction`` (one ``(3,)`` for
    all, or ``(k, 3)``) crosses the interior of the closed mesh ``tris`` (grazing its
    faces, edges or vertices does not count).

    The ray meets the solid in intervals between consecutive hits; it passes through
    the interior when the middle of such an interval lies inside. ``(k,)`` bool. Only
    the rays that meet the mesh's bounding box (:func:`rays_meet_box`) are tested
    against its triangles: a weld's cone of rays misses most of the parts it is asked
    about.
    """
    origins = np.asarray(origins, float)
    out = np.zeros(len(origins), bool)
    if len(tris) == 0:
        return out
    d = np.broadcast_to(np.asarray(direction, float), origins.shape)
    near = np.flatnonzero(rays_meet_box(origins, d, tris.min(axis=(0, 1)), tris.max(axis=(0, 1))))
    origins, d = origins[near], d[near]        # the rays tested (``near`` their places in ``out``)
    ray, _, t = ray_hits(origins, d, tris)
    keep = t > 0
    ray, t = ray[keep], np.round(t[keep], 9)
    # each ray's distinct hits in order; the middle of each gap between neighbours
    order = np.lexsort((t, ray))
    ray, t = ray[order], t[order]
    distinct = np.ones(len(t), bool)
    distinct[1:] = (ray[1:] != ray[:-1]) | (t[1:] != t[:-1])
    ray, t = ray[distinct], t[distinct]
    gap = np.flatnonzero(ray[1:] == ray[:-1])
    if len(gap):
        owner = ray[gap]
        mids = origins[owner] + (0.5 * (t[gap] + t[gap + 1]))[:, None] * d[owner]
        out[near[owner[winding_numbers(mids, tris) > 0.9]]] = True
    return out


def rays_meet_box(origins: np.ndarray, directions: np.ndarray, lo, hi) -> np.ndarray:
    """Whether each ray from ``origins : (k, 3)`` along ``directions : (k, 3)`` may meet
    the box ``[lo, hi]`` (the slab test, on the box widened by a margin far above
    rounding; a ray the test cannot decide, along a face of it, counts as meeting it).
    ``(k,)`` bool."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    margin = 1e-6 * (1.0 + float(np.max(np.abs(np.r_[lo, hi]))))
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (lo - margin - origins) / directions
        b = (hi + margin - origins) / directions
    enter = np.minimum(a, b).max(axis=1)
    leave = np.maximum(a, b).min(axis=1)
    return ~(leave < np.maximum(enter, 0.0))


def winding_numbers(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Generalised winding number of ``points : (k, 3)`` w.r.t. the closed mesh ``tris``.

    1 inside, 0 outside, 0.5 on a face (Van Oosterom-Strackee solid angles). ``(k,)``.
    """
    points = np.asarray(points, float)
    out = np.zeros(len(points))
    if len(points) == 0 or len(tris) == 0:
        return out
    step = max(1, _CHUNK // max(1, len(tris)))
    for start in range(0, len(points), step):
        p = points[start:start + step]
        a = tris[None, :, 0] - p[:, None]
        b = tris[None, :, 1] - p[:, None]
        c = tris[None, :, 2] - p[:, None]
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        num = np.einsum("kmj,kmj->km", a, cross(b, c))
        den = (la * lb * lc + np.einsum("kmj,kmj->km", a, b) * lc
               + np.einsum("kmj,kmj->km", b, c) * la + np.einsum("kmj,kmj->km", c, a) * lb)
        out[start:start + step] = np.arctan2(num, den).sum(axis=1) / (2 * np.pi)
    return out


def _inner_samples(tris: np.ndarray, depth: float) -> np.ndarray:
    """Points just inside a solid: each face's centroid and corners (pulled 1% towards the
    centroid), pushed ``depth`` along the inward normal. ``(4 m, 3)``.

    A point exactly on a face has no well-defined winding number; a point pushed inside
    its own solid does, and it lies inside another solid only if the interiors overlap.
    """
    c = tris.mean(axis=1, keepdims=True)
    pts = np.concatenate([c, tris + 0.01 * (c - tris)], axis=1)   # (m, 4, 3)
    pts = pts - depth * face_normals(tris)[:, None, :]
    return pts.reshape(-1, 3)


def _strict_crossings(seg_a: np.ndarray, seg_b: np.ndarray, tris: np.ndarray, eps: float) -> bool:
    """True if any segment crosses a triangle's interior strictly (not merely touching)."""
    if len(seg_a) == 0 or len(tris) == 0:
        return False
    normals = face_normals(tris)
    offsets = np.einsum("ij,ij->i", normals, tris[:, 0])
    e1 = tris[:, 1] - tris[:, 0]
    e2 = tris[:, 2] - tris[:, 0]
    # a segment crosses a triangle only where their boxes meet: pair those (a grid hash)
    pair_k, pair_m = box_pairs(np.minimum(seg_a, seg_b), np.maximum(seg_a, seg_b), tris.min(axis=1),
                               tris.max(axis=1), eps)
    for start in range(0, len(pair_k), _CHUNK):
        k, m = pair_k[start:start + _CHUNK], pair_m[start:start + _CHUNK]
        p, q = seg_a[k], seg_b[k]
        dp = np.einsum("ij,ij->i", p, normals[m]) - offsets[m]
        dq = np.einsum("ij,ij->i", q, normals[m]) - offsets[m]
        cross = ((dp > eps) & (dq < -eps)) | ((dp < -eps) & (dq > eps))
        if not cross.any():
            continue
        k, m, p, q, dp, dq = k[cross], m[cross], p[cross], q[cross], dp[cross], dq[cross]
        s = dp / (dp - dq)
        x = p + s[:, None] * (q - p) - tris[m, 0]
        # barycentric coordinates of x in triangle m
        d00 = np.einsum("ij,ij->i", e1[m], e1[m])
        d01 = np.einsum("ij,ij->i", e1[m], e2[m])
        d11 = np.einsum("ij,ij->i", e2[m], e2[m])
        d20 = np.einsum("ij,ij->i", x, e1[m])
        d21 = np.einsum("ij,ij->i", x, e2[m])
        den = d00 * d11 - d01 * d01
        good = den > 1e-20
        v = np.where(good, (d11 * d20 - d01 * d21) / np.where(good, den, 1), -1)
        w = np.where(good, (d00 * d21 - d01 * d20) / np.where(good, den, 1), -1)
        edge_len = np.sqrt(np.maximum(d00, d11))
        margin = eps / np.maximum(edge_len, 1e-12)
        if np.any(good & (v > margin) & (w > margin) & (v + w < 1 - margin)):
            return True
    return False


@_derived
def _solid(vertices, faces) -> "_Solid":
    return _Solid(vertices, faces)


class _Solid:
    """A closed mesh with the features the penetration test needs, computed once."""

    def __init__(self, vertices, faces):
        self.v = np.asarray(vertices, float)
        self.f = np.asarray(faces)
        self.tris = triangles(self.v, self.f)
        self.edges = mesh_edges(self.f)
        self.samples = _inner_samples(self.tris, 0.1 * tol.contact * 1e-3)

    def moved(self, offset):
        """Segments, triangles and samples translated by ``offset``."""
        v = self.v + offset
        return v[self.edges[:, 0]], v[self.edges[:, 1]], self.tris + offset, self.samples + offset


def _box_mask(lo_pts, hi_pts, lo, hi, eps):
    """Rows whose box [lo_pts, hi_pts] meets the box [lo, hi] (expanded by eps)."""
    return np.all(lo_pts <= hi + eps, axis=1) & np.all(hi_pts >= lo - eps, axis=1)


def _penetrates(a: _Solid, b: _Solid, offset, eps: float) -> bool:
    pa, qa, ta, sa = a.moved(offset)
    pb, qb, tb, sb = b.moved(np.zeros(3))
    lo = np.maximum(ta.reshape(-1, 3).min(0), tb.reshape(-1, 3).min(0))
    hi = np.minimum(ta.reshape(-1, 3).max(0), tb.reshape(-1, 3).max(0))
    if np.any(lo > hi + eps):
        return False                      # the boxes do not even meet
    # only features inside the common box can take part in an overlap
    ea = _box_mask(np.minimum(pa, qa), np.maximum(pa, qa), lo, hi, eps)
    eb = _box_mask(np.minimum(pb, qb), np.maximum(pb, qb), lo, hi, eps)
    fa = _box_mask(ta.min(axis=1), ta.max(axis=1), lo, hi, eps)
    fb = _box_mask(tb.min(axis=1), tb.max(axis=1), lo, hi, eps)
    if _strict_crossings(pa[ea], qa[ea], tb[fb], eps) or _strict_crossings(pb[eb], qb[eb], ta[fa], eps):
        return True
    # winding numbers need the whole closed mesh, but only for points in the common box
    ia = _box_mask(sa, sa, lo, hi, eps)
    if ia.any() and np.any(winding_numbers(sa[ia], tb) > 0.95):
        return True
    ib = _box_mask(sb, sb, lo, hi, eps)
    return bool(ib.any() and np.any(winding_numbers(sb[ib], ta) > 0.95))


def penetrates(va: np.ndarray, fa: np.ndarray, vb: np.ndarray, fb: np.ndarray,
               eps: float | None = None) -> bool:
    """Whether the interiors of closed meshes A and B overlap (touching does not count).

    True when an edge of one crosses a face of the other strictly, or a point just inside
    one (see :func:`_inner_samples`) lies inside the other.
    """
    eps = tol.contact * 1e-3 if eps is None else eps
    return _penetrates(_solid(np.asarray(va, float), np.asarray(fa)), _solid(np.asarray(vb, float), np.asarray(fb)),
                       np.zeros(3), eps)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Angle-weighted unit vertex normals, ``(n, 3)``."""
    v = np.asarray(vertices, float)
    f = np.asarray(faces)
    tris = v[f]
    fn = face_normals(tris)
    out = np.zeros_like(v)
    for i in range(3):
        a = tris[:, (i + 1) % 3] - tris[:, i]
        b = tris[:, (i + 2) % 3] - tris[:, i]
        cos = np.einsum("ij,ij->i", a, b) / np.maximum(
            np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-30)
        np.add.at(out, f[:, i], fn * np.arccos(np.clip(cos, -1, 1))[:, None])
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.divide(out, length, out=np.zeros_like(out), where=length > 1e-15)


def shrink(vertices: np.ndarray, faces: np.ndarray, depth: float) -> np.ndarray:
    """Vertices moved ``depth`` inwards along their normals: a slightly eroded solid.

    Used so that surfaces in contact (within the contact tolerance) separate instead of
    producing degenerate touching events. ``depth`` must be far below the feature size.
    """
    return np.asarray(vertices, float) - depth * vertex_normals(vertices, faces)


def _aabb(v):
    return v.min(axis=0), v.max(axis=0)


def free_distance(va: np.ndarray, fa: np.ndarray, vb: np.ndarray, fb: np.ndarray,
                  direction, contact: float | None = None, snap: bool = True) -> float:
    """How far solid A translates along ``direction`` before it penetrates solid B.

    Parameters
    ----------
    va, vb : (n, 3) float
        Vertices of A and B in one frame.
    fa, fb : (m, 3) int
        Their triangles.
    direction : (3,) float
        Direction of A's motion (normalised here).
    contact : float, optional
        Contact tolerance (mm); defaults to ``tol.contact``.
    snap : bool
        Refine the distance to the un-eroded contact (exact to 1e-6 mm); without it the
        answer may be up to ``contact / 2`` long, which is enough to know *whether* A
        collides.

    Returns
    -------
    float
        ``0.0`` when A is blocked at once, ``inf`` when A never meets B.
    """
    contact = tol.contact if contact is None else contact
    d = unit(direction)
    va, vb = np.asarray(va, float), np.asarray(vb, float)
    fa, fb = np.asarray(fa), np.asarray(fb)
    lo_a, hi_a = _aabb(va)
    lo_b, hi_b = _aabb(vb)
    # Broad phase: A's bounding box swept along d (to infinity) against B's box.
    big = 1e9
    sweep_lo = np.where(d < -1e-12, -big, lo_a)
    sweep_hi = np.where(d > 1e-12, big, hi_a)
    if np.any(sweep_hi < lo_b - contact) or np.any(sweep_lo > hi_b + contact):
        return float("inf")

    # Erode A by half the contact tolerance: touching and sliding contacts become gaps,
    # so only motions that really cut into B produce contact events.
    va_in = _eroded(va, fa, 0.5 * contact)
    times = _contact_events(va_in, fa, vb, fb, d, -contact)
    # Cluster candidate times on a grid of contact/10, so that every probe below goes
    # deeper than the strict tests' epsilon.
    grid = 0.1 * contact
    times = np.unique(np.round(np.maximum(times, 0.0) / grid)) * grid
    if len(times) == 0:
        return float("inf")
    # Penetration can only start at a candidate time, and its status is constant between
    # consecutive candidates: probe just past each one, in order.
    solid_a, solid_b = _solid(va_in, fa), _solid(vb, fb)
    man_a, man_b = _manifold_of(va_in, fa), _manifold_of(vb, fb)
    eps = contact * 1e-3
    nxt = np.append(times[1:], np.inf)
    for t0, t1 in zip(times, nxt):
        step = min(contact, 0.5 * (t1 - t0))
        if _overlaps(man_a, man_b, solid_a, solid_b, (t0 + step) * d, eps):
            if not snap:
                return float(t0)
            # The eroded A meets B up to contact/2 late: snap to the first contact event of
            # the true A in that window.
            exact = _contact_events(va, fa, vb, fb, d, -contact)
            exact = exact[(exact >= t0 - contact) & (exact <= t0 + grid)]
            return float(max(0.0, exact.min())) if len(exact) else float(t0)
    return float("inf")


# a common volume (mm^3) above this is a penetration without further test
CLEAR_OVERLAP = 1e-6


def free_within(va: np.ndarray, fa: np.ndarray, vb: np.ndarray, fb: np.ndarray, direction, limit: float,
                contact: float | None = None) -> bool:
    """Whether ``free_distance(va, fa, vb, fb, direction, contact) <= limit``, often
    without computing it: when A, eroded as :func:`free_distance` erodes it, already
    holds a plain common volume with B moved a little short of ``limit`` (short by more
    than the snap to the first contact can add), the distance is at most that."""
    contact = tol.contact if contact is None else contact
    d = unit(direction)
    t = limit - 2 * (0.1 * contact)
    if t > 0:
        man_a, man_b = _manifold_of(_eroded(va, fa, 0.5 * contact), fa), _manifold_of(vb, fb)
        if man_a is not None and man_b is not None:
            common = man_a.translate(tuple(float(x) for x in t * d)) ^ man_b
            if not common.is_empty() and common.volume() > CLEAR_OVERLAP:
                return True
    return bool(free_distance(va, fa, vb, fb, d, contact) <= limit)


def overlap_depth(va: np.ndarray, fa: np.ndarray, vb: np.ndarray, fb: np.ndarray, upto: float) -> float:
    """How deep solids A and B overlap: the least inward offset of A's surface (along its
    vertex normals) that leaves them no common volume, to 1 % of ``upto`` by bisection.
    ``0.0`` when they do not overlap, ``inf`` when even an offset of ``upto`` leaves a
    common volume (they interpenetrate more deeply than that)."""
    man_b = _manifold_of(vb, fb)

    def common(depth):
        man_a = _manifold(shrink(va, fa, depth), fa) if depth > 0 else _manifold_of(va, fa)
        if man_a is None or man_b is None:
            return np.inf
        return (man_a ^ man_b).volume()

    if common(0.0) <= CLEAR_OVERLAP:
        return 0.0
    if common(upto) > CLEAR_OVERLAP:
        return float("inf")
    lo, hi = 0.0, upto
    while hi - lo > 0.01 * upto:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if common(mid) > CLEAR_OVERLAP else (lo, mid)
    return hi


def _manifold(vertices, faces) -> mf.Manifold | None:
    """The mesh as a manifold3d solid, or ``None`` if manifold3d does not take it."""
    try:
        return arrays_to_manifold(vertices, faces)
    except ValueError:
        return None


# the eroded copy and the solid of the meshes a pair's queries ask along every direction
_eroded = _derived(shrink)
_manifold_of = _derived(_manifold)


def known_solid(vertices: np.ndarray, faces: np.ndarray, solid: mf.Manifold) -> None:
    """Let the queries on the mesh ``(vertices, faces)``, these very arrays, use
    ``solid``: its manifold3d solid, made from them elsewhere (a part's own), rather
    than build it again."""
    _manifold_of.remember((vertices, faces), solid)


def _overlaps(man_a, man_b, a: _Solid, b: _Solid, offset, eps: float) -> bool:
    """Whether A moved by ``offset`` penetrates B: an exact boolean answers when the
    common volume is empty or plainly positive, :func:`_penetrates` otherwise."""
    if man_a is not None and man_b is not None:
        common = man_a.translate(tuple(float(x) for x in offset)) ^ man_b
        if common.is_empty():
            return False
        if common.volume() > CLEAR_OVERLAP:
            return True
    return _penetrates(a, b, offset, eps)


def collides(va: np.ndarray, fa: np.ndarray, vb: np.ndarray, fb: np.ndarray, direction,
             contact: float | None = None) -> bool:
    """Whether solid A translating along ``direction`` (any distance) cuts into solid B.

    The translation halfway across the range where the two can meet is tried first with
    manifold3d's boolean: a plain common volume there proves the collision (a pin moved
    sideways in its hole; on the bundled and the real-CAD models all but 14 of the
    collisions are found so). Otherwise :func:`free_distance` decides, exactly: more
    probes found those 14 too, at the cost of six booleans for every pair that does not
    collide (the arbor leaving the wheel's disks upwards).
    """
    contact = tol.contact if contact is None else contact
    d = unit(direction)
    va, vb = np.asarray(va, float), np.asarray(vb, float)
    along_a, along_b = va @ d, vb @ d
    t_lo, t_hi = max(0.0, along_b.min() - along_a.max()), along_b.max() - along_a.min()
    if t_hi > t_lo:
        man_a, man_b = _manifold_of(_eroded(va, fa, 0.5 * contact), fa), _manifold_of(vb, fb)
        if man_a is not None and man_b is not None:
            t = t_lo + 0.5 * (t_hi - t_lo)
            common = man_a.translate(tuple(float(x) for x in t * d)) ^ man_b
            if not common.is_empty() and common.volume() > CLEAR_OVERLAP:
                return True
    return bool(np.isfinite(free_distance(va, fa, vb, fb, d, contact, snap=False)))


def _contact_events(va, fa, vb, fb, d, t_min) -> np.ndarray:
    """Times at which a vertex of A meets a face of B it enters, a vertex of B meets a face
    of A, or an edge of A meets an edge of B, as A translates along unit ``d``.

    Only features whose silhouettes across ``d`` can meet are paired: a vertex with the
    faces whose projected boxes hold it, an edge with the edges whose projected boxes
    meet its own (a grid hash, :func:`~archimedes.boxes.box_pairs`, rather than every
    vertex against every face)."""
    across = np.stack(basis(d), axis=1)                 # (3, 2): coordinates across d
    ta, tb = triangles(va, fa), triangles(vb, fb)
    na, nb = face_normals(ta), face_normals(tb)
    pa2, pb2 = va @ across, vb @ across
    lo = np.maximum(pa2.min(0), pb2.min(0)) - tol.contact
    hi = np.minimum(pa2.max(0), pb2.max(0)) + tol.contact
    if np.any(lo > hi):
        return np.zeros(0)
    # the barycentric and edge-parameter tests below allow 1e-9 of a feature's length;
    # the boxes are grown by more than that, so the broad phase drops no pair they keep
    margin = 1e-6 * max(1.0, float(np.ptp(np.concatenate([pa2, pb2]), axis=0).max()))

    def flat(x2):                                        # 2D boxes as 3D ones, z = 0
        return np.c_[x2, np.zeros(len(x2))]

    def vertex_face(points, points2, tris, normals, direction, sense):
        # only faces that the points enter: walls along d, and faces looking away, never
        # are (this also drops the many walls that a grid hash would pair with every
        # vertex stacked above them)
        entered = sense * (normals @ d) > tol.parallel
        tris, normals = tris[entered], normals[entered]
        t2 = tris @ across
        lo2, hi2 = t2.min(axis=1), t2.max(axis=1)
        if len(tris) == 0 or len(points) == 0:
            return np.zeros(0)
        # points stacked on one line along d (the rings of a wall) share their faces:
        # pair each line once, then every point on it
        lines, line_of = unique_rows(np.round(points2 / (0.1 * margin)), return_inverse=True)
        order = np.argsort(line_of, kind="stable")
        first = np.searchsorted(line_of[order], np.arange(len(lines)))
        count = np.diff(np.append(first, len(order)))
        at = flat(lines * (0.1 * margin))
        li, j = box_pairs(at, at, flat(lo2), flat(hi2), margin)      # (the grid sized by the faces)
        n = count[li]
        i = order[np.repeat(first[li], n) + np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)]
        j = np.repeat(j, n)
        hit, t = pair_ray_hits(points[i], direction, tris[j])
        return t[hit & (t >= t_min)]

    cands = [vertex_face(va, pa2, tb, nb, d, -1.0),
             vertex_face(vb, pb2, ta, na, -d, 1.0)]           # B moves along -d relative to A

    def across_d(v, e):                                  # edges along d meet no edge as they slide
        u = v[e[:, 1]] - v[e[:, 0]]
        return e[np.linalg.norm(cross(u, d), axis=1) > 1e-9 * np.linalg.norm(u, axis=1)]

    ea, eb = across_d(va, feature_edges(va, fa)), across_d(vb, feature_edges(vb, fb))
    ia, jb = box_pairs(flat(np.minimum(pa2[ea[:, 0]], pa2[ea[:, 1]])), flat(np.maximum(pa2[ea[:, 0]], pa2[ea[:, 1]])),
                       flat(np.minimum(pb2[eb[:, 0]], pb2[eb[:, 1]])), flat(np.maximum(pb2[eb[:, 0]], pb2[eb[:, 1]])),
                       margin)
    ea, eb = ea[ia], eb[jb]
    cands.append(_edge_edge_pair_times(va[ea[:, 0]], va[ea[:, 1]] - va[ea[:, 0]],
                                       vb[eb[:, 0]], vb[eb[:, 1]] - vb[eb[:, 0]], d, t_min))
    return np.concatenate(cands)


def pair_ray_hits(origins, direction, tris, eps: float = 1e-9):
    """Moller-Trumbore for ray ``k`` from ``origins[k]`` along ``direction`` (one
    ``(3,)`` for all, or ``(k, 3)``) against triangle ``tris[k]`` (both sides, boundary
    inclusive): ``(hit, t)``, each ``(k,)``."""
    d = np.asarray(direction, float)
    e1 = tris[:, 1] - tris[:, 0]
    e2 = tris[:, 2] - tris[:, 0]
    pvec = cross(d if d.ndim == 2 else d[None], e2)
    det = np.einsum("kj,kj->k", e1, pvec)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = origins - tris[:, 0]
    u = np.einsum("kj,kj->k", tvec, pvec) * inv
    qvec = cross(tvec, e1)
    v = (np.einsum("kj,kj->k", qvec, d) if d.ndim == 2 else qvec @ d) * inv
    t = np.einsum("kj,kj->k", e2, qvec) * inv
    return ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps), t


def _edge_edge_pair_times(pa, ua, pb, ub, d, t_min):
    """Times t at which edge ``k`` of A (pa + s ua), translated by t d, meets edge ``k``
    of B (pb + r ub)."""
    if len(pa) == 0:
        return np.zeros(0)
    w = pb - pa
    vxd = cross(ub, d)
    det = -np.einsum("kj,kj->k", ua, vxd)
    scale = np.linalg.norm(ua, axis=1) * np.linalg.norm(ub, axis=1)
    ok = np.abs(det) > 1e-9 * scale
    safe = np.where(ok, det, 1.0)
    s = -np.einsum("kj,kj->k", w, vxd) / safe
    r = -np.einsum("kj,kj->k", w, cross(ua, d)) / safe
    t = -np.einsum("kj,kj->k", w, cross(ua, ub)) / safe
    e = 1e-9
    good = ok & (s >= -e) & (s <= 1 + e) & (r >= -e) & (r <= 1 + e) & (t >= t_min)
    return t[good]
