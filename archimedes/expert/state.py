"""The state geometry of a candidate sequence, as facts: what the rules see of each
partial assembly. The relations (contacts, blocking, free distances) and the modeler's
answers are turned here into the typed facts of ``knowledge_base/facts.py``: a step's
state, entry directions, fits, support, free columns, depth below the support surface and
weld visibility, and the assembly's static facts (parts, welds, aligned holes,
parameters). Only relation facts reach the rule engine; no geometry does.
"""

from __future__ import annotations

import numpy as np

from ..constants import model_tolerances, tol
from ..knowledge_base.facts import (AlignedHoles, BelowSupport, Column, Entry, Fit, Orientation, Param, Part, SidePush,
                                    State, Supported, WeldSeam, WeldVisibility)
from ..model.assembly import Assembly
from ..modeler.geometry import basis, distance_within, inward_edges
from ..relations.analysis import Relations
from ..transforms import cross

ORIENTATIONS = {"+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0), "+x": (1.0, 0.0, 0.0),
                "-x": (-1.0, 0.0, 0.0), "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0)}
ORIENTATION_NAMES = {"+z": "upright", "-z": "inverted"}


class StateFacts:
    """The facts of one assembly's candidate states, under the planner's fixtures."""

    def __init__(self, assembly: Assembly, relations: Relations, modeler, params: dict, fixtures=(),
                 approach_cone_deg: float = 0.0):
        self.asm, self.rel, self.modeler, self.params = assembly, relations, modeler, params
        # the workcell's robot moves parts within this of straight down (0.01 deg: rounding)
        self.from_above = float(np.cos(np.radians(approach_cone_deg + 0.01)))
        self.fixtures = tuple(fixtures)
        self.limits = model_tolerances()
        self._fits: dict[tuple, object] = {}       # (part, other, way out) -> its fit or None
        self._known: dict[tuple, list] = {}        # a step's facts but its State, by what they depend on
        self._near_parts: dict[str, frozenset] = {}
        self._lows: dict[tuple, float] = {}        # (part, up's bytes) -> its lowest level
        self._feet: dict[tuple, tuple] = {}        # (part, up's bytes) -> its foot (:meth:`_foot`)
        self.welds = {w.name: w for w in assembly.welds}
        self.signature = {p.name: p.signature for p in assembly.parts.values()}
        self.aligned = self._aligned_holes()
        self._aligned_pins = {p for _, pins in self.aligned.values() for p in pins}
        self.weld_items = frozenset(f"weld:{w}" for w in self.welds)

    def _aligned_holes(self) -> dict[str, tuple[tuple[str, str], tuple[str, ...]]]:
        """For each weld, the pins that pass through holes of both welded parts."""
        out = {}
        g = self.rel.contacts
        for w in self.asm.welds:
            a, b = w.parts
            pins = []
            for p in self.asm.names:
                if p in (a, b) or not (g.has_edge(p, a) and g.has_edge(p, b)):
                    continue
                fa = [c for c in g.edges[p, a]["contacts"] if c.kind == "cylindrical"]
                fb = [c for c in g.edges[p, b]["contacts"] if c.kind == "cylindrical"]
                if any(abs(np.dot(x.axis, y.axis)) > 0.999 and
                       np.linalg.norm(cross(np.subtract(x.point, y.point), x.axis)) < tol.fit_clearance
                       for x in fa for y in fb):
                    pins.append(p)
            out[w.name] = ((a, b), tuple(pins))
        return out

    def with_fixtures(self, fixtures) -> "StateFacts":
        """The same evaluator with ``fixtures`` (from the planner) in the cell."""
        other = StateFacts.__new__(StateFacts)
        other.__dict__.update(self.__dict__)
        other.fixtures = tuple(fixtures)
        other._known = {}
        return other

    def _here(self, up) -> list:
        """The fixtures of the orientation with ``up`` up (each stands under the work
        only while it is turned that way)."""
        return [f for f in self.fixtures if np.allclose(f.up, up)]

    def _pocket(self, part: str, up) -> float:
        return max((f.pockets.get(part, 0.0) for f in self._here(up)), default=0.0)

    def _on_floor(self, part: str, up) -> bool:
        """``part`` stands on the floor of a fixture's pocket (it would fall through)."""
        return any(part in f.floors for f in self._here(up))

    def _cradled(self, part: str, up) -> bool:
        return any(part in f.holds for f in self._here(up))

    def low(self, part: str, up) -> float:
        """How high ``part``'s lowest point is along ``up`` (design frame); kept (the
        support surface is the base's, asked for at every step)."""
        key = (part, np.asarray(up, float).tobytes())
        found = self._lows.get(key)
        if found is None:
            found = self._lows[key] = float((self.asm.parts[part].design_vertices @ up).min())
        return found

    def table(self, placed, up) -> float | None:
        """The support surface of the partial assembly ``placed`` with ``up`` up: the
        underside of its first part, the base that rests on the table (None: nothing
        placed yet)."""
        base = next((x for x in placed if not x.startswith("weld:")), None)
        return None if base is None else self.low(base, up)

    def static(self, orientation: str):
        """The facts that hold in every state: orientation, parameters, parts, welds."""
        yield Orientation(value=ORIENTATION_NAMES.get(orientation, orientation))
        for section, values in sorted(self.params.items()):
            for key, value in sorted(values.items()):
                if not isinstance(value, dict):
                    yield Param(section=section, key=key, value=value)
        for p in self.asm.parts.values():
            yield Part(name=p.name, category=p.category, material=p.material,
                       signature=self.signature[p.name])
        for w in self.asm.welds:
            yield WeldSeam(weld=w.name, parts=tuple(w.parts),
                           points=tuple(tuple(round(c, 6) for c in pt) for pt in w.points))
            (a, b), pins = self.aligned[w.name]
            yield AlignedHoles(parts=(a, b), pins=pins, weld=w.name)

    # --- one state ------------------------------------------------------------------
    def step(self, step, item, placed, welded, up, orientation, table):
        """The facts of adding ``item`` to ``placed``, and the support surface's level.

        Apart from the State (which names the order), they depend only on the item, the
        set of parts placed, which way is up and the support surface: the search meets
        the same set again in other orders (a third of the wheel's steps, half of a
        200-part stack's), and they are worked out once."""
        placed_parts = list(placed) if self.weld_items.isdisjoint(placed) else \
            [p for p in placed if p not in self.weld_items]
        loose = tuple(p for p in placed_parts if p in self._aligned_pins and self._loose(p, welded)) \
            if self._aligned_pins else ()
        kind = "weld" if item.startswith("weld:") else "part"
        facts = [State(step=step, placed=tuple(placed), new=item, kind=kind,
                       orientation=ORIENTATION_NAMES.get(orientation, orientation), loose=loose)]
        key = (item, frozenset(placed_parts), tuple(float(x) for x in up), table)
        if key not in self._known:
            if kind == "weld":
                found = [self._weld_visibility(step, item[5:], placed_parts, up)]
            else:
                found, table = self._part_facts(step, item, placed_parts, up, table)
            self._known[key] = [(type(f), {k: v for k, v in f.as_dict().items() if k != "step"}) for f in found], table
        known, table = self._known[key]
        return facts + [cls(step=step, **fields) for cls, fields in known], table

    def _part_facts(self, step, p, placed_parts, up, table):
        """The facts of part ``p`` coming into the parts ``placed_parts``: how it can come
        in, its fits, a push from the side, its support (:meth:`step`)."""
        facts = []
        part = self.asm.parts[p]
        v = part.design_vertices
        low = float((v @ up).min())
        if table is None:
            table = low            # the first part rests on the table
        state = set(placed_parts) | {p}
        rel = self.rel
        # how it can come in: reverse of a free removal direction
        ways_out = [d for d in rel.directions if rel.removable(p, state, d)]
        # the robot can do an approach within its cone of straight down; of those, the
        # steepest are offered (an arm that could come in from the side still sets a
        # part down from above when it can)
        steep = [float(np.dot(d, up)) for d in ways_out]
        best = max((v for v in steep if v >= self.from_above), default=None)
        for d, v in zip(ways_out, steep):
            approach = tuple(0.0 - x for x in d)
            facts.append(Entry(step=step, part=p, direction=approach,
                               from_above=best is not None and v >= best - 1e-9))
        # fits with placed parts: guided by them along a way out (any profile); "vertical"
        # when along a way the robot can insert (within 25 deg of straight down, or its cone)
        fits: dict[tuple[str, bool], list[str]] = {}
        along = min(0.9, self.from_above)
        for d in ways_out:
            for c in self.fits(p, placed_parts, d):
                fits.setdefault((c.role, bool(np.dot(d, up) >= along)), []).append(c.b)
        for (role, vertical), others in sorted(fits.items()):
            facts.append(Fit(step=step, part=p, others=tuple(sorted(set(others))), role=role,
                             vertical=vertical))
        # a fit the robot can make only from the side: its guarded move pushes the work
        # sideways, which its friction on the table does not bear
        for d in ways_out:
            side = self.from_above <= float(np.dot(d, up)) < 0.9
            mates = [c.b for c in self.fits(p, placed_parts, d)] if side else []
            if mates:
                # what the push moves: a mate that stands on the table itself (one of
                # several blocks), else the work's base part
                base = next((q for q in mates if self.low(q, up) <= table + self.limits.gap), placed_parts[0])
                facts.append(SidePush(step=step, part=p, base=base, direction=tuple(0.0 - x for x in d),
                                      held=self._cradled(base, up) or self._pocket(base, up) > 0.0))
                break
        facts += self.support(step, p, state, up, table)
        return facts, table

    def support(self, step, p, state, up, table) -> list:
        """What holds part ``p`` in the partial assembly ``state`` with ``up`` up, the
        support surface at ``table``: what it rests on and whether it is held sideways,
        how far it reaches below the table, and the free-standing column it tops."""
        rel = self.rel
        low = self.low(p, up)
        on_table = low <= table + self.limits.gap or self._on_floor(p, up)
        rests_on = self._supports(p, state, up)
        down = tuple(float(-x) for x in up)
        if not rests_on and not on_table and not rel.removable(p, state, down):
            # held from below by parts it does not touch face to face (a shoulder, or a
            # seat across a small gap): those parts, by name; not one it would fall onto
            # from further away (a gear on its side in turned work, above the cover)
            rests_on = tuple(sorted(b for b in rel.oracle.blockers(p, down, within=state - {p})
                                    if self._within(p, b, down, self.limits.fit_lateral)))
        if on_table:
            rests_on = rests_on + ("table",)
        held = bool(self._held(p, state, up))
        facts = [Supported(step=step, part=p, on=rests_on, held=held)]
        if low < table - self.limits.gap and table - low > self._pocket(p, up):
            facts.append(BelowSupport(step=step, part=p, depth=round(table - low, 6)))
        if not held and rests_on:
            facts.append(self._column(step, p, state, up, table))
        return facts

    def turn(self, step, placed, up, orientation) -> list:
        """The facts of the partial assembly ``placed`` turned to ``up`` up: a State of
        kind ``turn`` and each part's support, on the support surface where the first
        part (the base) now rests. The rules judge its toppling and support again."""
        parts = [p for p in placed if not p.startswith("weld:")]
        table = self.table(parts, up)
        facts = [State(step=step, placed=tuple(placed), new="", kind="turn",
                       orientation=ORIENTATION_NAMES.get(orientation, orientation))]
        state = set(parts)
        for p in parts:
            facts += self.support(step, p, state, up, table)
        return facts

    def _held(self, p, state, up) -> bool:
        """Held sideways: by a cradle fixture, in a fit with a placed part (a vertical fit
        holds it upright; a level one, a cover on two shaft ends or a gear on a level
        shaft, hangs it on its pins, and it cannot topple either), or blocked along every
        candidate direction across the up direction."""
        if self._cradled(p, up):
            return True
        # the fits with the other parts of the state (the parts near p are never p)
        if self.fits(p, state, tuple(float(x) for x in up)):
            return True
        across = [d for d in self.rel.directions if abs(np.dot(d, up)) < 1e-9]
        if any(self.fits(p, state, tuple(float(x) for x in d)) for d in across):
            return True
        return bool(across) and not any(self.rel.removable(p, state, d) for d in across)

    def fits(self, p: str, others, way_out) -> list:
        """The sliding fits of ``p`` in (or around) the parts ``others`` that are near it,
        when it leaves along ``way_out`` (the modeler's :meth:`fit` query). A part that
        ``q`` blocks along ``way_out`` (the relations' exact answer) does not leave it
        that way, so it slides in no fit with it (the fit's height fields, which cost
        more, would say so too)."""
        out = []
        for q in sorted(self._near(p).intersection(others)):
            key = (p, q, tuple(way_out))
            if key not in self._fits:
                blocked = self.rel.oracle.blocked(p, q, way_out)
                self._fits[key] = None if blocked else self.modeler.fit(p, q, way_out)
            if self._fits[key] is not None:
                out.append(self._fits[key])
        return out

    def _near(self, p: str) -> frozenset:
        """The parts near enough to guide ``p`` in a fit (the fits' broad phase)."""
        if p not in self._near_parts:
            self._near_parts[p] = self.asm.fit_mates(p, self.limits)
        return self._near_parts[p]

    def _supports(self, p, state, up) -> tuple[str, ...]:
        """The placed parts ``p`` rests on: touching it, and in its way downwards within
        ``limits.fit_lateral`` (a bearing against a wall, 2 mm over the floor, rests on
        nothing: it falls those 2 mm)."""
        down = tuple(float(-x) for x in up)
        g = self.rel.contacts
        return tuple(sorted(q for q in g.neighbors(p) if q in state and self.rel.oracle.blocked(p, q, down)
                            and self._within(p, q, down, self.limits.fit_lateral)))

    def _within(self, p, q, d, limit) -> bool:
        """Whether ``p`` moving along ``d`` meets ``q`` within ``limit`` mm (the modeler's
        ``free_within`` when it has one, else its free distance)."""
        within = getattr(self.modeler, "free_within", None)
        return within(p, q, d, limit) if within else self.modeler.free_distance(p, q, d) <= limit

    def _column(self, step, top, state, up, table) -> Column:
        """The free-standing column under ``top``: parts not held sideways, each resting on
        the next, down to its foundation: a held part, the table, or a support much wider
        than the part standing on it (a base plate)."""
        parts, frontier = [top], [top]
        while frontier:
            q = frontier.pop()
            for r in self._supports(q, state, up):
                if r in parts or self._held(r, state, up) or self._foot(r, up)[0] > 1.5 * self._foot(q, up)[0]:
                    continue
                parts.append(r)
                frontier.append(r)
        verts = np.concatenate([self.asm.parts[q].design_vertices for q in parts])
        heights = verts @ up
        base_level = float(heights.min())
        bottom = min(parts, key=lambda q: float((self.asm.parts[q].design_vertices @ up).min()))
        area, diameter, edges = self._foot(bottom, up)
        masses = np.array([self.modeler.properties(q).mass for q in parts])
        coms = np.array([self.modeler.properties(q).center_of_mass for q in parts])
        com = (masses[:, None] * coms).sum(axis=0) / masses.sum()
        if edges is not None:       # inside the foot's outline, across up
            u, w, corners = edges
            margin = distance_within(np.array([com @ u, com @ w]), corners)
        else:
            margin = 0.0
        h_com = float(com @ up) - base_level
        tip = float(np.degrees(np.arctan2(margin, max(h_com, 1e-9))))
        return Column(step=step, top=top, parts=tuple(parts), height=round(float(np.ptp(heights)), 6),
                      diameter=round(diameter, 6), margin=round(margin, 6), tip_angle_deg=round(tip, 4),
                      on_table=bool(base_level <= table + self.limits.gap))

    def _foot(self, part: str, up) -> tuple:
        """``(area, diameter, edges)`` of the part's footprint facing down, with ``up``
        up (the modeler's): ``edges`` the outline's in the plane across ``up``, ``(u, w,``
        :func:`~archimedes.modeler.geometry.inward_edges` ``)``, or None when the outline
        has fewer than three corners. Worked out once a part and direction: the column
        of every state a part tops stands on it."""
        key = (part, np.asarray(up, float).tobytes())
        found = self._feet.get(key)
        if found is None:
            area, outline = self.modeler.footprint(part, tuple(float(-x) for x in up))
            edges = None
            if len(outline) >= 3:
                outline = np.asarray(outline)
                u, w = basis(up)
                edges = (u, w, inward_edges(np.c_[outline @ u, outline @ w]))
            found = self._feet[key] = (area, float(2 * np.sqrt(max(area, 0.0) / np.pi)), edges)
        return found

    def _loose(self, p, welded) -> bool:
        """A pin through the aligned holes of a weld not yet made."""
        return any(p in pins and w not in welded for w, (_, pins) in self.aligned.items()) and \
            self.asm.parts[p].category == "pin"

    def _weld_visibility(self, step, weld, placed_parts, up) -> WeldVisibility:
        w = self.welds[weld]
        cfg = self.params["welder"]
        half = np.radians(cfg["cone_half_angle_deg"])
        max_tilt = np.radians(cfg["max_tilt_deg"])
        dirs = _cone(np.array(w.approach), half, int(cfg["cone_rays"]))
        dirs = [d for d in dirs if np.dot(d, up) >= np.cos(max_tilt)]     # the arm holds it
        if not dirs:
            return WeldVisibility(step=step, weld=weld, visible=False, blockers=("orientation",))
        occluders = sorted(placed_parts)
        seen = np.array(self.modeler.visibility(w.points, dirs, occluders))
        visible = bool(seen.any(axis=1).all())
        blockers = ()
        if not visible:
            central = dirs[0]
            blockers = tuple(o for o in occluders
                             if not all(v[0] for v in self.modeler.visibility(w.points, [central], [o])))
        return WeldVisibility(step=step, weld=weld, visible=visible, blockers=blockers)


def _cone(axis: np.ndarray, half: float, n: int) -> list[np.ndarray]:
    """The axis, then two rings of ``n`` directions at half and full cone angle."""
    axis = axis / np.linalg.norm(axis)
    u, w = basis(axis)
    out = [axis]
    for ang in (half / 2, half):
        for k in range(n):
            t = 2 * np.pi * k / n
            out.append(np.cos(ang) * axis + np.sin(ang) * (np.cos(t) * u + np.sin(t) * w))
    return out

