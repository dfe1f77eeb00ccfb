"""Height fields of closed meshes along a direction: the highest (or lowest) point of a
solid on each line parallel to it, on a grid across it.

Two rasterisations, for two uses:

* :func:`envelope` samples the envelope at the pixel centres (exact there): what the
  sliding-fit measurements (:mod:`.fits`) need.
* :func:`bounding_envelope` bounds it over each whole pixel (every triangle that touches
  a pixel's square raises the upper bound, or lowers the lower bound, to its extreme
  z): a sound test, whatever the pitch. :func:`swept_clear` uses it to prove that one
  solid leaves another along a direction without meeting it, which spares the exact
  event enumeration of :func:`~archimedes.modeler.geometry.collides` whenever
  the parts are farther apart across the motion than a pixel.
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

MAX_CELLS = 4_000_000     # grid cells; a coarser pitch is used above it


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
    tris = tris[(area2 > 1e-12) if upper else (area2 < -1e-12)]     # faces looking up (down)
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


def bounding_envelope(tris: np.ndarray, x0: float, y0: float, h: float, shape: tuple[int, int],
                      upper: bool) -> np.ndarray:
    """An upper (``upper``) or lower bound of the solid's envelope over each pixel's
    square ``[x0 + i h, x0 + (i + 1) h] x [y0 + j h, ...]``: the extreme z of every
    triangle facing up (``upper``; down for the lower bound), or seen edge-on, that
    touches the square. ``(nx, ny)``; ``-inf`` / ``inf`` where no triangle does.

    ``tris`` are a closed solid's outward triangles in a right-handed frame. Over any
    point of the square the solid's top lies on a face facing up or edge-on, which
    touches the square, so the faces facing the other way (about half) never raise the
    bound, nor add a square of their own."""
    nx_, ny_ = shape
    out = np.full(nx_ * ny_, -np.inf if upper else np.inf)
    area2 = _twice_area(tris)
    keep = (area2 >= -1e-12) if upper else (area2 <= 1e-12)
    tris, area2 = tris[keep], area2[keep]
    if len(tris) == 0:
        return out.reshape(shape)
    z = tris[:, :, 2].max(axis=1) if upper else tris[:, :, 2].min(axis=1)
    p = tris[:, :, :2]
    lo = np.floor((tris[:, :, :2].min(axis=1) - [x0, y0]) / h).astype(np.int64)
    hi = np.floor((tris[:, :, :2].max(axis=1) - [x0, y0]) / h).astype(np.int64)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, [nx_ - 1, ny_ - 1])
    ni, nj = hi[:, 0] - lo[:, 0] + 1, hi[:, 1] - lo[:, 1] + 1
    ok = (ni > 0) & (nj > 0)
    z, p, lo, ni, nj, area2 = z[ok], p[ok], lo[ok], ni[ok], nj[ok], area2[ok]
    count = ni * nj
    reduce = np.maximum.at if upper else np.minimum.at
    corners = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], float) * h
    start = 0
    while start < len(z):
        csum = np.cumsum(count[start:])
        stop = start + max(1, int(np.searchsorted(csum, _BLOCK, side="right")))
        sl = slice(start, stop)
        start = stop
        cnt = count[sl]
        owner = np.repeat(np.arange(len(cnt)), cnt)
        k = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        i = lo[sl][owner, 0] + k % ni[sl][owner]
        j = lo[sl][owner, 1] + k // ni[sl][owner]
        # keep the squares the triangle really meets: no edge of it has all four corners
        # outside (the separating-axis test, the box test having been passed)
        t = p[sl][owner]
        sq = np.c_[x0 + i * h, y0 + j * h][:, None, :] + corners[None]          # (k, 4, 2)
        twice = area2[sl][owner]
        sign = np.where(twice >= 0, 1.0, -1.0)
        degenerate = np.abs(twice) <= 1e-12          # a wall seen edge-on: keep its box
        meets = np.ones(len(i), bool)
        for e in range(3):
            a, b = t[:, e], t[:, (e + 1) % 3]
            side = ((b[:, None, 0] - a[:, None, 0]) * (sq[:, :, 1] - a[:, None, 1])
                    - (b[:, None, 1] - a[:, None, 1]) * (sq[:, :, 0] - a[:, None, 0])) * sign[:, None]
            meets &= degenerate | (side.max(axis=1) >= -1e-9)
        reduce(out, (i * ny_ + j)[meets], z[sl][owner][meets])
    return out.reshape(shape)


def swept_clear(va, fa, vb, fb, d, slack: float, pitch: float = 0.1) -> bool:
    """Whether solid A provably leaves solid B along ``d`` without meeting it: on every
    line parallel to ``d``, nothing of B lies above the lowest point of A by more than
    ``slack``, with both bounded over whole pixels (:func:`bounding_envelope`). ``False``
    means only that this test cannot tell."""
    frame = frame_along(d)
    pa, pb = np.asarray(va, float) @ frame, np.asarray(vb, float) @ frame
    lo = np.maximum(pa[:, :2].min(axis=0), pb[:, :2].min(axis=0))
    hi = np.minimum(pa[:, :2].max(axis=0), pb[:, :2].max(axis=0))
    if np.any(lo > hi):
        return True                        # their shadows across d do not even meet
    lo, hi = lo - pitch, hi + pitch
    h = max(pitch, float(np.sqrt(np.prod(hi - lo) / MAX_CELLS)))
    shape = tuple(int(x) for x in np.ceil((hi - lo) / h))
    bottom_a = bounding_envelope(pa[np.asarray(fa)], lo[0], lo[1], h, shape, upper=False)
    top_b = bounding_envelope(pb[np.asarray(fb)], lo[0], lo[1], h, shape, upper=True)
    both = np.isfinite(bottom_a) & np.isfinite(top_b)
    return bool(not both.any() or np.max(top_b[both] - bottom_a[both]) <= slack)
