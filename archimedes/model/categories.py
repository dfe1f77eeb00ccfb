"""Part categories, inferred from geometry where the assembly does not give them.

The thresholds live in ``knowledge_base/categories.yaml``.
"""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from ..transforms import basis
from ..resources import knowledge


def known_categories() -> dict:
    return knowledge("categories")["categories"]


def default_material(category: str) -> str:
    return known_categories().get(category, {}).get("material", "steel")


def shape_summary(vertices: np.ndarray, faces: np.ndarray, volume: float, centroid) -> dict:
    """Principal-axis measures of a solid: is it round, about which axis, and its extents.

    Returns ``round`` (bool), ``axis`` (3,), ``height`` and ``diameter`` (mm, along and
    across the axis), ``extents`` (3,) sorted, and ``fill`` (volume over the enclosing
    cylinder for round parts, over the principal box otherwise).
    """
    v = np.asarray(vertices, float) - np.asarray(centroid, float)
    tris = v[np.asarray(faces)]
    # inertia of the solid from signed tetrahedra (unit density)
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    cov = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            s = (a[:, i] * a[:, j] + b[:, i] * b[:, j] + c[:, i] * c[:, j]
                 + (a[:, i] + b[:, i] + c[:, i]) * (a[:, j] + b[:, j] + c[:, j]))
            cov[i, j] = np.sum(det * s) / 120.0
    inertia = np.trace(cov) * np.eye(3) - cov
    moments, axes = np.linalg.eigh(inertia)
    cfg = knowledge("categories")["inference"]
    rtol = cfg["round_tolerance"]
    # a round part has two equal moments; its axis is the third
    scale = max(moments.max(), 1e-30)
    axis = None
    if abs(moments[0] - moments[1]) <= rtol * scale and abs(moments[2] - moments[1]) > rtol * scale:
        axis = axes[:, 2]
    elif abs(moments[1] - moments[2]) <= rtol * scale and abs(moments[0] - moments[1]) > rtol * scale:
        axis = axes[:, 0]
    proj = v @ axes
    extents = np.sort(proj.max(axis=0) - proj.min(axis=0))
    out = {"round": False, "axis": None, "extents": extents.tolist()}
    if axis is not None:
        along = v @ axis
        radial = np.linalg.norm(v - np.outer(along, axis), axis=1)
        height, diameter = float(np.ptp(along)), float(2 * radial.max())
        # equal moments are not enough (a square bar has them): the silhouette across the
        # axis must fill its circumscribed circle
        u, w = basis(axis)
        hull = mf.CrossSection.hull_points(np.c_[v @ u, v @ w])
        if hull.area() >= 0.95 * np.pi * (diameter / 2) ** 2:
            out.update(round=True, axis=axis.tolist(), height=height, diameter=diameter,
                       fill=float(volume / (np.pi * diameter ** 2 / 4 * height)))
            return out
    out["fill"] = float(volume / max(np.prod(extents), 1e-30))
    return out


def infer_category(summary: dict) -> str:
    """A category name for a :func:`shape_summary` (see ``categories.yaml``)."""
    cfg = knowledge("categories")["inference"]
    if summary["round"]:
        ratio = summary["height"] / summary["diameter"]
        fill = summary["fill"]
        if ratio >= cfg["slender_ratio"]:
            return "pin" if summary["diameter"] <= cfg["pin_max_diameter"] else "shaft"
        if ratio <= cfg["washer_ratio"] and fill < cfg["bore_fraction"]:
            return "washer"
        if ratio <= cfg["flat_ratio"]:
            return "disk"
        if fill < cfg["tube_fraction"]:
            return "spacer"
        return "collar" if fill < cfg["bore_fraction"] else "block"
    e = summary["extents"]
    if e[0] <= cfg["plate_ratio"] * e[2]:
        return "plate"
    if summary["fill"] < cfg["hollow_fraction"]:
        return "housing"
    return "block"
