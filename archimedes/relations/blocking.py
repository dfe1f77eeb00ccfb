"""Directional blocking, exact, with a broad phase that keeps the cost near linear.

``A`` *is blocked by* ``B`` along ``d`` when translating A along d (any distance) makes it
cut into B. Pairs are decided cheapest-first, each step exact:

1. a swept-bounding-box broad phase drops pairs that cannot meet;
2. the parts' silhouettes along ``d`` (manifold3d projections) decide the pairs that do
   not interleave along ``d``: disjoint silhouettes never collide, and a part lying
   wholly ahead of A with an overlapping silhouette always does;
3. the remaining interleaved pairs (a pin in a hole moved sideways) go to the modeler's
   exact translational test.

Pairs of identical parts standing alike (the same part models, turned the same way, in
the same relative pose: a pattern's pins in their holes, a tower's disks) differ by a
translation only, so each step above gives them the same verdict; it is worked out for
one of them. The silhouettes' overlap depends on less: the two part models, the way
each is turned, and where B stands from A across ``d`` (not along it), so the pairs of
a tower, one part over another at every distance along it, share one boolean.
"""

from __future__ import annotations

from functools import lru_cache

import manifold3d as mf
import numpy as np

from ..constants import tol
from ..modeler.geometry import unit
from ..transforms import rotation_between

# silhouettes sharing less than this area (mm^2) merely touch
SILHOUETTE_AREA = 1e-4
SWEEP_PAIRS = 1 << 22      # pairs of the swept-box broad phase tested at once


class BlockingOracle:
    """Answers "is A blocked by B along d" for one assembly, caching every answer."""

    def __init__(self, assembly, modeler):
        self.assembly = assembly
        self.modeler = modeler
        self.names = assembly.names
        self.index = {n: i for i, n in enumerate(self.names)}
        self.exact_tests = 0
        self._cache: dict[tuple[int, int, tuple], bool] = {}
        self._verdicts: dict[tuple, bool | str] = {}    # by _alike: False, True, or "exact"
        self._shadowed: dict[tuple, bool] = {}
        # by _across: [overlapping, wide enough (None: not asked), the overlap]; covered
        self._common: dict[tuple, list] = {}
        self._covered: dict[tuple, bool] = {}
        self._pairs: dict[tuple[str, str], tuple] = {}
        self._candidates: dict[tuple[str, tuple], tuple[str, ...]] = {}
        self._projected: dict[tuple, tuple[str, mf.CrossSection]] = {}

    def _alike(self, a: str, b: str, d: tuple) -> tuple:
        """What a pair's verdicts along ``d`` depend on: the two part models, A's
        orientation (the silhouettes' 2D boxes are taken in a frame fixed to the
        direction, so a pair turned about it differs), B's pose relative to A (to 1e-9)
        and the direction."""
        pair = self._pairs.get((a, b))
        if pair is None:
            pa, pb = self.assembly.parts[a], self.assembly.parts[b]
            pair = self._pairs[(a, b)] = (pa.signature, pb.signature, pa.turn, pa.pose_of(pb))
        return pair + (d,)

    def _across(self, a: str, b: str, d: tuple) -> tuple:
        """What the two silhouettes' overlap along ``d`` depends on: each part's model and
        turn (which set its silhouette's shape, see :meth:`silhouette`), and B's offset
        from A in the plane across ``d`` (to 1e-9). Pairs that differ only by how far
        apart they stand along ``d`` share it."""
        r, _, _ = self._frame(d)
        pa, pb = self.assembly.parts[a], self.assembly.parts[b]
        shift = r @ (pb.world_from_part[:3, 3] - pa.world_from_part[:3, 3])
        return (pa.signature, pa.turn, pb.signature, pb.turn, d, (np.round(shift[:2], 9) + 0.0).tobytes())

    # --- per-direction data -----------------------------------------------------------
    @lru_cache(maxsize=None)
    def _frame(self, d: tuple) -> tuple:
        """Rotation taking ``d`` to +z, each part's extent along d, and its 2D box."""
        r = rotation_between(d, (0.0, 0.0, 1.0))
        ext, box = [], []
        for n in self.names:
            v = self.assembly.parts[n].design_vertices @ r.T
            ext.append((v[:, 2].min(), v[:, 2].max()))
            box.append((v[:, 0].min(), v[:, 1].min(), v[:, 0].max(), v[:, 1].max()))
        return r, np.array(ext), np.array(box)

    @lru_cache(maxsize=None)
    def silhouette(self, name: str, d: tuple) -> mf.CrossSection:
        """The part's projection along ``d`` (in the plane normal to d): projected once
        for identical parts turned alike (a tower's disks), whose projections differ
        by where they stand, and moved there."""
        r, _, _ = self._frame(d)
        part = self.assembly.parts[name]
        first = self._projected.get((part.signature, part.turn, d))
        if first is not None:
            other, shape = first
            shift = r @ (part.world_from_part[:3, 3] - self.assembly.parts[other].world_from_part[:3, 3])
            return shape.translate((float(shift[0]), float(shift[1])))
        m = np.eye(4)[:3]
        m[:, :3] = r
        shape = part.solid.transform([list(map(float, row)) for row in m]).project()
        self._projected[(part.signature, part.turn, d)] = (name, shape)
        return shape

    def candidates(self, a: str, d: tuple) -> tuple[str, ...]:
        """Parts whose boxes meet A's box swept along d, nearest first (broad phase),
        worked out once for each part and direction (the planner asks again at every
        step for the parts it has placed): for every part at once, the first time a
        direction is asked (the relations ask for every part along every direction)."""
        key = (a, d)
        if key not in self._candidates:
            for name, found in zip(self.names, self._swept(d)):
                self._candidates.setdefault((name, d), found)
        return self._candidates[key]

    def _swept(self, d: tuple) -> list[tuple[str, ...]]:
        """Each part's candidates along ``d`` (see :meth:`candidates`), ordered by their
        near ends along it, then by their place in the assembly; as boolean matrices of
        up to :data:`SWEEP_PAIRS` pairs."""
        _, ext, box = self._frame(d)
        eps = tol.contact
        n = len(self.names)
        order = np.lexsort((np.arange(n), ext[:, 0]))          # nearest first, ties by index
        place = np.empty(n, np.int64)
        place[order] = np.arange(n)                            # each part's place in that order
        other, far = box[order], ext[order, 1]
        out = []
        rows = max(1, SWEEP_PAIRS // max(n, 1))
        for first in range(0, n, rows):
            lo, near = box[first:first + rows], ext[first:first + rows, 0]
            hit = ((other[None, :, 0] < lo[:, None, 2] - eps) & (other[None, :, 2] > lo[:, None, 0] + eps)
                   & (other[None, :, 1] < lo[:, None, 3] - eps) & (other[None, :, 3] > lo[:, None, 1] + eps)
                   & (far[None, :] > near[:, None] + eps))
            hit[np.arange(len(lo)), place[first:first + rows]] = False      # not itself
            row, col = np.nonzero(hit)
            cuts = np.searchsorted(row, np.arange(len(lo) + 1))
            out += [tuple(self.names[j] for j in order[col[cuts[k]:cuts[k + 1]]]) for k in range(len(lo))]
        return out

    # --- the predicate ----------------------------------------------------------------
    def blocked(self, a: str, b: str, d) -> bool:
        """Whether A moving along ``d`` collides with B."""
        d = _key(d)
        key = (self.index[a], self.index[b], d)
        if key not in self._cache:
            # A blocked by B along d is B blocked by A along -d: one answer serves both
            answer = self._decide(a, b, d)
            self._cache[key] = answer
            self._cache[(key[1], key[0], tuple(0.0 - x for x in d))] = answer
        return self._cache[key]

    def _decide(self, a: str, b: str, d: tuple) -> bool:
        key = self._alike(a, b, d)
        if key not in self._verdicts:
            self._verdicts[key] = self._judge(a, b, d)
        verdict = self._verdicts[key]
        if verdict != "exact":
            return verdict
        self.exact_tests += 1
        return self.modeler.collides_along(a, b, d)

    def _judge(self, a: str, b: str, d: tuple) -> bool | str:
        """The broad phase's and the silhouettes' verdict, or ``"exact"``: the modeler's
        exact test decides."""
        _, ext, box = self._frame(d)
        i, j = self.index[a], self.index[b]
        eps = tol.contact
        if ext[j, 1] <= ext[i, 0] + eps:
            return False                      # B lies wholly behind A
        if (box[j, 0] >= box[i, 2] - eps or box[j, 2] <= box[i, 0] + eps
                or box[j, 1] >= box[i, 3] - eps or box[j, 3] <= box[i, 1] + eps):
            return False
        key = self._across(a, b, d)
        known = self._common.get(key)
        if known is None:
            common = self.silhouette(a, d) ^ self.silhouette(b, d)
            known = self._common[key] = [common.area() > SILHOUETTE_AREA, None, common]
        if not known[0]:
            return False                      # never on a common line along d
        if ext[j, 0] >= ext[i, 1] - eps:
            if known[1] is None:              # (worked out only for a pair B lies ahead in)
                known[1] = _overlap_width(known[2]) > 2 * eps
            if known[1]:
                return True                   # B wholly ahead, on a common line
        return "exact"

    def shadows(self, a: str, b: str, d) -> bool:
        """Whether B's silhouette along d covers A's entirely."""
        d = _key(d)
        key = self._alike(a, b, d)
        if key not in self._shadowed:
            across = self._across(a, b, d)
            if across not in self._covered:
                rest = self.silhouette(a, d) - self.silhouette(b, d)
                self._covered[across] = rest.area() <= SILHOUETTE_AREA
            self._shadowed[key] = self._covered[across]
        return self._shadowed[key]

    def extent(self, name: str, d) -> tuple[float, float]:
        _, ext, _ = self._frame(_key(d))
        lo, hi = ext[self.index[name]]
        return float(lo), float(hi)

    def blockers(self, a: str, d, within=None, first: bool = False) -> list[str]:
        """Parts (of ``within``, default all) that block A along d; ``first`` stops at one."""
        d = _key(d)
        out = []
        for b in self.candidates(a, d):
            if within is not None and b not in within:
                continue
            if self.blocked(a, b, d):
                out.append(b)
                if first:
                    break
        return out

    def direct_blockers(self, a: str, d, covers=None) -> list[str]:
        """Blockers of A along d, less those implied through a nearer one.

        A farther part C is skipped when a blocker B already found covers A's silhouette
        and C lies wholly beyond B: then B is blocked by C (if A could reach C at all),
        so A -> B -> C keeps the order. ``covers(B)``, if given, says which blockers may
        stand in for the parts beyond them. Every edge returned is a true collision.
        """
        d = _key(d)
        _, ext, _ = self._frame(d)
        found: list[str] = []
        nearest_far = np.inf                   # the nearest far end of a blocker that shadows A
        for c in self.candidates(a, d):       # nearest first: by their near ends along d
            lo_c, hi_c = ext[self.index[c]]
            if lo_c >= nearest_far - tol.contact:
                break                          # this one and every one after lie beyond
            if self.blocked(a, c, d):
                found.append(c)
                if (covers is None or covers(c)) and self.shadows(a, c, d):
                    nearest_far = min(nearest_far, float(hi_c))
        return found


def _overlap_width(common: mf.CrossSection) -> float:
    """A lower bound on the width of a common silhouette (so that a sliver of overlap
    under the contact tolerance is not called a collision)."""
    shrunk = common.offset(-tol.contact, mf.JoinType.Miter)
    return 3 * tol.contact if shrunk.area() > 0 else 0.0


def _key(d) -> tuple:
    """A direction as the unit tuple every cache is keyed by (a tuple is looked up as
    it is given)."""
    return _unit_key(d if type(d) is tuple else tuple(float(x) for x in d))


@lru_cache(maxsize=4096)
def _unit_key(d: tuple) -> tuple:
    return tuple(float(x) for x in np.round(unit(d), 12))
