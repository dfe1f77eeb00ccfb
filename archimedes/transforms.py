"""Rigid transforms as 4x4 homogeneous matrices.

Names say their frames: ``world_from_part @ p_part`` gives a point in the world (design)
frame. Angles in specs are degrees; rotations are extrinsic about x, then y, then z.
"""

from __future__ import annotations

import numpy as np


AXIS_NAMES = {(0.0, 0.0, 1.0): "+z", (0.0, 0.0, -1.0): "-z", (1.0, 0.0, 0.0): "+x",
              (-1.0, 0.0, 0.0): "-x", (0.0, 1.0, 0.0): "+y", (0.0, -1.0, 0.0): "-y"}


def direction_name(d) -> str:
    """``+z``, ``-x``, ... for axis directions (design frame), else the vector."""
    key = tuple(round(float(x), 9) + 0.0 for x in d)
    return AXIS_NAMES.get(key, "(" + ", ".join(f"{x:.3f}" for x in d) + ")")


def cross(a, b) -> np.ndarray:
    """``np.cross`` over the last axis of 3-vectors, broadcasting, without its axis
    bookkeeping (about 2.5 times faster; the same bits)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def rotation_xyz(rx_deg: float, ry_deg: float, rz_deg: float) -> np.ndarray:
    """3x3 rotation: about fixed x by rx, then fixed y by ry, then fixed z by rz (degrees)."""
    rx, ry, rz = np.radians([rx_deg, ry_deg, rz_deg])
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    mx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    my = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    mz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    out = mz @ my @ mx
    out[np.abs(out) < 1e-15] = 0.0
    return out


def pose(translate=(0.0, 0.0, 0.0), rotate_deg=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 pose from a translation and xyz rotation angles in degrees."""
    m = np.eye(4)
    m[:3, :3] = rotation_xyz(*rotate_deg)
    m[:3, 3] = translate
    return m


def rotation_between(a, b) -> np.ndarray:
    """3x3 rotation taking unit vector ``a`` onto unit vector ``b`` (shortest arc)."""
    a = np.asarray(a, float) / np.linalg.norm(a)
    b = np.asarray(b, float) / np.linalg.norm(b)
    v = cross(a, b)
    c = float(np.dot(a, b))
    if c < -1 + 1e-12:  # opposite: turn half a turn about any axis normal to a
        axis = cross(a, [1.0, 0, 0])
        if np.linalg.norm(axis) < 1e-6:
            axis = cross(a, [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def basis(n) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``u, w`` completing unit ``n`` to a right-handed frame."""
    n = np.asarray(n, float)
    u = cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    return u, cross(n, u)


def apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to ``points : (n, 3)``."""
    points = np.asarray(points, float)
    return points @ matrix[:3, :3].T + matrix[:3, 3]
