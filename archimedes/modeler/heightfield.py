"""Height fields of closed meshes along a direction: the highest (or lowest) point of a
solid on each line parallel to it, on a grid across it, sampled at the pixel centres
(exact there): what the sliding-fit measurements (:mod:`.fits`) need.
"""

from __future__ import annotations

import numpy as np

from ..transforms import basis

_BLOCK = 1 << 22          # pixel candidates rasterised per numpy block


def frame_along(d) -> np.ndarray:
    """``(3, 3)``: columns ``u, w, d``; points times it are in grid coordinates (x, y
    across ``d``, z along it)."""
    u, w = basis(d)
    return np.stack([u, w, np.asarray(d, float)], axis=1)


def _twice_area(tris: np.ndarray) -> np.ndarray:
    """Twice each triangle's signed area across the grid (x, y): positive for a face of a
    closed mesh that looks up (+z), negative for one that looks down."""
    return ((tris[:, 1, 0] - tris[:, 0, 0]) * (tris[:, 2, 1] - tris[:, 0, 1])
            - (tris[:, 2, 0] - tris[:, 0, 0]) * (tris[:, 1, 1] - tris[:, 0, 1]))


def envelope(tris: np.ndarray, x0: float, y0: float, h: float, shape: tuple[int, int],
             upper: bool, start: tuple[int, int] = (0, 0)) -> np.ndarray:
    """The upper (``max z``) or lower (``min z``) envelope of the closed mesh ``tris :
    (m, 3, 3)`` given in grid coordinates (x, y across, z along), sampled at the pixel
    centres ``(x0 + (i + 0.5) h, y0 + (j + 0.5) h)``; ``-inf`` / ``inf`` where the solid
    does not cover a centre. ``(nx, ny)``: the pixels ``i0 <= i < i0 + nx``,
    ``j0 <= j < j0 + ny`` of the lattice, ``start = (i0, j0)`` (a window of a larger
    grid has the same centres, to the bit, as that grid has there).

    On a closed mesh the top of a line is on a face that looks up (the bottom on one that
    looks down), so only those are rasterised: row by row, each triangle's span on the
    row's centre line, then the pixels in the span, with z from the face's plane."""
    nx_, ny_ = shape
    i0, j0 = start
    out = np.full(nx_ * ny_, -np.inf if upper else np.inf)
    area2 = _twice_area(tris)
    # the faces looking up (down) whose x extent holds a column of the window's centres:
    # a face outside them covers none (its span on any row lies within its extent)
    x = tris[:, :, 0]
    tris = tris[((area2 > 1e-12) if upper else (area2 < -1e-12))
                & (np.floor((x.max(axis=1) - x0) / h - 0.5) >= i0)
                & (np.ceil((x.min(axis=1) - x0) / h - 0.5) <= i0 + nx_ - 1)]
    if len(tris) == 0:
        return out.reshape(shape)
    # the plane of each face: z = a x + b y + c
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    n = np.cross(e1, e2)
    a, b = -n[:, 0] / n[:, 2], -n[:, 1] / n[:, 2]
    c = tris[:, 0, 2] - a * tris[:, 0, 0] - b * tris[:, 0, 1]
    y = tris[:, :, 1]
    j_lo = np.maximum(np.ceil((y.min(axis=1) - y0) / h - 0.5), j0).astype(np.int64)
    j_hi = np.minimum(np.floor((y.max(axis=1) - y0) / h - 0.5), j0 + ny_ - 1).astype(np.int64)
    rows = np.maximum(j_hi - j_lo + 1, 0)
    reduce = np.maximum.at if upper else np.minimum.at
    start = 0
    while start < len(tris):
        csum = np.cumsum(rows[start:])
        stop = start + max(1, int(np.searchsorted(csum, _BLOCK // 8, side="right")))
        sl = np.arange(start, stop)
        start = stop
        cnt = rows[sl]
        owner = np.repeat(sl, cnt)
        j = j_lo[owner] + np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        yc = y0 + (j + 0.5) * h
        # the triangle's span on the line y = yc: where its edges cross it
        t = tris[owner]
        xs = []
        for k in range(3):
            pk, qk = t[:, k], t[:, (k + 1) % 3]
            dy = qk[:, 1] - pk[:, 1]
            crosses = (np.minimum(pk[:, 1], qk[:, 1]) <= yc) & (np.maximum(pk[:, 1], qk[:, 1]) >= yc) & (dy != 0)
            x = pk[:, 0] + (yc - pk[:, 1]) * (qk[:, 0] - pk[:, 0]) / np.where(dy != 0, dy, 1.0)
            xs.append(np.where(crosses, x, np.nan))
        xs = np.stack(xs, axis=1)
        spans = np.isfinite(xs).any(axis=1)
        xmin = np.where(spans, np.nanmin(np.where(spans[:, None], xs, 0.0), axis=1), 1.0)
        xmax = np.where(spans, np.nanmax(np.where(spans[:, None], xs, 0.0), axis=1), 0.0)
        i_lo = np.maximum(np.ceil((xmin - x0) / h - 0.5), i0).astype(np.int64)
        i_hi = np.minimum(np.floor((xmax - x0) / h - 0.5), i0 + nx_ - 1).astype(np.int64)
        width = np.maximum(i_hi - i_lo + 1, 0)
        row = np.repeat(np.arange(len(width)), width)
        i = i_lo[row] + np.arange(int(width.sum())) - np.repeat(np.cumsum(width) - width, width)
        f = owner[row]
        z = a[f] * (x0 + (i + 0.5) * h) + b[f] * yc[row] + c[f]
        reduce(out, (i - i0) * ny_ + (j[row] - j0), z)
    return out.reshape(shape)
