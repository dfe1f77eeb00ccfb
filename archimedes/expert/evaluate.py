"""Evaluating a candidate sequence against the rules, one step at a time (paper §IV).

For each step the geometric facts of the new state are computed here, in numpy and by
the modeler, and declared to the engine as relation facts; the rules then fire and
leave Operator, Infeasible and Reorder facts. Evaluation goes on while the sequence
stays feasible.

A sequence is a list of items: part names, and ``weld:<name>`` for each weld. The
orientation is the design-frame direction that points up in the world: ``+z``
(upright), ``-z`` (inverted), or another axis.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from ..constants import tol
from ..errors import InputError
from ..model.assembly import Assembly
from ..relations.analysis import Relations
from ..resources import knowledge
from ..knowledge_base.facts import (AlignedHoles, BelowSupport, BlockedAlong, Column, Contact,
                                    Dimensions, Entry, Fit, Infeasible, Operator, Orientation,
                                    Param, Part, Placed, Reorder, State, Supported, Welded, Fixture,
                                    OnTable,
                                    WeldSeam, WeldVisibility)
from ..modeler.geometry import basis, distance_inside
from ..transforms import cross
from .engine import Firing, build_engine

ORIENTATIONS = {"+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0), "+x": (1.0, 0.0, 0.0),
                "-x": (-1.0, 0.0, 0.0), "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0)}
ORIENTATION_NAMES = {"+z": "upright", "-z": "inverted"}
PARAM_FILES = ("toppling", "welder", "tools", "durations", "planner")


def load_params(config: dict | None = None) -> dict:
    """The domain parameters of ``knowledge_base/``, with ``config`` overriding them."""
    params = {}
    for name in PARAM_FILES:
        params.update(copy.deepcopy(knowledge(name)))   # never touch the cached originals
    for section, values in (config or {}).items():
        if section in ("disabled_rules", "rules"):
            continue
        if not isinstance(values, dict):
            raise InputError(f"'{section}' must be a mapping of parameters", "config")
        params.setdefault(section, {}).update(values)
    return params


@dataclass
class StepResult:
    step: int
    item: str
    operator: dict | None
    infeasible: list[dict]
    reorders: list[dict]
    firings: list[Firing] = field(default_factory=list)

    @property
    def feasible(self) -> bool:
        return not self.infeasible


@dataclass
class Evaluation:
    """The outcome of a candidate: its steps up to the first infeasible one."""

    sequence: list[str]
    orientation: str
    steps: list[StepResult]
    operators: list[dict]
    facts_declared: int = 0

    @property
    def feasible(self) -> bool:
        return len(self.steps) == len(self.sequence) and all(s.feasible for s in self.steps)

    @property
    def failure(self) -> StepResult | None:
        return next((s for s in self.steps if not s.feasible), None)

    def explain(self, facts: bool = False) -> list[str]:
        """The chain of rule firings, in plain words, step by step; with ``facts``, the
        matched facts as they were declared (``Name(key=value, ...)``)."""
        lines = []
        for s in self.steps:
            lines.append(f"step {s.step}: {s.item}")
            for f in s.firings:
                if f.effects:
                    lines.append(f"  {f.rule}: {f.summary}")
                    lines.append(f"    because {'; '.join(f.facts if facts else f.because)}")
            for inf in s.infeasible:
                lines.append(f"  INFEASIBLE ({inf['kind']}): {inf['reason']}")
            for r in s.reorders:
                lines.append(f"  suggests: {r['kind']} {r['target']}".rstrip())
        return lines


class Evaluator:
    """Runs the rules over candidate sequences of one assembly."""

    def __init__(self, assembly: Assembly, relations: Relations, modeler, params: dict | None = None,
                 rule_dirs=(), disabled=(), fixtures=()):
        self.asm, self.rel, self.modeler = assembly, relations, modeler
        self.fixtures = tuple(fixtures)
        self._engine = None
        self.params = params or load_params()
        self.rule_dirs, self.disabled = tuple(rule_dirs), tuple(disabled)
        self.welds = {w.name: w for w in assembly.welds}
        self.signature = {p.name: p.signature for p in assembly.parts.values()}
        self.aligned = self._aligned_holes()
        self._aligned_pins = {p for _, pins in self.aligned.values() for p in pins}

    # --- static relations -------------------------------------------------------------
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

    def with_fixtures(self, fixtures) -> "Evaluator":
        """The same evaluator with ``fixtures`` (from the planner) in the cell."""
        other = Evaluator.__new__(Evaluator)
        other.__dict__.update(self.__dict__)
        other.fixtures = tuple(fixtures)
        return other

    def _pocket(self, part: str) -> float:
        return max((f.pockets.get(part, 0.0) for f in self.fixtures), default=0.0)

    def _cradled(self, part: str) -> bool:
        return any(part in f.holds for f in self.fixtures)

    def _static_facts(self, orientation: str):
        yield Orientation(value=ORIENTATION_NAMES.get(orientation, orientation))
        for f in self.fixtures:
            yield Fixture(name=f.name, kind=f.kind, supports=tuple(sorted(set(f.pockets) | set(f.holds))))
        for section, values in sorted(self.params.items()):
            for key, value in sorted(values.items()):
                if not isinstance(value, dict):
                    yield Param(section=section, key=key, value=value)
        for p in self.asm.parts.values():
            yield Part(name=p.name, category=p.category, material=p.material,
                       signature=self.signature[p.name])
        for a, b, data in sorted(self.rel.contacts.edges(data=True)):
            for kind in data["kinds"]:
                yield Contact(a=a, b=b, kind=kind)
        for w in self.asm.welds:
            yield WeldSeam(weld=w.name, parts=tuple(w.parts),
                           points=tuple(tuple(round(c, 6) for c in pt) for pt in w.points))
            (a, b), pins = self.aligned[w.name]
            yield AlignedHoles(parts=(a, b), pins=pins, weld=w.name)

    # --- evaluation -------------------------------------------------------------------
    def evaluate(self, sequence: list[str], orientation: str = "+z", stop_at_failure: bool = True) -> Evaluation:
        self._check(sequence, orientation)
        up = np.array(ORIENTATIONS[orientation])
        engine = build_engine(self.params, self.rule_dirs, self.disabled)
        engine.reset()
        for f in self._static_facts(orientation):
            engine.declare(f)
        placed: list[str] = []
        welded: set[str] = set()
        steps = []
        table = None
        for step, item in enumerate(sequence):
            first = len(engine.firings)
            since = max(engine.facts.keys(), default=-1) + 1
            facts, table = self._step_facts(step, item, placed, welded, up, orientation, table)
            engine.declare(*facts)
            engine.run()
            result = self._collect(engine, step, item, engine.firings[first:], since)
            # a step's own facts end with it, as in check_step; its conclusions stay
            for f in facts:
                engine.retract(f)
            steps.append(result)
            if not result.feasible:
                if stop_at_failure:
                    break
                continue
            placed.append(item)
            layer = [Placed(item=item, step=step, after=step - 1)]
            if item.startswith("weld:"):
                welded.add(item[5:])
                layer.insert(0, Welded(weld=item[5:]))
            engine.declare(*layer)
            engine.run()           # lets operators of consecutive steps group
        ops = sorted((_plain(f) for f in engine.facts.values() if isinstance(f, Operator)),
                     key=lambda o: o["first_step"])
        for s in steps:
            s.operator = next((o for o in ops if o["first_step"] <= s.step <= o["last_step"]), s.operator)
        declared = max(engine.facts.keys(), default=-1) + 1 if hasattr(engine.facts, "keys") else 0
        return Evaluation(list(sequence), orientation, steps, ops, declared)

    def check_step(self, prefix: list[str], item: str, orientation: str = "+z") -> StepResult:
        """Judge adding ``item`` after ``prefix`` (taken as feasible), reusing one engine.

        The engine keeps the facts of the prefix it last judged, layer by layer (an item's
        Placed and Welded facts and whatever the rules concluded from them): a search
        that extends its prefix by one item declares one layer, and backtracking
        retracts only the layers past the common prefix."""
        up = np.array(ORIENTATIONS[orientation])
        key = (orientation, tuple(f.name for f in self.fixtures))
        if self._engine is None or self._engine.key != key:
            self._engine = _PrefixEngine(key, build_engine(self.params, self.rule_dirs, self.disabled),
                                         self._static_facts(orientation))
        engine = self._engine.set_prefix(prefix)
        welded = {x[5:] for x in prefix if x.startswith("weld:")}
        parts = [x for x in prefix if not x.startswith("weld:")]
        # the support surface: the base of the first part, the one resting on the table
        table = float((self.asm.parts[parts[0]].design_vertices @ up).min()) if parts else None
        step = len(prefix)
        facts, _ = self._step_facts(step, item, list(prefix), welded, up, orientation, table)
        engine.declare(*facts)
        engine.run()
        return self._collect(engine, step, item, list(engine.firings), since=self._engine.marks[-1])

    def _check(self, sequence, orientation):
        if orientation not in ORIENTATIONS:
            raise InputError(f"unknown orientation '{orientation}' (use {', '.join(ORIENTATIONS)})", "orientation")
        items = set(self.asm.names) | {f"weld:{w}" for w in self.welds}
        for item in sequence:
            if item not in items:
                import difflib

                near = difflib.get_close_matches(item, sorted(items), n=1)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                raise InputError(f"unknown item '{item}' in the sequence{hint}", self.asm.name)
        if len(set(sequence)) != len(sequence):
            raise InputError("the sequence names an item twice", self.asm.name)

    def _collect(self, engine, step, item, firings, since: int = 0) -> StepResult:
        """The step's conclusions, among the facts declared from id ``since`` on."""
        infeasible, reorders, op = [], [], None
        for fid in reversed(engine.facts):          # ids ascend: newest first, down to since
            if fid < since:
                break
            f = engine.facts[fid]
            if isinstance(f, Infeasible) and f["step"] == step:
                infeasible.append(_plain(f))
            elif isinstance(f, Reorder) and f["step"] == step:
                reorders.append(_plain(f))
            elif isinstance(f, Operator) and f["first_step"] <= step <= f["last_step"] and op is None:
                op = _plain(f)                          # the newest
        infeasible.sort(key=lambda x: (x["kind"], x["part"]))
        reorders.sort(key=lambda x: (x["kind"], x["target"]))
        return StepResult(step, item, op, infeasible, reorders, list(firings))

    def _step_facts(self, step, item, placed, welded, up, orientation, table):
        """The facts of adding ``item`` to ``placed``, and the support surface's level."""
        placed_parts = [p for p in placed if not p.startswith("weld:")]
        loose = tuple(p for p in placed_parts if p in self._aligned_pins and self._loose(p, welded))
        kind = "weld" if item.startswith("weld:") else "part"
        facts = [State(step=step, placed=tuple(placed), new=item, kind=kind,
                       orientation=ORIENTATION_NAMES.get(orientation, orientation), loose=loose)]
        if kind == "weld":
            facts.append(self._weld_visibility(step, item[5:], placed_parts, up))
            return facts, table
        p = item
        part = self.asm.parts[p]
        v = part.design_vertices
        low = float((v @ up).min())
        if table is None:
            table = low            # the first part rests on the table
        state = set(placed_parts) | {p}
        rel = self.rel
        across = [d for d in rel.directions if abs(np.dot(d, up)) < 1e-9]
        width = float(max(np.ptp(v @ np.array(d)) for d in across)) if across else 0.0
        facts.append(Dimensions(part=p, height=float(np.ptp(v @ up)), diameter=width,
                                mass=float(self.modeler.properties(p).mass)))
        # how it can come in: reverse of a free removal direction
        for d in rel.directions:
            if rel.removable(p, state, d):
                approach = tuple(0.0 - x for x in d)
                facts.append(Entry(step=step, part=p, direction=approach,
                                   from_above=bool(np.dot(approach, up) <= -0.9)))
        up_t = tuple(float(x) for x in up)
        blockers = rel.oracle.blockers(p, up_t, within=state - {p}, first=True)
        for b in blockers:
            facts.append(BlockedAlong(step=step, part=p, by=b, direction=up_t))
        # cylindrical fits with placed parts
        fits: dict[tuple[str, bool], list[str]] = {}
        g = rel.contacts
        for q in placed_parts:
            if not g.has_edge(p, q):
                continue
            for c in g.edges[p, q]["contacts"]:
                if c.kind != "cylindrical":
                    continue
                role = c.role if c.a == p else ("hole" if c.role == "peg" else "peg")
                vertical = bool(abs(np.dot(c.axis, up)) > 0.9)
                fits.setdefault((role, vertical), []).append(q)
        for (role, vertical), others in sorted(fits.items()):
            facts.append(Fit(step=step, part=p, others=tuple(sorted(set(others))), role=role,
                             vertical=vertical))
        # support, sideways hold, and the free column
        on_table = low <= table + tol.contact
        rests_on = self._supports(p, state, up)
        if not rests_on and not on_table and not rel.removable(p, state, tuple(float(-x) for x in up)):
            # held from below by something it does not touch face to face (a shoulder)
            rests_on = ("held",)
        if on_table:
            rests_on = rests_on + ("table",)
            facts.append(OnTable(part=p))
        held = bool(self._held(p, state, up))
        facts.append(Supported(step=step, part=p, on=rests_on, held=held))
        if low < table - tol.contact and table - low > self._pocket(p):
            facts.append(BelowSupport(step=step, part=p, depth=round(table - low, 6)))
        if not held and rests_on:
            facts.append(self._column(step, p, state, up, table))
        return facts, table

    def _held(self, p, state, up) -> bool:
        """Held sideways: by a cradle fixture, in a vertical fit with a placed part, or
        blocked along every candidate direction across the up direction."""
        if self._cradled(p):
            return True
        g = self.rel.contacts
        for q in g.neighbors(p):
            if q in state and any(c.kind == "cylindrical" and abs(np.dot(c.axis, up)) > 0.9
                                  for c in g.edges[p, q]["contacts"]):
                return True
        across = [d for d in self.rel.directions if abs(np.dot(d, up)) < 1e-9]
        return bool(across) and not any(self.rel.removable(p, state, d) for d in across)

    def _supports(self, p, state, up) -> tuple[str, ...]:
        """The placed parts ``p`` rests on: touching it, and in its way downwards."""
        down = tuple(float(-x) for x in up)
        g = self.rel.contacts
        return tuple(sorted(q for q in g.neighbors(p) if q in state and self.rel.oracle.blocked(p, q, down)))

    def _column(self, step, top, state, up, table) -> Column:
        """The free-standing column under ``top``: parts not held sideways, each resting on
        the next, down to its foundation: a held part, the table, or a support much wider
        than the part standing on it (a base plate)."""
        down = tuple(float(-x) for x in up)
        area = {}

        def footprint(q):
            if q not in area:
                area[q] = self.modeler.footprint(q, down)[0]
            return area[q]

        parts, frontier = [top], [top]
        while frontier:
            q = frontier.pop()
            for r in self._supports(q, state, up):
                if r in parts or self._held(r, state, up) or footprint(r) > 1.5 * footprint(q):
                    continue
                parts.append(r)
                frontier.append(r)
        verts = np.concatenate([self.asm.parts[q].design_vertices for q in parts])
        heights = verts @ up
        base_level = float(heights.min())
        bottom = min(parts, key=lambda q: float((self.asm.parts[q].design_vertices @ up).min()))
        area, outline = self.modeler.footprint(bottom, down)
        diameter = float(2 * np.sqrt(max(area, 0.0) / np.pi))
        masses = np.array([self.modeler.properties(q).mass for q in parts])
        coms = np.array([self.modeler.properties(q).center_of_mass for q in parts])
        com = (masses[:, None] * coms).sum(axis=0) / masses.sum()
        margin = _margin(com, np.asarray(outline), up) if len(outline) >= 3 else 0.0
        h_com = float(com @ up) - base_level
        tip = float(np.degrees(np.arctan2(margin, max(h_com, 1e-9))))
        return Column(step=step, top=top, parts=tuple(parts), height=round(float(np.ptp(heights)), 6),
                      diameter=round(diameter, 6), margin=round(margin, 6), tip_angle_deg=round(tip, 4))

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


class _PrefixEngine:
    """An engine holding the static facts and a prefix's facts, one layer an item."""

    def __init__(self, key, engine, static_facts):
        self.key, self.engine = key, engine
        engine.reset()
        for f in static_facts:
            engine.declare(f)
        engine.run()
        self.items: list[str] = []
        self.marks = [self._top()]       # marks[i]: the first fact id past layer i

    def _top(self) -> int:
        return max(self.engine.facts.keys(), default=-1) + 1

    def _retract_from(self, mark: int) -> None:
        for fid in [k for k in self.engine.facts.keys() if k >= mark]:
            self.engine.retract(fid)

    def set_prefix(self, prefix: list[str]):
        """Bring the engine to ``prefix``'s layers, with nothing else declared, and
        return it with its firings cleared."""
        keep = 0
        while keep < min(len(prefix), len(self.items)) and prefix[keep] == self.items[keep]:
            keep += 1
        self._retract_from(self.marks[keep])
        del self.items[keep:], self.marks[keep + 1:]
        engine = self.engine
        for step in range(keep, len(prefix)):
            x = prefix[step]
            layer = [Placed(item=x, step=step, after=step - 1)]
            if x.startswith("weld:"):
                layer.append(Welded(weld=x[5:]))
            engine.declare(*layer)
            engine.run()
            self.items.append(x)
            self.marks.append(self._top())
        engine.firings = []
        return engine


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


def _margin(com, outline, up) -> float:
    """Distance of the centre of mass's projection inside the support outline."""
    u, w = basis(up)
    return distance_inside(np.array([com @ u, com @ w]), np.c_[outline @ u, outline @ w])


def _plain(fact) -> dict:
    """A fact's fields as a dict, defaults filled in."""
    out = {k: f.default for k, f in getattr(type(fact), "__fields__", {}).items()
           if getattr(f, "default", None) is not None}
    out.update({k: v for k, v in fact.as_dict().items() if not str(k).startswith("__")})
    return out
