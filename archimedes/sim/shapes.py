"""Collision shapes for the simulation: each part as a set of convex pieces.

Bullet collides convex shapes; a part with holes needs a convex decomposition, and its
accuracy decides whether a 0.01 mm fit can be resolved at all. So, in this order:

* a **convex** part is its own hull;
* a part that is a **stack of prisms** along a design axis (every face parallel or
  normal to it, which covers stepped cylinders, plates, extrusions, all with holes)
  is decomposed exactly: each slab's cross-section (a manifold3d slice) is
  triangulated and the triangles merged into convex polygons (Hertel-Mehlhorn), each
  extruded over the slab. No material is added or lost, so holes keep their size;
* a **terrain**, a solid on a flat bottom whose every other face looks up or is a
  wall (a cradle with its seat, a nest, a dome on a base), is decomposed exactly too:
  the prisms under its upward faces, each plane's faces merged into convex polygons;
* anything else is cut into **slabs** at the levels of its faces across its fits'
  axis, or across the design's vertical if it has no fit hole (a slot's floor, a
  shoulder: where a part rests), and each slab is decomposed by itself, exactly if
  it is a prism and by pybullet's **V-HACD** otherwise, which approximates. A seat
  is then exact, where a piece across it would stand a part on whatever V-HACD made
  of the material above;
* a part with no face across that axis inside it goes to V-HACD whole.

Every V-HACD piece is shrunk to the hull of the material it covers (in its slab), one
hull per connected lump of it: V-HACD's voxels stand a piece off the surface it
approximates (by 0.08 mm on a 12 mm hook), and a floor that high props its part.

The pieces are in the part's body frame: the design frame moved to the centre of mass.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..optional import pybullet, quiet_stdout


@dataclass(frozen=True)
class FitHole:
    """A hole of a designed fit, which the simulation makes a joint (so it is filled):
    a round one about ``axis`` through ``point`` of ``radius``, or one of any profile
    that its fit's ``partner`` (the other part's solid, design frame) reaches into."""

    point: tuple
    axis: tuple
    radius: float | None = None
    partner: object = None


@dataclass(frozen=True)
class Pieces:
    """Convex pieces (each a vertex array, body frame, mm) and how they were made. A
    piece that spans no volume (flat, or a sliver: what a decomposition leaves of a thin
    wall or a degenerate triangle) is dropped: it has no mass or inertia to give, and
    Qhull refuses it."""

    hulls: tuple[np.ndarray, ...]
    method: str                   # "convex", "prisms", "terrain", "slabs" or "vhacd"

    def __post_init__(self):
        object.__setattr__(self, "hulls", tuple(h for h in self.hulls if _spans_volume(h)))


def _spans_volume(points: np.ndarray, eps: float = 1e-6) -> bool:
    """Whether ``points`` (n, 3) span three dimensions by more than ``eps`` mm."""
    p = np.asarray(points, float)
    if len(p) < 4:
        return False
    return bool(np.linalg.svd(p - p.mean(axis=0), compute_uv=False)[-1] > eps)


def convex_pieces(vertices: np.ndarray, faces: np.ndarray, center: np.ndarray, solid, work_dir,
                  fit_holes: tuple = (), others: tuple | None = (), exact_holes: bool = False,
                  turned: bool = False) -> Pieces:
    """Decompose a closed mesh (design frame) into convex pieces about ``center``.

    Holes are filled where that changes no contact: a hole of one of ``fit_holes`` (the
    part's designed fits, :class:`FitHole`), because the simulation models a
    fit as a joint (see :mod:`archimedes.sim.cell`) and a peg never collides with its
    hole; and a hole that none of ``others`` (the other parts' solids) reaches into in
    the design. A hole something passes through loosely is kept, exactly.

    With ``others=None`` (fixtures, trays) every hole is kept, opened out to its
    bounding rectangle: that only takes material away from a pocket's wall, which
    holds nothing (pockets are clearance), and a rectangle costs Bullet four
    pieces where a round hole costs dozens. With ``exact_holes`` too, holes are kept
    as they are: a cradle locates its part by its walls, and a round cradle opened out
    to a square let a socket shift and tip by the corners' clearance.
    """
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    hull = mesh.convex_hull
    if hull.volume - abs(mesh.volume) <= 1e-6 * max(hull.volume, 1e-12):
        return Pieces((np.asarray(hull.vertices) - center,), "convex")
    tilted = next((h for h in fit_holes if max(abs(float(a)) for a in h.axis) < 1 - 1e-6), None)
    if tilted is not None and not turned:
        # a fit along no design axis (a pin drilled 20 deg off vertical): decompose with
        # its axis turned onto z, so that the slabs lie across it and the blind hole's
        # bottom stays a face the pin seats on, then turn the pieces back
        from ..transforms import rotation_between

        r = rotation_between(tilted.axis, (0.0, 0.0, 1.0))
        aff = np.c_[r, np.zeros(3)].tolist()
        holes = tuple(replace(h, point=tuple(r @ np.asarray(h.point, float)), axis=tuple(r @ np.asarray(h.axis, float)),
                              partner=None if h.partner is None else h.partner.transform(aff)) for h in fit_holes)
        got = convex_pieces(np.asarray(vertices, float) @ r.T, faces, r @ np.asarray(center, float),
                            solid.transform(aff), work_dir, holes,
                            None if others is None else tuple(o.transform(aff) for o in others), exact_holes, True)
        return Pieces(tuple(h @ r for h in got.hulls), got.method)
    # slab across the axis of the part's fits first: along it their holes are holes
    axes = sorted(range(3), key=lambda k: -max((abs(h.axis[k]) for h in fit_holes), default=0.0))
    for axis in axes:
        pieces = _prism_stack(mesh, solid, axis, fit_holes, others, exact_holes)
        if pieces is not None:
            return Pieces(tuple(p - center for p in pieces), "prisms")
    # a moving part is one body (a fixed solid is split across bodies): a method that
    # makes more pieces than a body holds gives way to the next
    limit = None if others is None else MAX_PIECES
    pieces = _terrain(mesh)
    if pieces is not None and (limit is None or len(pieces) <= limit):
        return Pieces(tuple(p - center for p in pieces), "terrain")
    # slabs across the fits' axis, or across the vertical: where a part rests
    pieces = _slab_stack(mesh, solid, axes[0] if fit_holes else 2, work_dir, fit_holes, others, exact_holes)
    if pieces is not None and (limit is None or len(pieces) <= limit):
        return Pieces(tuple(p - center for p in pieces), "slabs")
    raw = _vhacd(mesh, work_dir)
    pieces = _shrunk(raw, solid)
    return Pieces(tuple(p - center for p in (pieces if limit is None or len(pieces) <= limit else raw)), "vhacd")


def _terrain(mesh) -> list[np.ndarray] | None:
    """Exact convex pieces if ``mesh`` is a height field over a flat bottom (along z):
    the prism under each convex polygon of each plane of its upward faces."""
    import manifold3d as mf

    n, v = mesh.face_normals, mesh.vertices
    bottom = float(v[:, 2].min())
    down, up = n[:, 2] < -1e-6, n[:, 2] > 1e-6
    if not up.any() or not down.any() or not np.all(n[down, 2] < -1 + 1e-6) or np.ptp(v[mesh.faces[down]][..., 2]) > 1e-6 \
            or abs(float(v[mesh.faces[down]][..., 2].min()) - bottom) > 1e-6:
        return None
    # the upward faces by plane: unit normal and offset, rounded
    d = np.einsum("ij,ij->i", n, v[mesh.faces[:, 0]])
    keys = np.round(np.c_[n, d], 5)
    out = []
    for key in np.unique(keys[up], axis=0):
        group = np.flatnonzero(up & np.all(keys == key, axis=1))
        nx, ny, nz, off = n[group[0]].tolist() + [float(d[group[0]])]
        region = mf.CrossSection.batch_boolean(
            [mf.CrossSection([_ccw(v[t][:, :2]).tolist()]) for t in mesh.faces[group]], mf.OpType.Add)
        polys = [np.asarray(p, float) for p in region.to_polygons()]
        if not polys:
            continue
        for poly in convex_polygons(polys):
            top = (off - nx * poly[:, 0] - ny * poly[:, 1]) / nz
            out.append(np.concatenate([np.c_[poly, np.full(len(poly), bottom)], np.c_[poly, top]]))
    return out


def _ccw(tri: np.ndarray) -> np.ndarray:
    return tri if _signed_area(tri) >= 0 else tri[::-1]


MAX_PIECES = 128       # pybullet keeps a body's base and at most 127 links
MIN_SLAB_MM = 0.05     # levels closer than this are one (a face split by the export)
MAX_SLABS = 12         # more levels than this: the largest faces' levels are kept


def _slab_stack(mesh, solid, axis: int, work_dir, fit_holes, others, exact_holes: bool) -> list[np.ndarray] | None:
    """Pieces slab by slab between the levels of the mesh's faces across design
    ``axis``; ``None`` if it has no such face inside its extent."""
    import trimesh

    n = mesh.face_normals[:, axis]
    across = np.abs(n) > 1 - 1e-6
    lo, hi = float(mesh.vertices[:, axis].min()), float(mesh.vertices[:, axis].max())
    level = mesh.triangles_center[across][:, axis]
    area = mesh.area_faces[across]
    inside = (level > lo + MIN_SLAB_MM) & (level < hi - MIN_SLAB_MM)
    levels: list[tuple[float, float]] = []               # (level, area of its faces)
    for z, a in sorted(zip(level[inside].tolist(), area[inside].tolist())):
        if levels and z - levels[-1][0] < MIN_SLAB_MM:
            levels[-1] = (levels[-1][0], levels[-1][1] + a)
        else:
            levels.append((z, a))
    if not levels:
        return None
    kept = sorted(z for z, _ in sorted(levels, key=lambda la: (-la[1], la[0]))[:MAX_SLABS])
    normal = np.eye(3)[axis]
    cuts = [lo, *kept, hi]
    out = []
    for z0, z1 in zip(cuts[:-1], cuts[1:]):
        slab = solid.trim_by_plane(normal.tolist(), z0).trim_by_plane((-normal).tolist(), -z1)
        if slab.is_empty():
            continue
        m = slab.to_mesh()
        part = trimesh.Trimesh(np.asarray(m.vert_properties, float)[:, :3], np.asarray(m.tri_verts), process=False)
        hull = part.convex_hull
        if hull.volume - abs(part.volume) <= 1e-6 * max(hull.volume, 1e-12):
            out.append(np.asarray(hull.vertices))
            continue
        prisms = _prism_stack(part, slab, axis, fit_holes, others, exact_holes)
        if prisms is not None:
            out += prisms
            continue
        out += _shrunk(_vhacd(part, work_dir), slab)
    return out


def _shrunk(hulls: list[np.ndarray], solid) -> list[np.ndarray]:
    """Each of ``hulls`` (V-HACD's, of ``solid``) made the hull of the material it
    covers, one per connected piece of it: never larger than V-HACD's hull (whose voxels
    stand it off the surface), and never across a gap between two pieces of material."""
    import manifold3d as mf

    out = []
    for h in hulls:
        for c in (solid ^ mf.Manifold.hull_points(h.tolist())).decompose():
            if c.volume() > 1e-6:
                out.append(np.asarray(c.hull().to_mesh().vert_properties, float)[:, :3])
    return out


def _prism_stack(mesh, solid, axis: int, fit_holes, others, exact_holes: bool = False) -> list[np.ndarray] | None:
    """Exact convex pieces if the mesh is a stack of prisms along design ``axis``."""
    n = mesh.face_normals[:, axis]
    if not np.all((np.abs(n) < 1e-6) | (np.abs(n) > 1 - 1e-6)):
        return None
    # the cross-section changes only where a face lies across the axis: slab between those
    # levels (a wall split into many bands by the export adds no level)
    across = np.abs(n) > 1 - 1e-6
    levels = np.unique(np.round(np.concatenate([mesh.vertices[np.unique(mesh.faces[across])][:, axis],
                                                mesh.vertices[:, axis].min(keepdims=True),
                                                mesh.vertices[:, axis].max(keepdims=True)]), 6))
    # turn the axis onto z so that manifold3d slices across it
    perm = {0: (1, 2, 0), 1: (2, 0, 1), 2: (0, 1, 2)}[axis]
    back = np.argsort(perm)
    rot = np.eye(3)[list(perm)]                         # design -> sliced frame
    m = np.eye(4)
    m[:3, :3] = rot
    turned = solid.transform(m[:3, :].tolist()) if axis != 2 else solid
    out = []
    for lo, hi in zip(levels[:-1], levels[1:]):
        section = turned.slice(float((lo + hi) / 2))
        polys = [np.asarray(p, float) for p in section.to_polygons()]
        if others is None and not exact_holes:
            polys = _open_holes(polys)
        polys = [p for p in polys if not _fillable(p, lo, hi, m, back, fit_holes, others)]
        if not polys:
            continue
        for poly in convex_polygons(polys):
            ring = np.concatenate([np.c_[poly, np.full(len(poly), lo)], np.c_[poly, np.full(len(poly), hi)]])
            out.append(ring[:, back])
    return out or None


def _open_holes(polys: list[np.ndarray]) -> list[np.ndarray]:
    import manifold3d as mf

    outlines = [p for p in polys if _signed_area(p) > 0]
    holes = [p for p in polys if _signed_area(p) < 0]
    if not holes:
        return polys
    region = mf.CrossSection([p.tolist() for p in outlines])
    for h in holes:
        (x0, y0), (x1, y1) = h.min(axis=0), h.max(axis=0)
        region = region - mf.CrossSection.square((x1 - x0, y1 - y0)).translate((x0, y0))
    return [np.asarray(p, float) for p in region.to_polygons()]


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) / 2


def _fillable(ring: np.ndarray, lo: float, hi: float, turn, back, fit_holes, others) -> bool:
    """Whether ``ring`` (sliced frame) is a hole (clockwise) that may be filled."""
    import manifold3d as mf

    if _signed_area(ring) >= 0:
        return False                                   # counter-clockwise: an outline
    if _is_fit_hole(ring, (lo + hi) / 2, back, fit_holes):
        return True
    if others is None:
        return False
    plug = mf.Manifold.extrude(mf.CrossSection([ring[::-1].tolist()]), float(hi - lo)).translate((0, 0, float(lo)))
    plug = plug.transform(np.linalg.inv(turn)[:3, :].tolist())
    partners = [h.partner for h in fit_holes if h.partner is not None]
    if any((plug ^ partner).volume() > 1e-6 for partner in partners):
        # the partner of a fit reaches in: filled, unless other parts are in there too
        # (a housing's opening takes its cover's spigot, and the gears inside)
        others = [o for o in others if not any(o is partner for partner in partners)]
    return all((plug ^ other).volume() <= 1e-6 for other in others)


def _is_fit_hole(ring: np.ndarray, level: float, back, fit_holes) -> bool:
    centre = np.r_[ring.mean(axis=0), level][back]
    radius = float(np.linalg.norm(ring - ring.mean(axis=0), axis=1).mean())
    for h in fit_holes:
        if h.radius is None:
            continue
        rel = centre - np.asarray(h.point, float)
        a = np.asarray(h.axis, float)
        if np.linalg.norm(rel - (rel @ a) * a) < 0.05 and abs(radius - h.radius) < 0.1:
            return True
    return False


CONVEX_TOL = 0.01   # mm a piece's outline may dip inside its hull (a real export's facets)


def convex_polygons(polygons: list[np.ndarray], tol: float = CONVEX_TOL) -> list[np.ndarray]:
    """Split a region (CCW outlines and CW holes) into convex polygons: manifold3d's
    triangulation, then Hertel-Mehlhorn (drop each diagonal whose removal keeps both
    neighbours convex, to within ``tol`` mm). At most four times the optimal number of
    pieces; each piece's hull adds at most ``tol`` to the region."""
    import manifold3d as mf

    polygons = [_drop_collinear(p) for p in polygons]
    points = np.concatenate(polygons)
    tris = np.asarray(mf.triangulate([p.tolist() for p in polygons]), np.int64)
    polys: dict[int, list[int]] = {k: list(t) for k, t in enumerate(tris)}
    edge_of: dict[tuple[int, int], int] = {}
    for k, t in polys.items():
        for i in range(3):
            edge_of[(t[i], t[(i + 1) % 3])] = k
    for (a, b) in sorted(edge_of):
        ka, kb = edge_of.get((a, b)), edge_of.get((b, a))
        if ka is None or kb is None or ka == kb:
            continue
        merged = _merge(polys[ka], polys[kb], a, b)
        if not _convex(points[merged], tol):
            continue
        del polys[kb]
        polys[ka] = merged
        for i in range(len(merged)):
            edge_of[(merged[i], merged[(i + 1) % len(merged)])] = ka
        edge_of.pop((a, b), None)
        edge_of.pop((b, a), None)
    return [points[p] for _, p in sorted(polys.items())]


def _drop_collinear(ring: np.ndarray) -> np.ndarray:
    """The ring without vertices on a straight edge (a slice puts one on every face
    diagonal it crosses)."""
    prev, nxt = ring - np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0) - ring
    cross = prev[:, 0] * nxt[:, 1] - prev[:, 1] * nxt[:, 0]
    scale = np.linalg.norm(prev, axis=1) * np.linalg.norm(nxt, axis=1)
    keep = np.abs(cross) > 1e-7 * np.maximum(scale, 1e-300)
    return ring[keep] if keep.sum() >= 3 else ring


def _merge(p: list[int], q: list[int], a: int, b: int) -> list[int]:
    """Join polygon ``p`` (with edge a->b) and ``q`` (with edge b->a) across that edge."""
    i = p.index(b)
    p = p[i:] + p[:i]                 # b ... a
    j = q.index(a)
    q = q[j:] + q[:j]                 # a ... b
    return p + q[1:-1]


def _convex(ring: np.ndarray, tol: float = 0.0) -> bool:
    """Whether ``ring`` (CCW) is convex, or no vertex lies more than ``tol`` inside the
    hull of the others (its chord past each reflex vertex)."""
    d = np.roll(ring, -1, axis=0) - ring
    cross = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    scale = np.linalg.norm(d, axis=1) * np.linalg.norm(np.roll(d, -1, axis=0), axis=1)
    if np.all(cross >= -1e-7 * scale):
        return True
    if tol <= 0:
        return False
    from scipy.spatial import ConvexHull

    try:
        hull = ring[ConvexHull(ring).vertices]
    except Exception:                      # degenerate (collinear) ring
        return False
    e = np.roll(hull, -1, axis=0) - hull
    inward = np.c_[-e[:, 1], e[:, 0]] / np.maximum(np.linalg.norm(e, axis=1), 1e-300)[:, None]
    depth = np.min(np.einsum("kij,ij->ki", ring[:, None, :] - hull[None], inward), axis=1)
    return bool(np.max(depth) <= tol)


VHACD = {"resolution": 400000, "concavity": 0.0005}


def _vhacd(mesh, work_dir) -> list[np.ndarray]:
    """pybullet's V-HACD, through files in ``work_dir``; what it gave before for the
    same input file, parameters, pybullet and code is kept in the user's cache
    (:mod:`archimedes.store`): at this resolution it takes 3 to 10 s a piece, most of a
    real pair's simulation."""
    from importlib.metadata import version

    from .. import store

    text = mesh.export(file_type="obj")            # what V-HACD reads, byte for byte

    def compute() -> list[np.ndarray]:
        p = pybullet()
        src, dst = work_dir / "vhacd_in.obj", work_dir / "vhacd_out.obj"
        src.write_text(text, encoding="utf-8")
        with quiet_stdout():
            p.vhacd(str(src), str(dst), str(work_dir / "vhacd.log"), **VHACD)
        hulls: list[list[list[float]]] = []
        for line in dst.read_text().splitlines():        # one "o convex_k" object a hull
            if line.startswith("o "):
                hulls.append([])
            elif line.startswith("v ") and hulls:
                hulls[-1].append([float(x) for x in line.split()[1:4]])
        return [np.asarray(h) for h in hulls if len(h) >= 4]

    def from_data(data) -> list[np.ndarray]:
        hulls = [np.asarray(h, float) for h in data]
        if any(h.ndim != 2 or h.shape[1] != 3 or len(h) < 4 for h in hulls):
            raise ValueError("not a list of hulls")
        return hulls

    def key():
        return [VHACD, version("pybullet"), store.code_digest("sim/shapes.py"), store.digest(text)]

    return store.kept("vhacd", key, compute, lambda hulls: [h.tolist() for h in hulls], from_data)
