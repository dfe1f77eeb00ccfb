"""The in-process modeler: manifold3d for solids and booleans, numpy for the predicates."""

from __future__ import annotations

from dataclasses import asdict, replace
from functools import lru_cache
from typing import Sequence

import manifold3d as mf
import numpy as np

from ..boxes import box_pairs, common_volume
from ..constants import model_tolerances, tol
from ..errors import InputError
from ..model.assembly import Assembly
from ..resources import knowledge
from ..transforms import apply, cross
from . import geometry as g
from .fits import FitLimits, SlidingFit, sliding_fit
from .protocol import Contact, Properties, RestingPose


def mass_properties(vertices: np.ndarray, faces: np.ndarray) -> tuple[float, np.ndarray]:
    """Volume and centroid of a closed mesh (signed tetrahedra from the origin)."""
    tris = g.triangles(vertices, faces)
    six_v = np.einsum("ij,ij->i", tris[:, 0], cross(tris[:, 1], tris[:, 2]))
    volume = six_v.sum() / 6.0
    centroid = (six_v[:, None] * tris.sum(axis=1)).sum(axis=0) / (24.0 * volume)
    return float(volume), centroid


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The minimal enclosing sphere of ``points``, by pivoting (Gaertner's miniball):
    the sphere of a few support points grows to take in the farthest point of the
    convex hull's vertices until none is outside; each step is one scan of them and an
    exact sphere of at most five points (:func:`_small_sphere`). The radius is then
    taken over every point, so that all are inside."""
    p = np.asarray(points, float)
    hull = np.asarray(mf.Manifold.hull_points(p).to_mesh64().vert_properties)[:, :3] if len(p) >= 4 else p
    pts = np.unique(np.round(hull if len(hull) >= 4 else p, 9), axis=0)   # a flat set has no hull
    c, r2, support = pts[0], 0.0, [tuple(map(float, pts[0]))]
    for _ in range(4 * len(pts) + 16):   # the radius grows at each step: few are needed
        d2 = np.einsum("ij,ij->i", pts - c, pts - c)
        k = int(np.argmax(d2))
        if d2[k] <= r2 * (1 + 1e-9) + 1e-12:
            break
        ring = [tuple(map(float, pts[k])), *support]
        centre, r2 = _small_sphere(ring, len(ring), [])
        support = [q for q in ring if _d2(q, centre) >= r2 * (1 - 1e-9) - 1e-12]
        c = np.asarray(centre)
    return c, float(np.sqrt(np.max(np.einsum("ij,ij->i", p - c, p - c))))


def _d2(a: tuple, b: tuple) -> float:
    return (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2


def _small_sphere(pts: list[tuple], n: int, boundary: list[tuple]) -> tuple[tuple, float]:
    """Centre and squared radius of the smallest sphere around ``pts[:n]`` (a handful)
    with the ``boundary`` points on its surface (Welzl's recursion): each point outside
    the sphere so far joins the boundary for the points before it."""
    c, r2 = _circumsphere(boundary)
    for i in range(n):
        if len(boundary) == 4:
            break
        if _d2(pts[i], c) > r2 * (1 + 1e-9) + 1e-12:
            c, r2 = _small_sphere(pts, i, boundary + [pts[i]])
    return c, r2


def _circumsphere(boundary: list[tuple]) -> tuple[tuple, float]:
    """The smallest sphere with every point of ``boundary`` (at most 4) on its surface:
    centre ``a + sum_k t_k (p_k - a)``, equidistant from all, so ``(2 G) t = diag(G)``
    with ``G`` the Gram matrix of the edges from ``a`` (solved by Cramer's rule, or in
    the least-squares sense when the points are (nearly) collinear or coplanar)."""
    if not boundary:
        return (0.0, 0.0, 0.0), -1.0
    a = boundary[0]
    if len(boundary) == 1:
        return a, 0.0
    e = [(p[0] - a[0], p[1] - a[1], p[2] - a[2]) for p in boundary[1:]]
    gram = [[2.0 * (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) for v in e] for u in e]
    t = _cramer(gram, [0.5 * gram[i][i] for i in range(len(e))])
    if t is None:
        edges = np.asarray(e)
        g = edges @ edges.T
        t = np.linalg.lstsq(2 * g, np.diag(g), rcond=None)[0].tolist()
    c = tuple(a[j] + sum(t[i] * e[i][j] for i in range(len(e))) for j in range(3))
    return c, max(_d2(p, c) for p in boundary)


def _cramer(m: list[list[float]], r: list[float]) -> list[float] | None:
    """``m x = r`` for ``m`` of size 1 to 3, or ``None`` when ``m`` is (nearly) singular."""
    n = len(m)
    if n == 1:
        return [r[0] / m[0][0]] if m[0][0] > 0 else None
    if n == 2:
        (a, b), (c, d) = m
        det, scale = a * d - b * c, abs(a * d) + abs(b * c)
        if not abs(det) > 1e-12 * scale:
            return None
        return [(r[0] * d - b * r[1]) / det, (a * r[1] - r[0] * c) / det]
    (a, b, c), (d, e, f), (g, h, i) = m
    co = (e * i - f * h, d * i - f * g, d * h - e * g)
    det = a * co[0] - b * co[1] + c * co[2]
    scale = abs(a * e * i) + abs(b * f * g) + abs(c * d * h) + abs(c * e * g) + abs(b * d * i) + abs(a * f * h)
    if not abs(det) > 1e-12 * scale:
        return None
    x = (r[0] * co[0] - b * (r[1] * i - f * r[2]) + c * (r[1] * h - e * r[2])) / det
    y = (a * (r[1] * i - f * r[2]) - r[0] * co[1] + c * (d * r[2] - r[1] * g)) / det
    z = (a * (e * r[2] - r[1] * h) - b * (d * r[2] - r[1] * g) + r[0] * co[2]) / det
    return [x, y, z]


class ManifoldModeler:
    """Answers :class:`~archimedes.modeler.protocol.Modeler` queries for one assembly."""

    def __init__(self, assembly: Assembly):
        self.assembly = assembly
        self._parts = assembly.parts
        # answers of pair queries, in the first part's frame, by what they depend on
        self._local_contacts: dict[tuple, list[Contact]] = {}
        self._local_along: dict[tuple, float | bool] = {}
        self._poses: dict[tuple, tuple[RestingPose, ...]] = {}
        self._shapes: dict[tuple, tuple] = {}
        self._overlaps: dict[tuple, float] = {}
        self._rays: dict[tuple, np.ndarray] = {}
        self._pair_keys: dict[tuple[str, str], tuple] = {}
        self._directions: dict[bytes, tuple] = {}
        self._locals: dict[tuple, bytes] = {}
        self._footprints: dict[tuple, tuple] = {}
        limits = model_tolerances()
        self.gap = limits.gap
        self.overlap_limit = limits.overlap_depth
        self.fit_limits = FitLimits(limits.fit_lateral, limits.fit_lateral_fraction,
                                    limits.fit_min_engagement, limits.fit_pitch, 0.0, limits.fit_free)

    # --- bookkeeping ------------------------------------------------------------------
    def part_names(self) -> list[str]:
        return list(self._parts)

    def _part(self, name: str):
        try:
            return self._parts[name]
        except KeyError:
            raise InputError(f"unknown part '{name}'", self.assembly.name) from None

    def _mesh(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        p = self._part(name)
        return p.design_vertices, p.faces

    def _solid_mesh(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """The part's mesh, whose manifold3d solid the geometry's queries then take from
        the part (built once, as the pair's interference test builds it anyway)."""
        p = self._part(name)
        g.known_solid(p.design_vertices, p.faces, p.solid)
        return p.design_vertices, p.faces

    # --- queries ----------------------------------------------------------------------
    def interference(self, a: str, b: str) -> float:
        return float((self._part(a).solid ^ self._part(b).solid).volume())

    def free_distance(self, a: str, b: str, direction: Sequence[float]) -> float:
        return self._free_distance(a, b, tuple(float(x) for x in g.unit(direction)))

    @lru_cache(maxsize=100_000)
    def _free_distance(self, a: str, b: str, d: tuple) -> float:
        if b < a:        # a along d meets b where b along -d meets a: one answer serves both
            return self._free_distance(b, a, tuple(0.0 - x for x in d))
        return self._along(a, b, d, g.free_distance)

    def free_within(self, a: str, b: str, direction: Sequence[float], limit: float) -> bool:
        """Whether ``free_distance(a, b, direction) <= limit`` (:func:`~.geometry.free_within`)."""
        return self._free_within(a, b, tuple(float(x) for x in g.unit(direction)), float(limit))

    @lru_cache(maxsize=100_000)
    def _free_within(self, a: str, b: str, d: tuple, limit: float) -> bool:
        if b < a:        # the same distance, seen from b
            return self._free_within(b, a, tuple(0.0 - x for x in d), limit)
        return self._along(a, b, d, _within(limit))

    def _along(self, a: str, b: str, d: tuple, query):
        """``query(va, fa, vb, fb, d, contact)`` for the pair, once for all congruent
        pairs. Parts whose mating faces overlap by tessellation (the loader lets through
        overlaps thinner than the overlap tolerance) are tested with a contact tolerance
        that erodes the overlap away, so that it reads as touching."""
        key = self._pair_key(a, b) + (self._local(a, d), query.__name__)
        if key not in self._local_along:
            contact = max(tol.contact, 2.2 * self._overlap_depth(a, b) + tol.contact)
            self._local_along[key] = query(*self._solid_mesh(a), *self._solid_mesh(b), d, contact)
        return self._local_along[key]

    def _overlap_depth(self, a: str, b: str) -> float:
        """How deep (mm) the two parts overlap in the assembled pose: 0 when they do not,
        and 0 past the overlap tolerance (the loader refuses such a model, unless told
        not to check; then the overlap blocks as material does)."""
        key = self._pair_key(a, b)
        if key not in self._overlaps:
            depth = 0.0
            # boxes that share less than the interference tolerance cannot hold a larger
            # common volume: their parts are not intersected
            if common_volume(self._part(a).bounds, self._part(b).bounds) > 0.5 * tol.interference \
                    and (self._part(a).solid ^ self._part(b).solid).volume() > tol.interference:
                depth = g.overlap_depth(*self._solid_mesh(a), *self._solid_mesh(b), self.overlap_limit)
            self._overlaps[key] = depth if np.isfinite(depth) else 0.0
        return self._overlaps[key]

    def _local(self, a: str, d) -> bytes:
        """The unit vector ``d`` in ``a``'s frame, rounded: what a pair query's answer,
        kept in a's frame, is keyed by. Worked out once for parts turned exactly alike and
        the same direction (by its bits)."""
        rotation = self._part(a).world_from_part[:3, :3]
        key = (rotation.tobytes(), np.asarray(d, float).tobytes())
        found = self._locals.get(key)
        if found is None:
            found = self._locals[key] = _rounded(rotation.T @ np.asarray(d, float)).tobytes()
        return found

    def _direction(self, direction) -> tuple[np.ndarray, tuple]:
        """``direction`` made a unit vector, and that as a tuple: worked out once for each
        direction, by its bits (the planner asks for the fits of every part it places along
        each of its ways out)."""
        key = np.asarray(direction, float).tobytes()
        found = self._directions.get(key)
        if found is None:
            d = g.unit(direction)
            d.flags.writeable = False
            found = self._directions[key] = (d, _t(d))
        return found

    def fit(self, a: str, b: str, direction: Sequence[float]) -> Contact | None:
        d, axis = self._direction(direction)
        world_from_a = self._part(a).world_from_part
        key = self._pair_key(a, b) + (self._local(a, d), "fit")
        if key not in self._local_along:         # kept in a's frame, for congruent pairs
            # erode a by the pair's tessellation overlap only (exact parts are not eroded)
            limits = replace(self.fit_limits, overlap_mm=1.1 * self._overlap_depth(a, b))
            found = sliding_fit(*self._mesh(a), *self._mesh(b), d, limits, self.gap)
            if found is not None:
                found = replace(found, point=_t(apply(np.linalg.inv(world_from_a), np.array([found.point]))[0]))
            self._local_along[key] = found
        found = self._local_along[key]
        if found is None:
            return None
        point = _t(apply(world_from_a, np.array([found.point]))[0])
        return Contact(a, b, "fit", 0.0, point, axis=axis, clearance=found.clearance,
                       role=found.role, engagement=found.engagement)

    def _pair_key(self, a: str, b: str) -> tuple:
        """What a query about a pair depends on: the two part models and b's pose in a's
        frame. Identical parts in the same relative pose (the pins of a pattern in their
        holes) share every answer, which is then computed once."""
        key = self._pair_keys.get((a, b))
        if key is None:
            pa, pb = self._part(a), self._part(b)
            key = self._pair_keys[(a, b)] = (pa.signature, pb.signature, pa.pose_of(pb))
        return key

    def collides_along(self, a: str, b: str, direction: Sequence[float]) -> bool:
        return self._collides(a, b, tuple(float(x) for x in g.unit(direction)))

    @lru_cache(maxsize=100_000)
    def _collides(self, a: str, b: str, d: tuple) -> bool:
        return self._along(a, b, d, g.collides)

    def support_penetration(self, a: str, plane_point, plane_normal) -> float:
        n = g.unit(plane_normal)
        v, _ = self._mesh(a)
        depth = float(np.max(np.asarray(plane_point, float) @ n - v @ n))
        return max(0.0, depth) if depth > tol.contact else 0.0

    def visibility(self, points, directions, occluders) -> list[list[bool]]:
        pts = np.asarray(points, float).reshape(-1, 3)
        dirs = np.array([g.unit(d) for d in directions]).reshape(-1, 3)
        out = np.ones((len(pts), len(dirs)), bool)
        for o in occluders:
            out &= self._unblocked(pts.tobytes(), dirs.tobytes(), o)
        return out.tolist()

    def _unblocked(self, points: bytes, directions: bytes, occluder: str) -> np.ndarray:
        """``[i, j]``: the ray from point i along direction j misses the occluder (each
        occluder is asked once per weld, however many partial assemblies it is in)."""
        key = (points, directions, occluder)
        if key not in self._rays:
            self._rays[key] = self._rays_miss(points, directions, occluder)
        return self._rays[key]

    def _rays_miss(self, points: bytes, directions: bytes, occluder: str) -> np.ndarray:
        pts = np.frombuffer(points).reshape(-1, 3)
        dirs = np.frombuffer(directions).reshape(-1, 3)
        origins = (pts[:, None, :] + 2 * tol.contact * dirs[None]).reshape(-1, 3)   # off its own surface
        rays = np.broadcast_to(dirs[None], (len(pts), len(dirs), 3)).reshape(-1, 3)
        tris = g.triangles(*self._mesh(occluder))
        return ~g.ray_passes_through(origins, rays, tris).reshape(len(pts), len(dirs))

    def properties(self, a: str) -> Properties:
        return self._properties(a)

    @lru_cache(maxsize=None)
    def _properties(self, a: str) -> Properties:
        # identical parts turned the same way differ only by a translation
        p = self._part(a)
        key = (p.signature, p.material, p.turn)
        if key not in self._shapes:
            v, f = self._mesh(a)
            volume, com = mass_properties(v, f)
            c, r = bounding_sphere(v)
            self._shapes[key] = (p.world_from_part[:3, 3], volume, com, v.min(axis=0), v.max(axis=0), c, r)
        at, volume, com, lo, hi, c, r = self._shapes[key]
        shift = p.world_from_part[:3, 3] - at
        density = knowledge("materials")["materials"].get(p.material, {}).get("density", 7.85)
        return Properties(float(volume), float(volume * density / 1000.0), _t(com + shift), _t(lo + shift),
                          _t(hi + shift), _t(c + shift), round(float(r), 9))

    def footprint(self, a: str, down) -> tuple[float, list[list[float]]]:
        # worked out once a part model, turn and direction (the planner asks for the foot
        # of every free-standing column at each step that tops one), and moved to each
        # identical part turned alike: those differ by a translation only
        part = self._part(a)
        key = (part.signature, part.turn, np.asarray(down, float).tobytes())
        if key not in self._footprints:
            d = g.unit(down)
            v, _ = self._mesh(a)
            level = v @ d
            low = v[level >= level.max() - tol.contact]
            area, outline = self._hull_area(low, d)
            self._footprints[key] = (part.world_from_part[:3, 3].copy(), area, np.asarray(outline, float))
        at, area, outline = self._footprints[key]
        if len(outline):
            outline = np.round(outline + (part.world_from_part[:3, 3] - at), 9) + 0.0
        return area, outline.tolist()

    @staticmethod
    def _hull_area(points: np.ndarray, normal: np.ndarray) -> tuple[float, list[list[float]]]:
        u, w = g.basis(normal)
        hull = mf.CrossSection.hull_points(np.c_[points @ u, points @ w])
        polys = hull.to_polygons()
        if not polys:
            return 0.0, []
        ring = np.asarray(polys[0])
        origin = float(points[0] @ normal)
        outline = ring[:, :1] * u + ring[:, 1:2] * w + origin * normal
        return float(hull.area()), np.round(outline, 9).tolist()

    def stable_poses(self, a: str) -> list[RestingPose]:
        # the poses depend on the part model and its orientation, not on where it stands
        part = self._part(a)
        key = (part.signature, part.turn)
        if key not in self._poses:
            self._poses[key] = tuple(self._resting_poses(a))
        return list(self._poses[key])

    def _resting_poses(self, a: str) -> list[RestingPose]:
        v, f = self._mesh(a)
        _, com = mass_properties(v, f)
        hull = mf.Manifold.hull_points(v).to_mesh64()
        hv, hf = np.asarray(hull.vert_properties)[:, :3], np.asarray(hull.tri_verts, np.int64)
        tris = g.triangles(hv, hf)
        normals = g.face_normals(tris)
        # a resting face: the coplanar hull triangles sharing a (rounded) outward normal
        _, first, group = np.unique(np.round(normals, 6), axis=0, return_index=True, return_inverse=True)
        group = group.ravel()
        n = normals[first]                               # outward normal = direction into the table
        area = np.bincount(group, g.face_areas(tris), len(first))
        height = np.einsum("ij,ij->i", n, tris[first, 0]) - n @ com
        # margin: the least inward distance from the centre of mass to a boundary edge
        # of the face (an edge not shared with another triangle of the same face)
        start, end = hf.ravel(), np.roll(hf, -1, axis=1).ravel()
        owner = np.repeat(np.arange(len(hf)), 3)
        key = (group[owner] * len(hv) + start) * len(hv) + end
        twin = (group[owner] * len(hv) + end) * len(hv) + start
        edge = ~np.isin(key, twin)
        e = hv[end[edge]] - hv[start[edge]]
        inward = cross(normals[owner[edge]], e)
        inward /= np.linalg.norm(inward, axis=1, keepdims=True)
        dist = np.einsum("ij,ij->i", com - hv[start[edge]], inward)
        margin = np.full(len(first), np.inf)
        np.minimum.at(margin, group[owner[edge]], dist)
        poses = []
        for k in np.flatnonzero(area >= 1e-9):
            h, m = float(height[k]), float(margin[k])
            tip = float(np.degrees(np.arctan2(m, h))) if h > 0 else 90.0
            poses.append(RestingPose(_t(n[k]), float(area[k]), h, m, tip))
        poses.sort(key=lambda p: (-round(p.tip_angle_deg, 6), p.down))
        return poses

    # --- the answers as plain data (the relations cache keeps them) --------------------
    def answers(self) -> dict:
        """Every answer this modeler worked out that the planner asks for (free
        distances, collisions, fits, tessellation overlaps, ray tests, resting poses),
        as plain data that :meth:`learn` reads back: they depend only on the geometry."""
        def hexed(key):
            return [k.hex() if isinstance(k, bytes) else k for k in key]

        def value(v):
            if isinstance(v, SlidingFit):
                return {"fit": dict(asdict(v), point=list(v.point))}
            return v if v is None or isinstance(v, bool) else float(v)

        return {
            "along": [[hexed(k), value(v)] for k, v in self._local_along.items()],
            "overlaps": [[hexed(k), v] for k, v in self._overlaps.items()],
            "rays": [[hexed(k), v.astype(int).tolist()] for k, v in self._rays.items()],
            "poses": [[hexed(k), [asdict(p) for p in v]] for k, v in self._poses.items()],
        }

    def learn(self, data: dict) -> None:
        """Take the answers that :meth:`answers` gave (for this same geometry): all of
        them, or none when any cannot be read (the caller's cache entry is then a miss)."""
        def unhexed(key, raw):
            return tuple(bytes.fromhex(k) if i in raw else k for i, k in enumerate(key))

        def value(v):
            if isinstance(v, dict):
                f = v["fit"]
                clearance = None if f["clearance"] is None else float(f["clearance"])
                return SlidingFit(float(f["engagement"]), tuple(float(x) for x in f["point"]), clearance,
                                  str(f["role"]), float(f["lateral"]))
            return v if v is None or isinstance(v, bool) else float(v)

        along = {unhexed(k, (2, 3)): value(v) for k, v in data["along"]}
        overlaps = {unhexed(k, (2,)): float(v) for k, v in data["overlaps"]}
        rays = {unhexed(k, (0, 1)): np.array(v, bool).reshape(len(v), -1) for k, v in data["rays"]}
        poses = {unhexed(k, (1,)): tuple(RestingPose(tuple(float(x) for x in p["down"]), float(p["support_area"]),
                                                     float(p["height"]), float(p["margin"]),
                                                     float(p["tip_angle_deg"])) for p in v)
                 for k, v in data["poses"]}
        for mine, theirs in ((self._local_along, along), (self._overlaps, overlaps), (self._rays, rays),
                             (self._poses, poses)):
            for k, v in theirs.items():
                mine.setdefault(k, v)

    def contacts(self, a: str, b: str) -> list[Contact]:
        key = self._pair_key(a, b)
        world_from_a = self._part(a).world_from_part
        if key in self._local_contacts:
            return [_moved(c, world_from_a, a, b) for c in self._local_contacts[key]]
        found = self._contacts(a, b)
        a_from_world = np.linalg.inv(world_from_a)
        self._local_contacts[key] = [_moved(c, a_from_world, a, b) for c in found]
        return found

    def _contacts(self, a: str, b: str) -> list[Contact]:
        va, fa = self._mesh(a)
        vb, fb = self._mesh(b)
        if not _boxes_near(va, vb, max(self.gap, tol.fit_clearance) + tol.contact):
            return []
        fits = _cylindrical_contacts(a, b, va, fa, vb, fb)
        planar = [c for c in _planar_contacts(a, b, va, fa, vb, fb, self.gap, fits)
                  if not any(_on_fit(c, f) for f in fits)]
        return planar + fits


@lru_cache(maxsize=None)
def _within(limit: float):
    """The pair query "free distance at most ``limit``", named for the answers' keys."""
    def query(va, fa, vb, fb, d, contact):
        return g.free_within(va, fa, vb, fb, d, limit, contact)

    query.__name__ = f"free_within:{limit!r}"
    return query


def _on_fit(planar: Contact, fit: Contact) -> bool:
    """Whether a planar patch is one facet of a tessellated cylindrical fit."""
    axis, n = np.array(fit.axis), np.array(planar.normal)
    if abs(n @ axis) > 0.1:
        return False
    rel = np.array(planar.point) - np.array(fit.point)
    radial = np.linalg.norm(rel - (rel @ axis) * axis)
    return abs(radial - fit.radius) <= tol.fit_clearance + tol.contact


def _facets_on_fit(points: np.ndarray, n: np.ndarray, level: float, fits: list[Contact]) -> bool:
    """Whether every planar patch found among faces with corners ``points``, in the plane
    ``x . n = level``, would be :func:`_on_fit` one of ``fits`` (so it need not be
    worked out): the plane lies along the fit's axis, and every point of the faces'
    outline in it (where a patch's point is) is at the fit's radius, within the same
    tolerance. The farthest such point from the axis is a corner; the nearest is no
    nearer than the plane. A margin of 1e-6 mm leaves every doubtful case to the exact
    test."""
    inside = tol.fit_clearance + tol.contact - 1e-6
    flat = points - np.outer(points @ n - level, n)          # the corners in that plane
    for f in fits:
        axis, c = np.array(f.axis), np.array(f.point)
        if abs(n @ axis) > 1e-9:
            continue
        rel = flat - c
        farthest = float(np.max(np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1)))
        nearest = abs(level - float(c @ n))
        if farthest <= f.radius + inside and nearest >= f.radius - inside:
            return True
    return False


def _keys_on_fit(units: np.ndarray, group: np.ndarray, tris: np.ndarray, offsets: np.ndarray,
                 fits: list[Contact]) -> np.ndarray:
    """For each normal key of A's faces (``units``; the faces' ``group``, their corners
    ``tris`` and their planes' ``offsets``), whether every patch among its faces, in any
    of its planes, would be :func:`_facets_on_fit` one of ``fits``: that test, with its
    tolerance and margin, over all the key's faces and the span of its planes at once
    (a superset of any one patch's). The facets of a disk's hole around a pin are dozens
    of keys, each one plane, none of which need be gone through one by one.
    ``(len(units),)`` bool."""
    out = np.zeros(len(units), bool)
    if not fits or not len(units):
        return out
    inside = tol.fit_clearance + tol.contact - 1e-6
    level = np.round(offsets / tol.contact)              # the planes the patches are in
    lo, hi = np.full(len(units), np.inf), np.full(len(units), -np.inf)
    np.minimum.at(lo, group, level)
    np.maximum.at(hi, group, level)
    lo, hi = lo * tol.contact, hi * tol.contact
    for f in fits:
        axis, centre = np.array(f.axis), np.array(f.point)
        along = np.abs(units @ axis) <= 1e-9              # a plane along the fit's axis
        if not along.any():
            continue
        # a corner's distance from the axis, in a plane along it at level L: the plane's
        # own distance (L - centre . n) and the corner's across it (along axis x n)
        across = cross(axis, units)
        spread = np.zeros(len(units))
        np.maximum.at(spread, group, (np.einsum("mkj,mj->mk", tris - centre, across[group]) ** 2).max(axis=1))
        mid = units @ centre
        farthest = np.sqrt(np.maximum((lo - mid) ** 2, (hi - mid) ** 2) + spread)
        nearest = np.where((lo <= mid) & (mid <= hi), 0.0, np.minimum(np.abs(lo - mid), np.abs(hi - mid)))
        out |= along & (farthest <= f.radius + inside) & (nearest >= f.radius - inside)
    return out


def _rounded(x: np.ndarray) -> np.ndarray:
    """``x`` rounded to 1e-9 (mm or unit vector), with no negative zeros: a cache key."""
    return np.round(np.asarray(x, float), 9) + 0.0


def _moved(c: Contact, m: np.ndarray, a: str, b: str) -> Contact:
    """Contact ``c`` between ``a`` and ``b``, carried by the rigid transform ``m``."""
    r = m[:3, :3]
    return replace(c, a=a, b=b, point=_t(apply(m, np.array([c.point]))[0]),
                   normal=None if c.normal is None else _t(r @ c.normal),
                   axis=None if c.axis is None else _t(_canonical_axis(r @ c.axis)))


def _canonical_axis(axis: np.ndarray) -> np.ndarray:
    """The sense of an axis that every fit reports the same way."""
    return axis if axis @ np.array([1e-3, 1e-2, 1.0]) >= 0 else -axis


def _t(x) -> tuple:
    """A plain tuple of floats (numpy scalars do not serialise)."""
    return tuple(float(v) for v in np.round(np.asarray(x, float), 9))


def _boxes_near(va, vb, margin) -> bool:
    return bool(np.all(va.min(0) - margin <= vb.max(0)) and np.all(vb.min(0) - margin <= va.max(0)))


def _planar_contacts(a, b, va, fa, vb, fb, gap: float, fits: list[Contact] = ()) -> list[Contact]:
    """Opposed faces, coplanar or facing across a gap of at most ``gap``; the area is
    the exact intersection of the two face sets. Patches that would all be facets of one
    of ``fits`` (:func:`_facets_on_fit`) are not worked out."""
    # only faces within the test's reach of the other part's box can share a patch with
    # it (a face farther away along an axis is, within the plane, apart from every face
    # of the other): a pin's faces meet one hole of a disk, not the disk's hundreds
    reach = gap + 4 * tol.contact
    ta, tb = g.triangles(va, fa), g.triangles(vb, fb)
    ta, tb = ta[_faces_near(ta, vb, reach)], tb[_faces_near(tb, va, reach)]
    if not len(ta) or not len(tb):
        return []
    na, nb = g.face_normals(ta), g.face_normals(tb)
    da, db = np.einsum("ij,ij->i", na, ta[:, 0]), np.einsum("ij,ij->i", nb, tb[:, 0])
    key_a = np.round(na, 4) + 0.0          # (no negative zeros: a key whichever face comes first)
    out = []
    keys, group = np.unique(key_a, axis=0, return_inverse=True)
    group = group.ravel()
    length = np.linalg.norm(keys, axis=1)
    units = keys / np.where(length > 0.5, length, 1.0)[:, None]
    # a's faces by their normal's key, each key's in ascending order
    by_key = np.argsort(group, kind="stable")
    starts = np.searchsorted(group[by_key], np.arange(len(keys) + 1))
    live = _facing_planes(units, group, da, nb, db, gap) & ~_keys_on_fit(units, group, ta, da, fits)
    for k in np.flatnonzero((length > 0.5) & live):                 # not degenerate faces
        key = keys[k]
        sa = by_key[starts[k]:starts[k + 1]]
        n = g.unit(key)
        sb = np.flatnonzero(np.einsum("ij,j->i", nb, n) < -1 + 1e-6)
        if not len(sb):
            continue
        da_k, db_k = da[sa], db[sb]
        for off in np.unique(np.round(da_k / tol.contact)):
            pa = sa[np.abs(da_k - off * tol.contact) <= tol.contact]
            across = -db_k - off * tol.contact               # b's face beyond a's (a gap) or inside
            pb = sb[(across >= -1.5 * tol.contact) & (across <= gap + 1.5 * tol.contact)]
            if not len(pb):
                continue
            if fits and _facets_on_fit(ta[pa].reshape(-1, 3), n, off * tol.contact, fits):
                continue
            u, w = g.basis(n)

            def section(tris):
                polys = tris @ np.c_[u, w]                                  # (k, 3, 2)
                e1, e2 = polys[:, 1] - polys[:, 0], polys[:, 2] - polys[:, 0]
                clockwise = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] <= 0
                polys[clockwise] = polys[clockwise, ::-1]
                return mf.CrossSection(list(polys))

            common = section(ta[pa]) ^ section(tb[pb])
            area = common.area()
            if area <= 1e-6:
                continue
            pts = np.concatenate([np.asarray(p) for p in common.to_polygons()])
            cx, cy = pts.mean(axis=0)
            point = cx * u + cy * w + off * tol.contact * n
            out.append(Contact(a, b, "planar", round(float(area), 6), _t(point), normal=_t(n)))
    return out


def _faces_near(tris: np.ndarray, vertices: np.ndarray, reach: float) -> np.ndarray:
    """Which of the triangles ``tris`` have boxes within ``reach`` of the box of
    ``vertices`` (the other part's), ``(len(tris),)`` bool."""
    lo, hi = vertices.min(0) - reach, vertices.max(0) + reach
    return np.all(tris.max(axis=1) >= lo, axis=1) & np.all(tris.min(axis=1) <= hi, axis=1)


def _facing_planes(units, group, da, nb, db, gap: float) -> np.ndarray:
    """For each normal key of A's faces (``units``, the faces' ``group``, their planes'
    offsets ``da``), whether some face of B opposes it in a plane within the patch test's
    reach of one of A's planes of that key (a broad phase, by twice the margins of the
    test in :func:`_planar_contacts`, which decides): a wheel's hundreds of facet normals,
    and a disk's facets opposite the facets of the holes in the disk it stands on, face
    no plane of the other part. ``(len(units),)`` bool."""
    c = tol.contact
    # the key and face of each opposing pair (A's key, B's face), a block of keys at a time
    step = max(1, (1 << 22) // max(1, len(nb)))
    keys, faces = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
    for i in range(0, len(units), step):
        opposing = units[i:i + step] @ nb.T < -1 + 2e-6
        rows = np.flatnonzero(opposing.any(axis=1))
        k, j = np.nonzero(opposing[rows])
        keys.append(rows[k] + i)
        faces.append(j)
    key, face = np.concatenate(keys), np.concatenate(faces)
    live = np.zeros(len(units), bool)
    if not len(key):
        return live
    # A's planes of each key (as the test rounds them) on one line, sorted by key then
    # level (the keys apart by more than any level and reach); each opposing face of B
    # looks for one within [its level - gap - 1.5c, its level + 1.5c]
    level = np.round(da / c) * c
    span = 2.0 * (float(np.abs(level).max()) + float(np.abs(db).max()) + gap) + 10.0
    flat = np.unique(group * span + level)
    margin = 4 * c
    at = key * span - db[face]
    first = np.searchsorted(flat, at - gap - 1.5 * c - margin)
    near = first < len(flat)
    near[near] = flat[first[near]] <= at[near] + 1.5 * c + margin
    live[key[near]] = True
    return live


def _cylindrical_contacts(a, b, va, fa, vb, fb) -> list[Contact]:
    """Peg-in-hole fits: faces of a that face faces of b across a small radial gap.

    Detection pairs opposed faces closer than the fit clearance; the axis, radius and
    axial overlap are then fitted from the matching faces of both parts.
    """
    ta, tb = g.triangles(va, fa), g.triangles(vb, fb)
    na, nb = g.face_normals(ta), g.face_normals(tb)
    reach = tol.fit_clearance + tol.contact
    idx, jdx = np.flatnonzero(_faces_near(ta, vb, reach)), np.flatnonzero(_faces_near(tb, va, reach))
    if len(idx) == 0 or len(jdx) == 0:
        return []
    # a face of a and a face of b facing each other across a gap below the fit clearance,
    # with overlapping extents (boxes within reach of each other, from the grid hash)
    i, j = box_pairs(ta[idx].min(axis=1), ta[idx].max(axis=1), tb[jdx].min(axis=1), tb[jdx].max(axis=1),
                     0.5 * reach)
    ia, jb = idx[i], jdx[j]
    opposed = np.einsum("ij,ij->i", na[ia], nb[jb]) < -0.9
    gap = np.einsum("ij,ij->i", nb[jb], ta[ia].mean(axis=1)) - np.einsum("ij,ij->i", nb[jb], tb[jb, 0])
    hit_faces = set(np.unique(ia[opposed & (np.abs(gap) <= reach)]).tolist())
    if not hit_faces:
        return []
    faces = np.array(sorted(hit_faces))
    out = []
    for comp in _face_components(fa, faces, na):
        normals = na[comp]
        _, s, vt = np.linalg.svd(normals, full_matrices=False)
        axis = vt[-1]
        if np.max(np.abs(normals @ axis)) > 0.1 or s[1] < 0.3 * s[0]:
            continue  # one flat direction: a planar contact, handled elsewhere
        centers = ta[comp].mean(axis=1)
        # p_i = c + r n_i, with c on a line: least squares in (c, r)
        m = np.zeros((3 * len(comp), 4))
        m[:, :3] = np.tile(np.eye(3), (len(comp), 1))
        m[:, 3] = normals.reshape(-1)
        sol, *_ = np.linalg.lstsq(m, centers.reshape(-1), rcond=None)
        c, r = sol[:3], sol[3]
        role = "peg" if r > 0 else "hole"
        r = abs(r)
        # faces of b on the same cylinder, facing back
        rel_b = tb.mean(axis=1) - c
        rad_b = np.linalg.norm(rel_b - np.outer(rel_b @ axis, axis), axis=1)
        sag = r * (1 - np.cos(np.pi / tol.circular_segments)) * 2
        partner = (np.abs(nb @ axis) < 0.1) & (np.abs(rad_b - r) <= reach + sag + 1e-6)
        if not partner.any():
            continue
        za = (ta[comp].reshape(-1, 3) - c) @ axis
        zb = (tb[partner].reshape(-1, 3) - c) @ axis
        z0, z1 = max(za.min(), zb.min()), min(za.max(), zb.max())
        if z1 - z0 <= tol.contact:
            continue
        r_b = float(np.median(rad_b[partner]))
        clearance = abs(r_b - r)
        cover = min(_angular_cover(normals, axis), _angular_cover(nb[partner], axis))
        area = 2 * np.pi * r * (z1 - z0) * cover
        mid = c + axis * 0.5 * (z0 + z1)
        out.append(Contact(a, b, "cylindrical", round(float(area), 6), _t(mid),
                           axis=_t(_canonical_axis(axis)), radius=round(float(r), 6),
                           clearance=round(float(clearance), 6), role=role))
    return out


def _angular_cover(normals: np.ndarray, axis: np.ndarray) -> float:
    u, w = g.basis(axis)
    ang = np.degrees(np.arctan2(normals @ w, normals @ u)) % 360
    bins = np.unique((ang // 10).astype(int))
    return min(1.0, len(bins) / 36.0) if len(bins) < 34 else 1.0


def _face_components(faces: np.ndarray, subset: np.ndarray, normals: np.ndarray,
                     cos_smooth: float = 0.8) -> list[np.ndarray]:
    """Smoothly connected groups of the faces in ``subset``: faces sharing a vertex whose
    normals differ by less than ~37 degrees (a cylinder's facets, not its end faces).
    Each group sorted, the groups by their first face."""
    subset = np.asarray(subset, np.int64)
    if len(subset) == 0:
        return []
    # every pair of the subset's faces at one vertex: the corners sorted by vertex, each
    # corner paired with the ones up to a vertex's count after it
    corner_v = np.asarray(faces)[subset].ravel()
    corner_f = np.repeat(np.arange(len(subset)), 3)
    order = np.argsort(corner_v, kind="stable")
    corner_v, corner_f = corner_v[order], corner_f[order]
    pairs = []
    for shift in range(1, len(corner_v)):
        same = corner_v[shift:] == corner_v[:-shift]
        if not same.any():
            break
        pairs.append(np.c_[corner_f[:-shift][same], corner_f[shift:][same]])
    pairs = np.concatenate(pairs) if pairs else np.zeros((0, 2), np.int64)
    n = normals[subset]
    pairs = pairs[np.einsum("ij,ij->i", n[pairs[:, 0]], n[pairs[:, 1]]) > cos_smooth]
    # connected components: each face takes the least label along its pairs, then the
    # label of its label, until nothing changes
    label = np.arange(len(subset))
    while True:
        before = label.copy()
        low = np.minimum(label[pairs[:, 0]], label[pairs[:, 1]])
        np.minimum.at(label, pairs[:, 0], low)
        np.minimum.at(label, pairs[:, 1], low)
        label = label[label]
        if np.array_equal(label, before):
            break
    roots, group = np.unique(label, return_inverse=True)
    members = np.argsort(group.ravel(), kind="stable")
    bounds = np.searchsorted(group.ravel()[members], np.arange(len(roots) + 1))
    comps = [np.sort(subset[members[bounds[k]:bounds[k + 1]]]) for k in range(len(roots))]
    return sorted(comps, key=lambda c: int(c[0]))
