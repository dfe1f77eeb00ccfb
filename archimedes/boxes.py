"""The broad phase over axis-aligned boxes, shared by the loader's interference check,
the relations' contact search and the modeler's checks."""

from __future__ import annotations

import numpy as np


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
