"""Headless pictures of parts: pybullet's TinyRenderer draws, matplotlib labels.

Everything is CPU-only and deterministic: the same scene gives the same PNG bytes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..modeler.geometry import face_normals, triangles
from ..optional import pybullet, quiet_stdout
from .figures import png_bytes, pyplot


@dataclass
class Body:
    """A mesh to draw: ``vertices (n, 3)`` in mm in the scene frame, ``faces (m, 3)``."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    color: tuple[float, float, float]
    label: str | None = None


def mesh_visual(cid: int, vertices: np.ndarray, faces: np.ndarray, color, specular: float = 0.3) -> int:
    """A pybullet visual shape of a triangle mesh (pybullet units), flat-shaded: each
    triangle gets its own vertices and its face normal."""
    p = pybullet()
    tris = triangles(np.asarray(vertices, float), np.asarray(faces))
    normals = np.repeat(face_normals(tris), 3, axis=0)
    verts = tris.reshape(-1, 3)
    return p.createVisualShape(p.GEOM_MESH, vertices=verts.tolist(), indices=list(range(len(verts))),
                               normals=normals.tolist(), rgbaColor=[*color, 1.0],
                               specularColor=[specular] * 3, physicsClientId=cid)


def _view(center, radius, azimuth_deg, elevation_deg, width, height):
    p = pybullet()

    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    eye_dir = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    fov = 30.0
    dist = radius / np.sin(np.radians(fov / 2)) * 1.05
    eye = center + dist * eye_dir
    view = p.computeViewMatrix(eye.tolist(), center.tolist(), [0, 0, 1])
    proj = p.computeProjectionMatrixFOV(fov, width / height, dist * 0.05, dist * 4)
    return view, proj


def render_rgb(bodies: list[Body], width=1200, height=900, azimuth_deg=-50.0, elevation_deg=28.0):
    """Render ``bodies``.

    Returns
    -------
    rgb : (height, width, 3) uint8
    segment : (height, width) int
        Index into ``bodies`` of the body seen at each pixel, -1 for background.
    """
    p = pybullet()
    scale = 1e-3  # draw in metres: pybullet's numerics are tuned for them
    with quiet_stdout():
        cid = p.connect(p.DIRECT)
    try:
        all_v = np.concatenate([b.vertices for b in bodies]) * scale
        lo, hi = all_v.min(axis=0), all_v.max(axis=0)
        center = (lo + hi) / 2
        radius = max(np.linalg.norm(hi - lo) / 2, 1e-6)
        ids = {}
        for i, b in enumerate(bodies):
            vis = mesh_visual(cid, b.vertices * scale, b.faces, b.color)
            ids[p.createMultiBody(0, -1, vis, physicsClientId=cid)] = i
        view, proj = _view(center, radius, azimuth_deg, elevation_deg, width, height)
        _, _, rgba, _, seg = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
            lightDirection=[0.4, -0.6, 1.0], lightAmbientCoeff=0.55, lightDiffuseCoeff=0.55,
            lightSpecularCoeff=0.15, physicsClientId=cid)
    finally:
        p.disconnect(cid)
    rgb = np.asarray(rgba, np.uint8).reshape(height, width, 4)[:, :, :3].copy()
    seg = np.asarray(seg, np.int64).reshape(height, width)
    lut = np.full(max(ids) + 2, -1)
    for uid, i in ids.items():
        lut[uid] = i
    segment = np.where(seg >= 0, lut[np.clip(seg, 0, len(lut) - 1)], -1)
    return rgb, segment


def labelled_png(bodies: list[Body], title: str, subtitle: str = "", width=1200, height=900,
                 azimuth_deg=-50.0, elevation_deg=28.0) -> bytes:
    """A PNG of the bodies with a title and a leader-line label on each labelled body."""
    plt = pyplot()
    rgb, segment = render_rgb(bodies, width, height, azimuth_deg, elevation_deg)
    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.imshow(rgb, interpolation="nearest")
    ax.set_axis_off()
    ax.text(0.02, 0.975, title, transform=ax.transAxes, fontsize=18, fontweight="bold", va="top")
    if subtitle:
        ax.text(0.02, 0.935, subtitle, transform=ax.transAxes, fontsize=11, va="top", color="#444")
    anchors, hidden = [], []
    for i, b in enumerate(bodies):
        if not b.label:
            continue
        ys, xs = np.nonzero(segment == i)
        if len(xs) < 20:
            hidden.append(b.label)
            continue
        # the visible pixel of the body nearest the middle of its visible area
        k = np.argmin((xs - xs.mean()) ** 2 + (ys - ys.mean()) ** 2)
        anchors.append((b.label, float(xs[k]), float(ys[k])))
    # labels go in two columns at the sides, ordered by their anchors' heights
    for side in ("left", "right"):
        group = [a for a in anchors if (a[1] < width / 2) == (side == "left")]
        group.sort(key=lambda a: a[2])
        for k, (label, x0, y0) in enumerate(group):
            y = height * (0.14 + 0.78 * (k + 0.5) / len(group))
            x = width * (0.03 if side == "left" else 0.97)
            ax.annotate(label, xy=(x0, y0), xytext=(x, y), textcoords="data",
                        ha="left" if side == "left" else "right", va="center", fontsize=10,
                        arrowprops=dict(arrowstyle="-", color="#333", lw=0.7, shrinkA=2, shrinkB=1),
                        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="#999", lw=0.5))
    if hidden:
        ax.text(0.02, 0.02, "not visible from here: " + ", ".join(hidden), transform=ax.transAxes,
                fontsize=9, color="#555", va="bottom")
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    return png_bytes(fig, dpi=dpi)
