"""Sliding fits of any profile, from the geometry: is a part guided along a direction
inside (or around) another, how far, and with what lateral gap.

A part A *fits* B along its removal direction ``d`` when A leaves B along ``d`` but,
shifted sideways by the fit's lateral limit ``s`` both ways along some line across
``d``, it would run into B: it is guided, in a hole or in a slot (a slot open on one end
still guides). Its *exit* is how far it travels out along ``d`` before it could move
sideways by ``s`` in every direction, grazing B; its **engagement** is how far it
travels out before it is *free* of B: its exit plus the free margin (1 mm by default,
``fit.free_mm``: clear of its mate by that much, it moves sideways without grazing;
the AutoMate dataset's published disassembly distances use the same margin). Its
**clearance** is the lateral gap between the facing walls that guide it (per side;
negative where they overlap).

Both come from height fields rather than from recognising a shape, so a round pin, a
rectangular peg, a keyed plug or a cap over a post are treated alike:

* Along ``d``, A's *lower envelope* (its lowest point on each line parallel to ``d``)
  and B's *upper envelope* are rasterised on one grid across ``d``. A leaves B along
  ``d`` exactly when no line has B above A.
* A copy of A shifted by ``s * u`` and brought down along ``-d`` from far away first
  meets B at the offset ``max(top_B(q) - bottom_A(q - s u))`` over the grid: that is the
  last offset at which A, shifted, still collides. A is guided when that offset exceeds
  the least engagement for both senses of one of four lines across ``d`` (45 degrees
  apart); the exit is its largest value over the eight senses.
* Tessellated mating faces overlap by slivers a few micrometres deep; A is first eroded
  by the overlap tolerance so that they do not read as material above it.
* The clearance is measured along the normals of A's walls across ``d`` to B's walls.

The grid's pitch bounds the error of the engagement on sloped faces (a chamfer); on
faces across ``d`` (the usual seat and rim) the answer is exact to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..boxes import box_pairs
from .geometry import face_normals, pair_ray_hits, ray_hits, shrink, triangles
from .heightfield import envelope, frame_along

# barycentric weights of the sample points on a face: its centre, and towards each corner
# and each edge's middle
_WEIGHTS = np.array([[1 / 3, 1 / 3, 1 / 3], [0.7, 0.15, 0.15], [0.15, 0.7, 0.15], [0.15, 0.15, 0.7],
                     [0.45, 0.45, 0.1], [0.1, 0.45, 0.45], [0.45, 0.1, 0.45]])


@dataclass(frozen=True)
class FitLimits:
    """What counts as a fit (``knowledge_base/tolerances.yaml``)."""

    lateral_mm: float          # the fit's lateral limit s at least ...
    lateral_fraction: float    # ... or this fraction of A's width across d
    min_engagement_mm: float   # shallower guidance is a seat, not an insertion
    pitch_mm: float            # grid pitch of the height fields (finest)
    overlap_mm: float          # tessellation overlaps up to this deep are not material
    free_mm: float = 0.0       # this far clear of B along d, A is free of it


@dataclass(frozen=True)
class SlidingFit:
    engagement: float          # mm travelled out along d before A is free of B (exit + free margin)
    point: tuple               # design frame: the centre of A's guided section, at its lowest
    clearance: float | None    # mm per side between the guiding walls (None: not measured)
    role: str                  # "peg": A inside B; "hole": A around B
    lateral: float             # the lateral limit s used (mm)


MAX_CELLS = 4_000_000     # grid cells per envelope; a coarser pitch is used above it
_ALL_PAIRS = 200_000      # wall rays times mate walls tested all against all; a broad phase above


def _shifted_exit(top_b: np.ndarray, bottom_a: np.ndarray, di: int, dj: int) -> float:
    """``max(top_b[q] - bottom_a[q - (di, dj)])`` over cells where both exist."""
    nx_, ny_ = top_b.shape
    bi = slice(max(di, 0), nx_ + min(di, 0))
    bj = slice(max(dj, 0), ny_ + min(dj, 0))
    ai = slice(max(-di, 0), nx_ + min(-di, 0))
    aj = slice(max(-dj, 0), ny_ + min(-dj, 0))
    diff = top_b[bi, bj] - bottom_a[ai, aj]
    diff = diff[np.isfinite(diff)]
    return float(diff.max()) if len(diff) else -np.inf


def _may_be_guided(alo, ahi, blo, bhi, lines, h: float, origin) -> bool:
    """Whether A, shifted both ways along one of the ``lines`` (pixel offsets of pitch
    ``h``), could meet B each way, from their boxes across ``d`` (``alo``, ``ahi`` for
    A, ``blo``, ``bhi`` for B). The height fields hold values only at pixel centres
    (``origin + (i + 0.5) h``) in each solid's shadow (A's box holds that of A eroded),
    and the shifts are whole pixels, so a shifted A meets B only at a pixel centre
    inside both its box, shifted, and B's: a pair for which there is none is not in a
    fit, and is dismissed without rasterising. Most pairs near each other are not in
    one; many merely touch (a disk on the disk below it, moved sideways), their boxes
    meeting along a line between two rows of centres."""
    eps = 1e-9 * (1.0 + float(np.max(np.abs(np.r_[alo, ahi, blo, bhi]))))

    def meets(di: int, dj: int) -> bool:
        shift = np.array([di, dj], float) * h
        lo = np.maximum(alo + shift, blo) - eps
        hi = np.minimum(ahi + shift, bhi) + eps
        # the first and last centres within [lo, hi] on each axis (the envelopes' rule)
        return bool(np.all(np.ceil((lo - origin) / h - 0.5) <= np.floor((hi - origin) / h - 0.5)))

    return any(meets(*one) and meets(*other) for one, other in lines)


def sliding_fit(va, fa, vb, fb, d, limits: FitLimits, gap: float) -> SlidingFit | None:
    """A's sliding fit in B along A's removal direction ``d`` (see the module docstring),
    or ``None``: A does not leave B along ``d``, or it is not guided for at least
    ``limits.min_engagement_mm``. ``gap`` is the contact tolerance (surfaces closer than
    it touch): it is the slack allowed in the removability test."""
    frame = frame_along(d)
    pa, pb = np.asarray(va, float) @ frame, np.asarray(vb, float) @ frame
    if pb[:, 2].max() - pa[:, 2].min() < limits.min_engagement_mm:
        return None                                   # B ends below the least engagement
    width = float(np.min(np.ptp(pa[:, :2], axis=0)))
    s = max(limits.lateral_mm, limits.lateral_fraction * width)
    lo = pa[:, :2].min(axis=0) - s - limits.pitch_mm
    hi = pa[:, :2].max(axis=0) + s + limits.pitch_mm
    blo, bhi = pb[:, :2].min(axis=0), pb[:, :2].max(axis=0)
    if np.any(np.maximum(lo, blo) > np.minimum(hi, bhi)):
        return None                                   # B is nowhere across A's shadow
    h = max(limits.pitch_mm, float(np.sqrt(np.prod(hi - lo) / MAX_CELLS)), s / 64)
    k = int(np.ceil(s / h))
    kd = int(np.ceil(s / h / np.sqrt(2)))
    lines = [((k, 0), (-k, 0)), ((0, k), (0, -k)), ((kd, kd), (-kd, -kd)), ((kd, -kd), (-kd, kd))]
    if not _may_be_guided(pa[:, :2].min(axis=0), pa[:, :2].max(axis=0), blo, bhi, lines, h, lo):
        return None                                   # free sideways both ways on every line
    shape = np.ceil((hi - lo) / h).astype(np.int64)
    # only the window over B's shadow, widened by the largest shift (k h < s + h), is ever
    # compared: a hub over a pin rasterises the pin's neighbourhood, not the whole hub
    start = np.maximum(np.floor((blo - s - 2 * h - lo) / h).astype(np.int64), 0)
    stop = np.minimum(np.ceil((bhi + s + 2 * h - lo) / h).astype(np.int64), shape)
    if np.any(stop <= start):
        return None
    window = dict(start=tuple(int(x) for x in start), shape=tuple(int(x) for x in stop - start))
    ta, tb = triangles(pa, fa), triangles(pb, fb)
    pa_in = shrink(pa, fa, limits.overlap_mm) if limits.overlap_mm > 0 else pa
    bottom_a = envelope(triangles(pa_in, fa), lo[0], lo[1], h, upper=False, **window)
    top_b = envelope(tb, lo[0], lo[1], h, upper=True, **window)
    if _shifted_exit(top_b, bottom_a, 0, 0) > gap:
        return None                                   # B lies above A somewhere: not removable
    exits = [[_shifted_exit(top_b, bottom_a, i, j) for i, j in line] for line in lines]
    if not any(min(pair) >= limits.min_engagement_mm for pair in exits):
        return None                                   # free sideways both ways on every line
    # the erosion raised A's bottom by the overlap tolerance: give it back
    exit_ = max(max(pair) for pair in exits) + limits.overlap_mm
    # the guided band along d: from A's bottom up to where it comes out
    z_lo = float(pa[:, 2].min())
    z_hi = z_lo + exit_
    role = _role(pa, pb, z_lo, z_hi)
    clearance = _wall_gap(ta, tb, z_lo, z_hi, s)
    band = pa[pa[:, 2] <= z_hi + 1e-9]
    centre = np.r_[0.5 * (band[:, :2].min(axis=0) + band[:, :2].max(axis=0)), z_lo] @ frame.T
    return SlidingFit(round(exit_ + limits.free_mm, 4) + 0.0, tuple(float(x) for x in np.round(centre, 6) + 0.0),
                      None if clearance is None else round(clearance, 4) + 0.0, role, round(s, 4))


def _role(pa, pb, z_lo, z_hi) -> str:
    """``"peg"`` when A's extent across ``d`` inside the guided band is within B's there,
    ``"hole"`` when it surrounds B's (a cap over a post, a ring over a boss)."""
    band_a = pa[(pa[:, 2] >= z_lo - 1e-6) & (pa[:, 2] <= z_hi + 1e-6), :2]
    band_b = pb[(pb[:, 2] >= z_lo - 1e-6) & (pb[:, 2] <= z_hi + 1e-6), :2]
    if len(band_a) == 0 or len(band_b) == 0:
        return "peg"
    span_a = float(np.prod(np.ptp(band_a, axis=0)))
    span_b = float(np.prod(np.ptp(band_b, axis=0)))
    return "peg" if span_a <= span_b else "hole"


def _wall_gap(ta, tb, z_lo, z_hi, reach, samples: int = 300) -> float | None:
    """The median gap (mm, negative where the walls overlap) from A's walls across ``d``
    in the band ``[z_lo, z_hi]``, along their outward normals, to B's walls that face
    them within ``reach``. ``None`` when no wall faces another."""
    na, nb = face_normals(ta), face_normals(tb)
    # points on A's walls inside the band: a few per face (a wall face may be far longer
    # than the band), away from the face's edges
    wall = np.flatnonzero((np.abs(na[:, 2]) < 0.3) & (ta[:, :, 2].max(axis=1) > z_lo)
                          & (ta[:, :, 2].min(axis=1) < z_hi))
    if len(wall) == 0:
        return None
    pts = np.einsum("sk,mkj->msj", _WEIGHTS, ta[wall])                 # (m, s, 3)
    inside = (pts[:, :, 2] > z_lo) & (pts[:, :, 2] < z_hi)
    face, sample = np.nonzero(inside)
    if len(face) == 0:
        return None
    keep = np.arange(len(face))[:: max(1, len(face) // samples)]        # deterministic thinning
    origins, normals = pts[face[keep], sample[keep]], na[wall][face[keep]]
    lo, hi = origins.min(axis=0) - reach, origins.max(axis=0) + reach
    lo[2], hi[2] = z_lo, z_hi
    near_b = (np.abs(nb[:, 2]) < 0.3) & np.all(tb.max(axis=1) >= lo, axis=1) & np.all(tb.min(axis=1) <= hi, axis=1)
    jdx = np.flatnonzero(near_b)
    if len(jdx) == 0:
        return None
    if len(origins) * len(jdx) <= _ALL_PAIRS:
        ray, tri, t = ray_hits(origins, normals, tb[jdx])
    else:
        # a finely tessellated mate: each ray, as its segment within reach, only against
        # the walls its box meets (the same hits, in the same order of ray, then wall)
        ends = np.stack([origins - reach * normals, origins + reach * normals])
        ray, tri = box_pairs(ends.min(axis=0), ends.max(axis=0), tb[jdx].min(axis=1), tb[jdx].max(axis=1),
                             1e-6 * (1.0 + reach))
        hit, t = pair_ray_hits(origins[ray], normals[ray], tb[jdx][tri])
        ray, tri, t = ray[hit], tri[hit], t[hit]
    facing = (np.abs(t) <= reach) & (np.einsum("ij,ij->i", normals[ray], nb[jdx][tri]) < -0.5)
    ray, t = ray[facing], t[facing]
    if len(t) == 0:
        return None
    # each ray's nearest facing wall (by |t|)
    order = np.lexsort((np.abs(t), ray))
    ray, t = ray[order], t[order]
    first = np.ones(len(ray), bool)
    first[1:] = ray[1:] != ray[:-1]
    return float(np.median(t[first]))
