"""The precomputed least-squares vision fit (paper §V).

A part in the tray is located from ``n`` features (its outline corners, hole centres)
seen by the camera. In the tray plane the measured features ``q_i`` are the nominal ones
``p_i`` moved by a rotation and a translation, ``q = [[a, -b], [b, a]] p + t`` with
``a = s cos(theta)``, ``b = s sin(theta)``: linear in ``x = (a, b, tx, ty)``. So the
least-squares pose is ``x = F q`` for a fixed 4 x 2n matrix ``F``, the pseudo-inverse of
the nominal design matrix, computed at compile time; at run time one matrix multiply
gives the pose correction, whatever the rotation. ``s`` (ideally 1) is a check on the
measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VisionFit:
    """The fit of one part: its nominal feature points (tray plane, mm, about their
    centroid ``origin``) and the matrix ``F`` with ``(a, b, tx, ty) = F @ q``."""

    part: str
    nominal: np.ndarray      # (n, 2), relative to origin
    origin: np.ndarray       # (2,)
    matrix: np.ndarray       # (4, 2n)
    design_points: np.ndarray | None = None   # (n, 3): the part's points the features are

    def to_data(self) -> dict:
        return {"part": self.part, "features": np.round(self.nominal + self.origin, 6).tolist(),
                "origin": np.round(self.origin, 6).tolist(), "matrix": np.round(self.matrix, 9).tolist()}


def design_matrix(points: np.ndarray) -> np.ndarray:
    """The (2n, 4) matrix A with A @ (a, b, tx, ty) = the moved points, stacked x, y."""
    p = np.asarray(points, float)
    a = np.zeros((2 * len(p), 4))
    a[0::2] = np.c_[p[:, 0], -p[:, 1], np.ones(len(p)), np.zeros(len(p))]
    a[1::2] = np.c_[p[:, 1], p[:, 0], np.zeros(len(p)), np.ones(len(p))]
    return a


def precompute(part: str, features: np.ndarray, design_points: np.ndarray | None = None) -> VisionFit:
    """The compile-time half: centre the features and take the pseudo-inverse.
    ``design_points`` are the part's points (design frame) that show as the features."""
    f = np.asarray(features, float)
    if len(f) < 2:
        raise ValueError(f"part '{part}' needs at least two features to be located")
    origin = f.mean(axis=0)
    nominal = f - origin
    a = design_matrix(nominal)
    if np.linalg.matrix_rank(a) < 4:
        raise ValueError(f"the features of part '{part}' do not fix its pose")
    points = np.c_[f, np.zeros(len(f))] if design_points is None else np.asarray(design_points, float)
    return VisionFit(part, nominal, origin, np.linalg.pinv(a), points)


def solve(fit: VisionFit, measured: np.ndarray) -> dict:
    """The run-time half: one multiply. Returns the offset of the part from its nominal
    pose (dx, dy in mm, dtheta in degrees) and the scale check."""
    q = (np.asarray(measured, float) - fit.origin).reshape(-1)
    a, b, tx, ty = fit.matrix @ q
    return {"dx": float(tx), "dy": float(ty), "dtheta_deg": float(math.degrees(math.atan2(b, a))),
            "scale": float(math.hypot(a, b))}


def features_of(part, count: int = 8) -> np.ndarray:
    """Feature points of a part seen from above in its design frame (see
    :func:`presented_features`)."""
    return presented_features(part, np.eye(3), count)[0]


def presented_features(part, rotation: np.ndarray, count: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Feature points of a part presented turned by ``rotation`` (design to tray axes),
    seen from above: corners of its top-view outline (at most ``count``, spread evenly),
    as tray-plane x, y, and the part's vertices (design frame) that show as them.

    The fit takes the correspondence of measured to nominal features as known (the
    nominal pose is known, so features are matched by nearness). For a round part the
    outline alone cannot show its rotation; only its position is then meaningful.
    """
    r = np.asarray(rotation, float)
    m = np.eye(4)[:3]
    m[:, :3] = r
    solid = part.solid if np.allclose(r, np.eye(3)) else part.solid.transform(m.tolist())
    ring = np.asarray(solid.project().hull().to_polygons()[0], float)
    idx = np.linspace(0, len(ring), num=min(count, len(ring)), endpoint=False).astype(int)
    xy = ring[idx]
    v = part.design_vertices
    turned = v @ r.T
    nearest = np.argmin(np.linalg.norm(turned[None, :, :2] - xy[:, None, :], axis=2), axis=1)
    return xy, v[nearest]
