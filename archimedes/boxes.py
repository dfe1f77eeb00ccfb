"""The broad phase over axis-aligned boxes, shared by the loader's interference check,
the relations' contact search and the modeler's checks."""

from __future__ import annotations

import numpy as np


def common_volume(a: np.ndarray, b: np.ndarray) -> float:
    """The volume two boxes ``(2, 3)`` (min and max corners) have in common: a bound on
    the common volume of any two solids inside them (a disk on the disk below, whose
    boxes touch on a face, has none)."""
    sides = np.minimum(a[1], b[1]) - np.maximum(a[0], b[0])
    return float(np.prod(sides)) if sides.min() > 0 else 0.0


def overlapping_pairs(boxes: np.ndarray, margin: float = 0.0) -> list[tuple[int, int]]:
    """Index pairs whose boxes ``(n, 2, 3)``, each grown by ``margin`` on every side,
    overlap (sort and sweep on x), ascending."""
    boxes = np.asarray(boxes, float)
    order = np.argsort(boxes[:, 0, 0], kind="stable")
    lo, hi = boxes[order, 0] - margin, boxes[order, 1] + margin
    # the boxes starting (in x) before box k ends: a run right after k in this order
    ends = np.searchsorted(lo[:, 0], hi[:, 0], side="right")
    out = []
    for k in range(len(order)):
        j = np.arange(k + 1, ends[k])
        j = j[np.all(lo[j] <= hi[k], axis=1) & np.all(lo[k] <= hi[j], axis=1)]
        out += [(min(a, b), max(a, b)) for a, b in zip([int(order[k])] * len(j), order[j].tolist())]
    return sorted(out)


DENSE_PAIRS = 1 << 20       # box_pairs tests up to this many pairs all at once


def box_pairs(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray, hi_b: np.ndarray,
              margin: float = 0.0, cell=None) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays ``(i, j)``, ordered by ``i`` then ``j``, of every box ``i`` of set A
    ``(n, 3)`` and ``j`` of set B ``(m, 3)`` that overlap when each is grown by
    ``margin``. A uniform grid hash joined by sorting (no n x m matrix) whose cell is
    ``cell`` (a size, or one per axis), by default twice the larger of the two sets'
    median box sizes on each axis; the cell is coarsened while the boxes would fill
    more than 16 cells each on average."""
    lo_a, hi_a = np.asarray(lo_a, float) - margin, np.asarray(hi_a, float) + margin
    lo_b, hi_b = np.asarray(lo_b, float) - margin, np.asarray(hi_b, float) + margin
    empty = np.zeros(0, np.int64)
    if len(lo_a) == 0 or len(lo_b) == 0:
        return empty, empty
    if len(lo_a) * len(lo_b) <= DENSE_PAIRS:
        # few enough to test every pair at once (two plates face to face: thousands of
        # their triangles' boxes meet, each in many cells of a grid)
        meet = np.ones((len(lo_a), len(lo_b)), bool)
        for axis in range(3):
            meet &= lo_a[:, None, axis] <= hi_b[None, :, axis]
            meet &= lo_b[None, :, axis] <= hi_a[:, None, axis]
        i, j = np.nonzero(meet)
        return i.astype(np.int64), j.astype(np.int64)
    origin = np.minimum(lo_a.min(axis=0), lo_b.min(axis=0))
    top = np.maximum(hi_a.max(axis=0), hi_b.max(axis=0))
    span = top - origin
    if cell is None:
        # sized by the set of larger boxes: a cell sized by points or short edges would
        # give each of the other set's boxes dozens of cells
        cell = 2.0 * np.maximum(np.median(hi_a - lo_a, axis=0), np.median(hi_b - lo_b, axis=0))
    # per axis (long thin boxes get long thin cells), never finer than 1/256 of the span
    # on that axis, nor than 1/4096 of the largest (a flat set is one layer of cells)
    cell = np.maximum(np.broadcast_to(np.asarray(cell, float), (3,)),
                      np.maximum(np.maximum(span / 256.0, span.max() / 4096.0), 1e-6))

    def extent(c):                       # each box's first cell and its cell count per axis
        return [(np.floor((lo - origin) / c).astype(np.int64),
                 np.floor((hi - origin) / c).astype(np.int64)) for lo, hi in ((lo_a, hi_a), (lo_b, hi_b))]

    # a median far below the long boxes' size (edges seen end-on are points) would give
    # each long box hundreds of cells: coarsen until the entries stay near the boxes'
    # count (the pairs found do not depend on the cell, only the work does)
    spans = extent(cell)
    while np.any(cell < span) and sum(int((c1 - c0 + 1).prod(axis=1).sum()) for c0, c1 in spans) > \
            16 * (len(lo_a) + len(lo_b)):
        cell = cell * 2.0
        spans = extent(cell)
    dims = np.floor(span / cell).astype(np.int64) + 1

    def cells(c0, c1):
        # the boxes in one cell (most of them) keyed at once, the rest cell by cell
        n = c1 - c0 + 1
        count = n.prod(axis=1)
        one = np.flatnonzero(count == 1)
        many = np.flatnonzero(count > 1)
        cm, nm = c0[many], n[many]
        cnt = count[many]
        owner = np.repeat(np.arange(len(many)), cnt)
        k = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        nx, ny = nm[owner, 0], nm[owner, 1]
        ix = np.concatenate([c0[one, 0], cm[owner, 0] + k % nx])
        iy = np.concatenate([c0[one, 1], cm[owner, 1] + (k // nx) % ny])
        iz = np.concatenate([c0[one, 2], cm[owner, 2] + k // (nx * ny)])
        own = np.concatenate([one, many[owner]])
        key = ix + dims[0] * (iy + dims[1] * iz)
        order = np.argsort(key, kind="stable")
        return key[order], own[order]

    (key_a, own_a), (key_b, own_b) = (cells(c0, c1) for c0, c1 in spans)
    # for each entry of A, the run of B's entries with the same cell
    start = np.searchsorted(key_b, key_a, side="left")
    count = np.searchsorted(key_b, key_a, side="right") - start
    i = np.repeat(own_a, count)
    j = own_b[np.repeat(start, count) + (np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count))]
    # the boxes' overlap, an axis at a time on the pairs still standing
    for axis in range(3):
        if len(i) == 0:
            return empty, empty
        keep = (lo_a[i, axis] <= hi_b[j, axis]) & (lo_b[j, axis] <= hi_a[i, axis])
        i, j = i[keep], j[keep]
    # a pair sharing several cells is found in each: keep it once
    pairs = np.unique(i * len(lo_b) + j)
    return pairs // len(lo_b), pairs % len(lo_b)
