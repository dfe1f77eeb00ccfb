"""Fixture design with manifold3d (paper §IV: fixtures when reordering is exhausted).

* A **nest plate** takes the table's place under the assembly, with a pocket under each
  part that reaches below the support surface: the part's silhouette grown by a
  clearance, as deep as it protrudes plus a margin.
* A **cradle** is a sleeve standing on the table round a part that would topple, bored
  to the part's silhouette plus a clearance, half as high as the part. A part that does
  not stand on a foot of its own (a rounded underside, legs on a curve: it rests on a
  line and rocks in the sleeve's clearance) gets a seat too (:mod:`archimedes.modeler.seat`):
  a few blocks under its convex hull's underside, each cut by one supporting plane of
  it. The seat meets the part at its lowest points and holds it at its design pose, and
  the part comes down into it along the up axis. A part stands on its foot (its
  underside within 0.05 mm of its lowest point) when tipping it over that foot's edge
  takes 5 deg or more.
* A fixture belongs to one orientation: when the planner turns the work between steps,
  the work is turned onto the fixtures of its new orientation.

Each fixture is a real solid in the design frame (mm), checked not to cut into any part
of the assembly, and written as STL with the plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import manifold3d as mf
import numpy as np

from ..model.csg import arrays_to_manifold, manifold_to_arrays
from ..modeler.seat import seat
from ..transforms import rotation_between

CLEARANCE = 0.5      # mm round a part in a pocket or a cradle: a part lowered in straight
                     # (no search, no compliance) must clear it with the robot's and
                     # the vision's error; 0.2 mm jammed real parts on the rim
MARGIN = 0.3         # mm below the deepest protrusion
WALL = 3.0           # mm of material round pockets and bores
FLOOR = 2.0          # mm of plate under the deepest pocket


@dataclass
class FixtureDesign:
    """A fixture: its kind, the parts it takes (pockets: part -> depth; holds: parts it
    keeps upright), its solid (design frame, mm) and its orientation's up axis."""

    name: str
    kind: str
    up: tuple[float, float, float]
    pockets: dict[str, float] = field(default_factory=dict)
    holds: tuple[str, ...] = ()
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    floors: tuple[str, ...] = ()      # parts standing on their pocket's floor

    def to_data(self, stl: str | None = None) -> dict:
        return {"name": self.name, "kind": self.kind, "up": list(self.up),
                "pockets": {k: round(v, 6) for k, v in sorted(self.pockets.items())},
                "holds": list(self.holds), "lift_mm": self.lift_mm, "stl": stl,
                "volume_mm3": round(float(self.solid().volume()), 3),
                **({"floors": list(self.floors)} if self.floors else {})}

    @property
    def lift_mm(self) -> float:
        """How far the fixture lifts the assembly's lowest point off the table: a nest
        plate's deepest pocket is ``MARGIN`` deeper than the part in it, over a floor
        ``FLOOR`` thick (found by the simulation: the disks landed 0.8 mm low)."""
        return MARGIN + FLOOR if self.kind == "nest" else 0.0

    def solid(self) -> mf.Manifold:
        return arrays_to_manifold(self.vertices, self.faces)

    def stl_bytes(self) -> bytes:
        return binary_stl(self.vertices, self.faces)


_STL_TRIANGLE = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attributes", "<u2")])


def binary_stl(vertices, faces) -> bytes:
    """A binary STL file of a triangle mesh: an empty 80-byte header, the count, and each
    triangle's unit normal (0 where it has no area) and corners in float32. The normals
    are worked out as trimesh's STL export works them out, so the bytes are the ones it
    wrote (without importing trimesh, and scipy with it, to write a fixture)."""
    tris = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)]
    edges = tris[:, 1:] - tris[:, :2]
    normal = np.cross(edges[:, 0], edges[:, 1])
    length = np.sqrt(np.dot(normal * normal, [1.0, 1.0, 1.0]))
    valid = length > 1e-13
    normal[valid] *= (1.0 / length[valid]).reshape(-1, 1)
    normal[~valid] = 0.0
    out = np.zeros(len(tris), _STL_TRIANGLE)
    out["normal"], out["vertices"] = normal, tris
    return bytes(80) + np.uint32(len(tris)).astype("<u4").tobytes() + out.tobytes()


def _to_frame(up) -> np.ndarray:
    """4x4 taking design coordinates to a frame whose +z is ``up``."""
    m = np.eye(4)
    m[:3, :3] = rotation_between(up, (0.0, 0.0, 1.0))
    return m


def _apply(solid: mf.Manifold, m: np.ndarray) -> mf.Manifold:
    return solid.transform([list(map(float, row)) for row in m[:3, :4]])


def _kept(asm, what: str, args: list, design) -> FixtureDesign | None:
    """``design()``, or the design it gave before for the same assembly geometry,
    ``what`` and ``args`` and the same code: a fixture depends only on those, and a
    re-plan after a rule edit designs the same ones (kept in the user's cache,
    :mod:`archimedes.store`)."""
    from .. import store

    def key():
        return [what, args, store.code_digest("planner/fixtures.py", "modeler", "model/csg.py"),
                store.geometry_digest(asm)]

    def to_data(found):
        return {"design": None if found is None else {
            "name": found.name, "kind": found.kind, "up": list(found.up),
            "pockets": {k: float(v) for k, v in found.pockets.items()}, "holds": list(found.holds),
            "vertices": np.asarray(found.vertices, np.float64).tolist(),
            "faces": np.asarray(found.faces, np.int64).tolist(), "floors": list(found.floors)}}

    def from_data(kept):
        d = kept["design"]
        if d is None:
            return None
        return FixtureDesign(str(d["name"]), str(d["kind"]), tuple(float(x) for x in d["up"]),
                             {str(k): float(v) for k, v in d["pockets"].items()}, tuple(d["holds"]),
                             np.array(d["vertices"], np.float64).reshape(-1, 3),
                             np.array(d["faces"], np.int64).reshape(-1, 3), tuple(d["floors"]))

    return store.kept("fixtures", key, design, to_data, from_data)


def design_nest(asm, protruding: dict[str, float], up, table: float, name: str = "nest_plate",
                floors: tuple[str, ...] = ()) -> FixtureDesign:
    """A nest plate whose top is the support surface at height ``table`` along ``up``,
    pocketed under each part of ``protruding`` (part -> depth below the table): ``MARGIN``
    deeper than the part reaches, or exactly as deep for the parts of ``floors``, which
    stand on the pocket's floor (a shaft that would fall out of the turned work)."""
    args = [sorted(protruding.items()), [float(x) for x in up], float(table), name, list(floors)]
    return _kept(asm, "nest", args, lambda: _design_nest(asm, protruding, up, table, name, floors))


def _design_nest(asm, protruding, up, table, name, floors) -> FixtureDesign:
    to = _to_frame(up)
    back = np.linalg.inv(to)
    parts = {n: _apply(asm.parts[n].solid, to) for n in asm.names}
    # the plate covers what rests on the table, with a wall beyond it: the hull of their
    # outlines at once (the same polygon as the hull of their union, which grew as the
    # square of a long row's blocks: 7 s for the 500 of the multi family's 1000)
    foot = [s.project() for s in parts.values() if s.bounding_box()[2] <= table + 0.05]
    deepest = max(protruding.values())
    thickness = deepest + MARGIN + FLOOR
    outline = mf.CrossSection.batch_hull(foot).offset(WALL, mf.JoinType.Round)
    plate = mf.Manifold.extrude(outline, thickness).translate((0, 0, table - thickness))
    pockets = {}
    for n, depth in sorted(protruding.items()):
        hole = parts[n].project().offset(CLEARANCE, mf.JoinType.Round)
        pocket_depth = depth if n in floors else depth + MARGIN
        plate = plate - mf.Manifold.extrude(hole, pocket_depth + 1.0).translate((0, 0, table - pocket_depth))
        pockets[n] = pocket_depth
    solid = _apply(plate, back)
    v, f = manifold_to_arrays(solid)
    return FixtureDesign(name, "nest", tuple(float(x) for x in up), pockets, (), v, f, tuple(floors))


MIN_CRADLE_MM = 4.0    # the lowest sleeve a cradle is: enough to hold a part's foot against a push


def design_cradle(asm, part: str, up, table: float, name: str | None = None) -> FixtureDesign | None:
    """A sleeve round ``part`` from the table up to half its height, or lower (down to
    ``MIN_CRADLE_MM`` over the part's foot) where a taller one would cut into another
    part of the assembly (a shaft's head outside a housing's wall); None when even that
    would."""
    args = [part, [float(x) for x in up], float(table), name]
    return _kept(asm, "cradle", args, lambda: _design_cradle(asm, part, up, table, name))


def _design_cradle(asm, part, up, table, name) -> FixtureDesign | None:
    to = _to_frame(up)
    back = np.linalg.inv(to)
    s = _apply(asm.parts[part].solid, to)
    lo, hi = s.bounding_box()[2], s.bounding_box()[5]
    sil = s.project()
    ring = sil.offset(CLEARANCE + WALL, mf.JoinType.Round) - sil.offset(CLEARANCE, mf.JoinType.Round)
    shares = (0.5, 0.3, 0.15)

    def sleeve(share):
        height = max(share * (hi - lo), min(MIN_CRADLE_MM, hi - lo)) + (lo - table)
        if height <= 0:
            return None
        return _apply(mf.Manifold.extrude(ring, height).translate((0, 0, table)) + seat(s, table, height), back)

    def cut(solid, other, most: float) -> bool:
        return not _apart(solid, asm.parts[other].solid) and (solid ^ asm.parts[other].solid).volume() > most

    # each sleeve holds the lower ones (the seat and the ring, cut lower): a part the
    # lowest cuts into plainly, every one does (a cog's sleeve, from the table up
    # through the disks it stands on), and one boolean says so
    lowest = sleeve(shares[-1])
    if lowest is not None and any(cut(lowest, other, 2e-3) for other in asm.names):
        return None
    for share in shares:
        solid = lowest if share == shares[-1] else sleeve(share)      # (the lowest is built)
        if solid is None:
            return None
        if not any(cut(solid, other, 1e-3) for other in asm.names):
            v, f = manifold_to_arrays(solid)
            return FixtureDesign(name or f"cradle_{part}", "cradle", tuple(float(x) for x in up), {}, (part,), v, f)
    return None


def _apart(a, b) -> bool:
    """Whether two solids' bounding boxes are apart (then they cannot overlap)."""
    box_a, box_b = a.bounding_box(), b.bounding_box()
    return any(box_b[i] > box_a[i + 3] or box_b[i + 3] < box_a[i] for i in range(3))
