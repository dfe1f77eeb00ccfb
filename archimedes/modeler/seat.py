"""A seat: the material under a solid's convex hull, from the table up.

A part that does not stand on a flat foot (a rounded underside, legs on a curve, one
thin leg under an offset body) touches the table along a line or at a point, and rocks
in whatever holds it round its sides. A seat meets it only at its lowest points and
holds it at its design pose, and the part comes down into it from above. Fixture
design (:mod:`archimedes.planner.fixtures`, a cradle's seat) and the simulated cell (a
kit hole's) both make one here.
"""

from __future__ import annotations

import manifold3d as mf
import numpy as np

SEAT_MIN_MM = 0.05   # mm: the underside within this of its lowest point is the part's foot
FOOT_SHARE = 0.25    # a foot this share of the hull's outline stands the part: no seat


def seat(solid: mf.Manifold, table: float, height: float) -> mf.Manifold:
    """The material between the table (at z ``table``) and ``solid``'s convex hull (z up),
    within the hull's outline and below ``table + height``; empty for a part that
    stands on a foot, or off the table."""
    hull = solid.hull()
    pts = np.asarray(hull.to_mesh().vert_properties, float)[:, :3]
    top = table + height
    if pts[:, 2].min() - table > SEAT_MIN_MM:
        return mf.Manifold()                        # it stands off the table: the sleeve's to hold
    foot = solid.trim_by_plane((0.0, 0.0, -1.0), -(table + SEAT_MIN_MM)).project().area()
    if foot >= FOOT_SHARE * hull.project().area():
        return mf.Manifold()                        # it stands on a foot
    above = mf.Manifold.hull_points(np.concatenate([pts, pts + [0.0, 0.0, top - pts[:, 2].min() + 1.0]]).tolist())
    block = mf.Manifold.extrude(hull.project(), height).translate((0, 0, table))
    under = block - above
    return mf.Manifold() if under.is_empty() else under
