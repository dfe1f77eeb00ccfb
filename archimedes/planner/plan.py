"""The generic plan: the planner's output and the compiler's input, as frozen types.

A :class:`Plan` is a chain of frozen :class:`Step` s, each one operator with its moving
and base parts, its approach (a unit vector in the design frame), the assembly's
orientation, the tool, its estimated duration, the fixture and weld surfaces it uses and
the rules that chose it; plus the precedence DAG of the steps, the subassembly tree, the
fixtures (with their geometry, when the planner made them) and the cost.

``Plan.to_data()`` is the plain data of ``archimedes/planner/plan.schema.json``
(``archimedes.plan/2``) and ``Plan.from_data()`` reads it back, checked against the
schema; ``Plan.from_file`` and ``Plan.to_file`` do the same with files (YAML or JSON, the
fixtures' STL files beside them). This module imports nothing of the planner's search,
so the compiler and the simulator can take a plan without it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..transforms import direction_name

SCHEMA_ID = "archimedes.plan/2"
NAMES = {"+z": "upright", "-z": "inverted", "+x": "x up", "-x": "-x up", "+y": "y up", "-y": "-y up"}
UPS = {"+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0), "+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
       "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0)}


@lru_cache(maxsize=1)
def schema() -> dict:
    text = (resources.files("archimedes.planner") / "plan.schema.json").read_text(encoding="utf-8")
    return json.loads(text)


def validate(plan: dict, where: str = "plan") -> None:
    """Raise :class:`InputError` naming the first place where ``plan`` breaks the schema."""
    import jsonschema

    other = plan.get("schema") if isinstance(plan, dict) else None
    if isinstance(other, str) and other.startswith("archimedes.plan/") and other != SCHEMA_ID:
        raise InputError(f"a plan of schema {other}, from another version of archimedes (this one reads "
                         f"{SCHEMA_ID}): plan the assembly again", where)
    errors = sorted(jsonschema.Draft202012Validator(schema()).iter_errors(plan), key=lambda e: list(e.path))
    if errors:
        e = errors[0]
        path = "/".join(str(p) for p in e.path) or "(top)"
        raise InputError(f"not a valid {SCHEMA_ID} plan at {path}: {e.message}", where)


def _vec(v) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


def _rotation(rows, where: str, what: str) -> None:
    """Refuse anything but a proper rotation (orthonormal rows, determinant +1)."""
    try:
        key = tuple(tuple(float(x) for x in row) for row in rows)
    except (TypeError, ValueError):
        key = None
    if key is None or not _is_rotation(key):
        try:
            shown = np.asarray(rows, float).tolist()
        except (TypeError, ValueError):
            shown = rows
        raise InputError(f"{what} is not a rotation (orthonormal rows, determinant +1): {shown!r}", where)


@lru_cache(maxsize=1024)
def _is_rotation(rows: tuple) -> bool:
    """Whether ``rows`` (a tuple of tuples of floats) are a proper rotation: judged once
    for each of the few that a plan's steps share (its orientations)."""
    r = np.array(rows, dtype=object)
    if r.shape != (3, 3):
        return False
    r = r.astype(float)
    return bool(np.all(np.isfinite(r)) and np.allclose(r @ r.T, np.eye(3), atol=1e-6) and np.linalg.det(r) >= 0)


@lru_cache(maxsize=1024)
def _is_unit(d: tuple) -> bool:
    """Whether the direction ``d`` (a tuple) is a finite unit vector: judged once for each
    of the few a plan's steps share."""
    v = np.asarray(d, float)
    return bool(np.all(np.isfinite(v)) and np.max(np.abs(v)) <= 1.5 and abs(float(np.linalg.norm(v)) - 1.0) <= 1e-6)


@dataclass(frozen=True)
class Orientation:
    """How the assembly stands: ``up`` is the design axis that points up in the world,
    ``rotation`` the world_from_design rotation (rows)."""

    name: str
    up: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...]

    def to_data(self) -> dict:
        return {"name": self.name, "up": list(self.up), "rotation": [list(r) for r in self.rotation]}

    @classmethod
    def from_data(cls, d: dict) -> "Orientation":
        return cls(d.get("name", ""), _vec(d["up"]), tuple(_vec(r) for r in d["rotation"]))


@dataclass(frozen=True)
class Weld:
    """A weld step's seam: its name and spot points (design frame, mm)."""

    name: str
    surfaces: tuple[tuple[float, float, float], ...]

    def to_data(self) -> dict:
        return {"name": self.name, "surfaces": [list(p) for p in self.surfaces]}

    @classmethod
    def from_data(cls, d: dict | None) -> "Weld | None":
        return None if d is None else cls(d["name"], tuple(_vec(p) for p in d["surfaces"]))


@dataclass(frozen=True)
class Reorient:
    """A turn of the partial assembly before a step: from one orientation (by name) to
    the step's, the turn's rotation in the world, its duration, the fixture it is turned
    onto (None: the bare station) and the rules' reason."""

    start: str
    to: str
    rotation: tuple[tuple[float, float, float], ...]
    duration_s: float
    fixture: str | None
    why: str

    def to_data(self) -> dict:
        return {"from": self.start, "to": self.to, "rotation": [list(r) for r in self.rotation],
                "duration_s": self.duration_s, "fixture": self.fixture, "why": self.why}

    @classmethod
    def from_data(cls, d: dict | None) -> "Reorient | None":
        if d is None:
            return None
        return cls(d["from"], d["to"], tuple(_vec(r) for r in d["rotation"]), float(d["duration_s"]),
                   d["fixture"], d["why"])


@dataclass(frozen=True)
class Step:
    """One operator of the plan. ``moving`` parts come along ``direction`` (design
    frame) onto ``base``; a weld has no moving parts and welds ``base``. ``tool`` is the
    end effector the cost model chose, ``duration_s`` its estimate. A fitted step
    (insert, onsert) has its ``engagement_mm``, how far its parts travel back out before
    they are clear of their fits, and ``clearance_mm``, the smallest radial gap of those;
    a press fit (negative clearance) has its ``force_n``, the estimated force to press
    its parts in (:mod:`archimedes.modeler.press`)."""

    index: int
    operator: str
    moving: tuple[str, ...]
    base: tuple[str, ...]
    direction: tuple[float, float, float] | None
    orientation: Orientation
    fixture: str | None
    weld: Weld | None
    subassembly: str
    tool: str
    duration_s: float
    engagement_mm: float | None = None
    clearance_mm: float | None = None
    force_n: float | None = None
    explanation: tuple[str, ...] = ()
    facts: tuple[str, ...] = ()
    reorient: Reorient | None = None

    @property
    def items(self) -> tuple[str, ...]:
        """The parts the step is about: the moving ones, or a weld's."""
        return self.moving or self.base

    def to_data(self) -> dict:
        return {"index": self.index, "operator": self.operator, "moving": list(self.moving),
                "base": list(self.base), "direction": list(self.direction) if self.direction else None,
                "orientation": self.orientation.to_data(), "fixture": self.fixture,
                "weld": self.weld.to_data() if self.weld else None, "subassembly": self.subassembly,
                "tool": self.tool, "duration_s": self.duration_s,
                "engagement_mm": self.engagement_mm, "clearance_mm": self.clearance_mm,
                "force_n": self.force_n, "explanation": list(self.explanation), "facts": list(self.facts),
                **({"reorient": self.reorient.to_data()} if self.reorient else {})}

    @classmethod
    def from_data(cls, d: dict) -> "Step":
        return cls(d["index"], d["operator"], tuple(d["moving"]), tuple(d["base"]),
                   _vec(d["direction"]) if d["direction"] else None, Orientation.from_data(d["orientation"]),
                   d["fixture"], Weld.from_data(d["weld"]), d["subassembly"], d["tool"], float(d["duration_s"]),
                   d["engagement_mm"], d["clearance_mm"], d.get("force_n"), tuple(d["explanation"]),
                   tuple(d.get("facts", ())), Reorient.from_data(d.get("reorient")))


@dataclass(frozen=True)
class Fixture:
    """A fixture the planner designed: a ``nest`` plate with ``pockets`` (part -> depth
    below the support surface, mm) or a ``cradle`` that ``holds`` parts upright. It lifts
    the assembly's lowest point ``lift_mm`` off the table. ``stl_data`` is its solid as
    an STL file holds it (from the planner, or read from the plan's folder), and
    ``vertices`` and ``faces`` (design frame, mm) that solid, as the simulator meets it."""

    name: str
    kind: str
    up: tuple[float, float, float]
    pockets: tuple[tuple[str, float], ...]
    holds: tuple[str, ...]
    lift_mm: float
    volume_mm3: float
    stl: str | None = None
    floors: tuple[str, ...] = ()
    stl_data: bytes | None = field(default=None, compare=False, repr=False)

    def to_data(self) -> dict:
        return {"name": self.name, "kind": self.kind, "up": list(self.up), "pockets": dict(self.pockets),
                "holds": list(self.holds), "lift_mm": self.lift_mm, "stl": self.stl, "volume_mm3": self.volume_mm3,
                **({"floors": list(self.floors)} if self.floors else {})}

    @classmethod
    def from_data(cls, d: dict, stl_data: bytes | None = None) -> "Fixture":
        return cls(d["name"], d["kind"], _vec(d["up"]), tuple(sorted((k, float(v)) for k, v in d["pockets"].items())),
                   tuple(d["holds"]), float(d["lift_mm"]), float(d.get("volume_mm3", 0.0)), d.get("stl"),
                   tuple(d.get("floors", ())), stl_data)

    @cached_property
    def _mesh(self) -> tuple[np.ndarray, np.ndarray] | None:
        if self.stl_data is None:
            return None
        import io

        import trimesh

        try:
            mesh = trimesh.load_mesh(io.BytesIO(self.stl_data), file_type="stl")   # a triangle soup: merged
        except Exception as exc:                 # trimesh raises many kinds on corrupt files
            raise InputError(f"cannot read the fixture's mesh: {type(exc).__name__}: {exc}", self.stl) from None
        if len(getattr(mesh, "faces", ())) == 0:
            raise InputError("the fixture's mesh holds no triangles", self.stl)
        return np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)

    @property
    def vertices(self) -> np.ndarray | None:
        return None if self._mesh is None else self._mesh[0]

    @property
    def faces(self) -> np.ndarray | None:
        return None if self._mesh is None else self._mesh[1]


@dataclass(frozen=True)
class Plan:
    """The generic plan (see the module docstring)."""

    assembly: str
    source: str
    orientation: Orientation
    steps: tuple[Step, ...]
    precedence: tuple[tuple[int, int], ...]
    subassemblies: dict
    fixtures: tuple[Fixture, ...]
    cost: dict
    search: dict = field(default_factory=dict)
    explanation: tuple[str, ...] = ()
    schema: str = SCHEMA_ID
    units: str = "mm"
    origin: str = field(default="plan", compare=False, repr=False)   # the file it was read from, for messages

    def to_data(self) -> dict:
        return {"schema": self.schema, "assembly": self.assembly, "source": self.source, "units": self.units,
                "orientation": self.orientation.to_data(), "steps": [s.to_data() for s in self.steps],
                "precedence": [list(e) for e in self.precedence], "subassemblies": self.subassemblies,
                "fixtures": [f.to_data() for f in self.fixtures], "cost": self.cost, "search": self.search,
                "explanation": list(self.explanation)}

    @classmethod
    def from_data(cls, data, where: str = "plan", meshes: dict | None = None, built: bool = False) -> "Plan":
        """A plan from its plain data, checked against the schema first; ``meshes`` gives
        fixtures' solids by name, as STL bytes. ``built``: the planner's own data
        (:func:`~archimedes.planner.build.build_plan`), which follows the schema by
        construction, as the tests check on every library model: the schema check, a
        third of a second for 200 parts, is for data from outside."""
        if not isinstance(data, dict):
            raise InputError("a plan is a mapping", where)
        data = json.loads(json.dumps(data))              # plain JSON types, as the schema sees them
        if not built:
            validate(data, where)
        meshes = meshes or {}
        plan = cls(data["assembly"], data.get("source", ""), Orientation.from_data(data["orientation"]),
                   tuple(Step.from_data(s) for s in data["steps"]), tuple(tuple(e) for e in data["precedence"]),
                   data["subassemblies"], tuple(Fixture.from_data(f, meshes.get(f["name"]))
                                                for f in data["fixtures"]),
                   data["cost"], data.get("search", {}), tuple(data.get("explanation", ())))
        plan._check_itself(where)
        object.__setattr__(plan, "_checked", plan._content())     # what passed the schema (or was built)
        return plan

    def _content(self) -> str:
        """The plan's data as JSON text (what a check of it saw)."""
        return json.dumps(self.to_data(), sort_keys=True)

    def _check_itself(self, where: str) -> None:
        """What a plan must be whatever its assembly: steps numbered in order, a
        precedence that is a partial order over them, unit directions and proper
        rotations, finite durations (a hand-edited plan is checked before use)."""
        n = len(self.steps)
        for k, s in enumerate(self.steps):
            at = f"step {k}"
            if s.index != k:
                raise InputError(f"{at} has index {s.index}; the steps are numbered 0, 1, ... in order", where)
            if s.direction is not None and not _is_unit(tuple(float(x) for x in s.direction)):
                raise InputError(f"{at}: the direction {list(s.direction)} is not a unit vector", where)
            _rotation(s.orientation.rotation, where, f"{at}: the orientation's rotation")
            if s.reorient is not None:
                _rotation(s.reorient.rotation, where, f"{at}: the turn's rotation")
                if not (np.isfinite(s.reorient.duration_s) and s.reorient.duration_s >= 0):
                    raise InputError(f"{at}: the turn's duration must be a finite number of seconds", where)
            if not (np.isfinite(s.duration_s) and s.duration_s >= 0):
                raise InputError(f"{at}: the duration must be a finite number of seconds, not {s.duration_s}", where)
            for key in ("engagement_mm", "clearance_mm", "force_n"):
                v = getattr(s, key)
                if v is not None and not (isinstance(v, (int, float)) and abs(v) < 1e6):
                    raise InputError(f"{at}: {key} must be a finite number, not {v!r}", where)
            if s.force_n is not None and not (s.clearance_mm is not None and s.clearance_mm < 0 and s.force_n > 0):
                raise InputError(f"{at}: a press force belongs to a press fit (a negative clearance_mm) and is "
                                 "positive", where)
        _rotation(self.orientation.rotation, where, "the plan's orientation")
        import networkx as nx

        g = nx.DiGraph()
        g.add_nodes_from(range(n))
        for a, b in self.precedence:
            if not (0 <= a < n and 0 <= b < n) or a == b:
                raise InputError(f"precedence [{a}, {b}] names no pair of the plan's {n} steps", where)
            g.add_edge(a, b)
        if not nx.is_directed_acyclic_graph(g):
            raise InputError(f"the precedence has a cycle: {nx.find_cycle(g)}", where)

    def check(self, asm) -> "Plan":
        """The plan against its assembly, before anything uses it: every part moved into
        place by exactly one step (a join moves what its subassembly already holds), a
        step's base and a join's parts already in place, every weld made once. A failure
        names the plan's file."""
        where = self.origin
        if self.assembly != asm.name:
            raise InputError(f"the plan is for assembly '{self.assembly}', not '{asm.name}'", where)
        placed: set[str] = set()
        welded: set[str] = set()
        welds = {w.name for w in asm.welds}
        for s in self.steps:
            at = f"step {s.index} ({s.operator})"
            unknown = [p for p in (*s.moving, *s.base) if p not in asm.parts]
            if unknown:
                raise InputError(f"{at} names '{unknown[0]}', which is no part of '{asm.name}'", where)
            early = [p for p in s.base if p not in placed]
            if early:
                raise InputError(f"{at} builds on '{early[0]}', which no earlier step has put in place", where)
            if s.operator == "weld":
                name = s.weld.name if s.weld else None
                if name not in welds:
                    raise InputError(f"{at} makes weld '{name}', which the assembly does not have", where)
                joins = next(w.parts for w in asm.welds if w.name == name)
                if set(s.base) != set(joins):
                    raise InputError(f"{at} welds {', '.join(s.base) or 'nothing'}; weld '{name}' joins "
                                     f"{', '.join(joins)}", where)
                if name in welded:
                    raise InputError(f"{at} makes weld '{name}' a second time", where)
                welded.add(name)
                continue
            if s.operator == "join":
                missing = [p for p in s.moving if p not in placed]
                if missing:
                    raise InputError(f"{at} joins '{missing[0]}', which no earlier step has put in place", where)
                continue
            if not s.moving:
                raise InputError(f"{at} moves no part", where)
            twice = [p for p in s.moving if p in placed]
            if twice:
                raise InputError(f"{at} places '{twice[0]}' a second time", where)
            placed.update(s.moving)
        never = sorted(set(asm.parts) - placed)
        if never:
            raise InputError(f"no step places {', '.join(repr(p) for p in never[:3])}"
                             + (f" (and {len(never) - 3} more)" if len(never) > 3 else "")
                             + f" of the {len(asm.parts)} parts of '{asm.name}'", where)
        if welds - welded:
            raise InputError(f"no step makes weld '{sorted(welds - welded)[0]}'", where)
        return self

    def text(self, explain: str | None = None) -> str:
        """The plan as a reader wants it: a line a step, the cost and the fixtures;
        ``explain`` adds each step's rules, as ``"words"`` or ``"facts"``."""
        plan = self
        lines = [f"{plan.assembly}: {len(plan.steps)} steps, {plan.orientation.name}"]
        for s in plan.steps:
            d = direction_name(s.direction) if s.direction else ""
            what = ", ".join(s.moving) if s.moving else "+".join(s.base)
            onto = f" into/onto {', '.join(s.base)}" if s.moving and s.base else ""
            extra = f"  [{s.orientation.name}" + (f", fixture {s.fixture}" if s.fixture else "") + "]"
            if s.reorient:
                r = s.reorient
                lines.append(f"      turn          the work from {r.start} to {r.to}"
                             + (f", onto {r.fixture}" if r.fixture else "") + f" ({r.why})")
            lines.append(f"  {s.index:>3} {s.operator:<13} {what}{onto} {d}{extra}")
            if explain:
                lines += [f"        - {e}" for e in (s.facts if explain == "facts" else s.explanation)]
        c = plan.cost
        lines.append(f"cost {c['total']:g}: makespan {c['makespan_s']:g} s for one robot (estimated), "
                     f"{c['tool_changes']} tool changes, "
                     f"{c['inversions']} inversions, {c.get('reorientations', 0)} reorientations, "
                     f"{c['fixtures']} fixtures, {c['regrasps']} regrasps")
        srch = plan.search
        if srch.get("first_feasible_cost") is not None:
            lines.append(f"search: {srch['nodes']} steps tried, {srch['solutions']} complete plans; first "
                         f"feasible cost {srch['first_feasible_cost']:g}, best {srch['best_cost']:g} "
                         f"({srch['improvement']:g} better)")
        for f in plan.fixtures:
            lines.append(f"fixture {f.name} ({f.kind}): pockets {dict(f.pockets) or '-'}, holds {list(f.holds) or '-'}")
        if explain and plan.explanation:
            lines.append("why this order and these fixtures:")
            lines += [f"  - {e}" for e in plan.explanation]
        return "\n".join(lines)

    # --- files ------------------------------------------------------------------------
    @classmethod
    def from_file(cls, path) -> "Plan":
        """A plan file (.yaml or .json) and its fixtures' STL files beside it."""
        from ..yamlio import read_yaml

        path = Path(path)
        if path.suffix.lower() == ".json":
            from ..fileio import read_text_input

            text = read_text_input(path, "plan file")
            try:
                data = json.loads(text)
            except RecursionError:
                raise InputError("the plan is nested too deeply", str(path)) from None
            except json.JSONDecodeError as exc:
                raise InputError(f"not JSON: {exc.msg} at line {exc.lineno}", str(path)) from None
        else:
            data = read_yaml(path)
        plan = replace(cls.from_data(data, str(path)), origin=str(path))
        return plan.with_meshes(_fixture_meshes(plan, path.parent))

    def to_file(self, path) -> "Plan":
        """Write the plan at ``path`` (.yaml or .json) and each fixture's STL beside it,
        which the written plan names; returns the plan as written (the fixtures' solids
        are their STL bytes, so it is the plan :meth:`from_file` reads back)."""
        from ..fileio import atomic_write, dump_data, file_stem

        path = Path(path)
        for f in self.fixtures:                  # refused before anything is written
            if f.stl_data is None and f.stl and not (path.parent / f.stl).is_file():
                raise InputError(f"the plan's fixture {f.name} has no solid to write (a plan made from data "
                                 "alone carries none): read the plan from its folder", str(path))
        fixtures = []
        for f in self.fixtures:
            if f.stl_data is not None:
                atomic_write(path.parent / f"{file_stem(f.name)}.stl", f.stl_data)
                f = replace(f, stl=f"{file_stem(f.name)}.stl")
            fixtures.append(f)
        plan = replace(self, fixtures=tuple(fixtures))
        data = plan.to_data()
        # checked when it was made, unchanged since (the planner's plans: the check of a
        # 1000-part plan takes seconds), it is valid with its fixtures' file names (any
        # string the schema takes)
        if getattr(self, "_checked", None) != self._content():
            validate(data)
        atomic_write(path, dump_data(data, path))
        return plan

    def with_meshes(self, meshes: dict) -> "Plan":
        """The plan with fixture solids from ``meshes`` (name -> STL bytes)."""
        return replace(self, fixtures=tuple(replace(f, stl_data=meshes[f.name]) if f.name in meshes else f
                                            for f in self.fixtures))


def _fixture_meshes(plan: Plan, folder: Path) -> dict:
    """The STL files the plan's fixtures name, in ``folder`` (and never beyond it)."""
    out = {}
    for f in plan.fixtures:
        if not f.stl:
            continue
        path = folder / f.stl
        if Path(f.stl).name != f.stl or not path.is_file():
            raise InputError(f"the plan's fixture {f.name} has no STL file here", str(path))
        out[f.name] = path.read_bytes()
    return out
