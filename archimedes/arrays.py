"""numpy helpers that the stages share."""

from __future__ import annotations

import numpy as np


def unique_rows(rows: np.ndarray, return_index: bool = False, return_inverse: bool = False):
    """``np.unique(rows, axis=0, ...)`` for a ``(m, k)`` array of whole numbers (ints, or
    floats already rounded), with the same results in the same order: each row packed
    into one integer (the first column the most significant digit) when they fit in 62
    bits, which numpy sorts several times faster than rows. Returns the unique rows,
    then the first index of each and each row's index among them, as asked."""
    rows = np.asarray(rows)
    packed = None
    if rows.ndim == 2 and len(rows):
        lo, hi = rows.min(axis=0), rows.max(axis=0)
        span = [int(x) + 1 for x in hi - lo]
        whole = rows.dtype.kind in "iu" or bool(np.all(np.isfinite(rows)) and np.all(rows == np.round(rows)))
        if whole and np.prod([float(s) for s in span]) < 2.0 ** 62:
            shifted = (rows - lo).astype(np.int64)
            packed = np.zeros(len(rows), np.int64)
            for c, s in enumerate(span):
                packed = packed * s + shifted[:, c]
    if packed is None:
        found = np.unique(rows, axis=0, return_index=True, return_inverse=True)
        first, inverse = found[1], found[2]
    else:
        _, first, inverse = np.unique(packed, return_index=True, return_inverse=True)
    out = [rows[first]]
    if return_index:
        out.append(first)
    if return_inverse:
        out.append(inverse.ravel())
    return out[0] if len(out) == 1 else tuple(out)
