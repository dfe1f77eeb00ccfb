"""A seat: the material under a solid's convex hull, from the table up.

A part that does not stand on a foot of its own (a rounded underside, legs on a curve,
one thin leg under an offset body) touches the table along a line or at a point, and
rocks in whatever holds it round its sides. A seat meets it at its lowest points and
holds it at its design pose, and the part comes down into it from above. Fixture design
(:mod:`archimedes.planner.fixtures`, a cradle's seat) and the simulated cell (a kit
hole's) both make one here.

The seat is a few blocks, each cut by one supporting plane of the hull's underside
(the downward facets grouped by normal): every such plane has the whole hull on its
upper side, so no block cuts into the part, and each touches the hull where its plane
does. A few planes hold a convex body as well as the hundreds of facets of a
tessellated one, and the simulated cell's contact solver is paid per piece.
"""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from .geometry import distance_inside
from .manifold_modeler import mass_properties

SEAT_MIN_MM = 0.05     # mm: the underside within this of its lowest point is the part's foot
STAND_TIP_DEG = 5.0    # a part whose foot takes a tilt this big to topple stands: no seat
SEAT_PLANES = 8        # supporting planes of the seat, at most
PLANE_GROUP_DEG = 10.0  # downward facets within this of a group's normal share its plane


def stands(solid: mf.Manifold, table: float) -> bool:
    """Whether ``solid``, resting on the table (z ``table``, z up), stands on a foot of its
    own: its centre of mass over the hull of its lowest points, so that tipping it over
    any edge of that foot takes a tilt of at least ``STAND_TIP_DEG``."""
    mesh = solid.to_mesh()
    v = np.asarray(mesh.vert_properties, float)[:, :3]
    f = np.asarray(mesh.tri_verts, np.int64)
    _, com = mass_properties(v, f)
    foot = v[v[:, 2] <= table + SEAT_MIN_MM][:, :2]
    ring = mf.CrossSection.hull_points(foot).to_polygons() if len(foot) >= 3 else []
    if not ring or len(ring[0]) < 3:
        return False                                # a point or a line
    margin = distance_inside(com[:2], np.asarray(ring[0], float))
    return bool(np.degrees(np.arctan2(margin, max(com[2] - table, 1e-9))) >= STAND_TIP_DEG)


def seat(solid: mf.Manifold, table: float, height: float) -> mf.Manifold:
    """The seat under ``solid`` (z up) on the table at z ``table``: blocks within the
    hull's outline, below ``table + height``, each below one supporting plane of the
    hull's underside; empty for a part that stands on a foot, or off the table."""
    hull = solid.hull()
    mesh = hull.to_mesh()
    pts = np.asarray(mesh.vert_properties, float)[:, :3]
    if pts[:, 2].min() - table > SEAT_MIN_MM:
        return mf.Manifold()                        # it stands off the table: the sleeve's to hold
    if stands(solid, table):
        return mf.Manifold()
    block = mf.Manifold.extrude(hull.project(), height).translate((0, 0, table))
    pieces = [block.trim_by_plane(n, float(np.max(pts @ n))) for n in _underside_normals(pts, mesh)]
    pieces = [p for p in pieces if not p.is_empty()]
    return mf.Manifold.batch_boolean(pieces, mf.OpType.Add) if pieces else mf.Manifold()


def _underside_normals(pts: np.ndarray, mesh) -> list[np.ndarray]:
    """The outward normals of the hull's downward facets, grouped: area-weighted means of
    facets within ``PLANE_GROUP_DEG`` of each other, the ``SEAT_PLANES`` largest groups,
    and straight down (the table's own plane) first."""
    tri = pts[np.asarray(mesh.tri_verts, np.int64)]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(n, axis=1)
    keep = (area > 1e-12) & (n[:, 2] < -1e-9 * np.maximum(area, 1e-12))
    n, area = n[keep] / area[keep, None], area[keep]
    close = np.cos(np.radians(PLANE_GROUP_DEG))
    groups: list[list] = []                        # [sum of area * normal, area]
    for k in np.lexsort((n[:, 1], n[:, 0], -area)):     # largest first, ties in a fixed order
        for grp in groups:
            if np.dot(grp[0] / np.linalg.norm(grp[0]), n[k]) >= close:
                grp[0] = grp[0] + area[k] * n[k]
                grp[1] += area[k]
                break
        else:
            groups.append([area[k] * n[k], area[k]])
    groups.sort(key=lambda grp: -grp[1])
    out = [np.array([0.0, 0.0, -1.0])]
    out += [grp[0] / np.linalg.norm(grp[0]) for grp in groups[:SEAT_PLANES]]
    return out
