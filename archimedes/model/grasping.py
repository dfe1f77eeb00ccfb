"""What each end effector can hold of a part presented with a given side up: the part's
own geometry (design frame) against ``knowledge_base/tools.yaml``. The planner's cost
model and the compiler's grasp planner both ask this, so that they choose alike."""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from ..transforms import rotation_between


TOP_BAND_MM = 0.05   # the vertices this close to a part's highest point make its top


def top_point(vertices: np.ndarray) -> np.ndarray:
    """Where a part is taken and set down: the centre (across) of its top, at its
    highest point, for ``vertices`` in a frame with z up. The top is every vertex within
    ``TOP_BAND_MM`` of the highest, so that a real export's slightly uneven top face,
    or a part tilted by a hundredth of a degree in the tray, gives the same point."""
    v = np.asarray(vertices, float)
    top = float(v[:, 2].max())
    band = v[v[:, 2] >= top - TOP_BAND_MM][:, :2]
    xy = 0.5 * (band.min(axis=0) + band.max(axis=0))
    return np.array([xy[0], xy[1], top])


_SHARED: OrderedDict = OrderedDict()      # the grasps of a part model turned one way
_SHARED_SIZE = 20_000


def candidates(part, up, tools: dict) -> list[tuple[str, float, float]]:
    """``(tool, width or area, grip depth)`` for the grasps the part's top allows, with
    ``up`` (design frame) up: the gripper's jaws across a band of the top, the vacuum
    cup on the flat top face; the gripper first. Worked out once per part model, turn,
    side up and tool limits: identical parts in the same orientation differ by a
    translation, which the grasps, measured along the design frame's axes, do not see
    (the cost model asks for every candidate plan, the compiler for every part)."""
    key = (part.signature, part.turn, tuple(float(x) for x in up), *limits(tools))
    if key in _SHARED:
        _SHARED.move_to_end(key)
    else:
        _SHARED[key] = _candidates(part, up, tools)
        if len(_SHARED) > _SHARED_SIZE:
            _SHARED.popitem(last=False)
    return list(_SHARED[key])


def limits(tools: dict) -> tuple[float, float, float]:
    """The tool limits the grasps depend on: the gripper's widths, the cup's least area."""
    g, vac = tools["gripper"], tools["vacuum"]
    return g["min_width_mm"], g["max_width_mm"], vac["min_flat_area_mm2"]


def _candidates(part, up, tools: dict) -> list[tuple[str, float, float]]:
    u = np.asarray(up, float)
    v = part.design_vertices
    h = v @ u
    top = h.max()
    height = float(np.ptp(h))
    out = []
    g = tools["gripper"]
    depth = min(0.3 * height, 5.0)
    band = v[h >= top - depth - 1e-9]
    r = rotation_between(u, (0.0, 0.0, 1.0))
    across = band @ r.T
    width = float(min(np.ptp(across[:, 0]), np.ptp(across[:, 1])))
    if g["min_width_mm"] <= width <= g["max_width_mm"]:
        out.append(("gripper", width, depth))
    n, area = part.face_areas
    facing = np.flatnonzero((n @ u) / np.maximum(2 * area, 1e-30) > 0.999)
    at_top = np.all(np.abs(v[part.faces[facing]] @ u - top) < 1e-6, axis=1)
    flat = float(area[facing[at_top]].sum())
    if flat >= tools["vacuum"]["min_flat_area_mm2"]:
        out.append(("vacuum", flat, 0.0))
    return out
