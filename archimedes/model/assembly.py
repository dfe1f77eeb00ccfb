"""The assembly: parts as graph nodes in their assembled (design) pose.

:class:`Assembly` is the first stage's data type. It is plain and serialisable
(:meth:`Assembly.to_data` / :meth:`Assembly.from_data`); geometry is kept as triangle
arrays in each part's own frame plus ``world_from_part``. The contact edges of
:attr:`Assembly.graph` are filled in by the relations stage.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import networkx as nx
import numpy as np

from ..transforms import apply

SCHEMA = "archimedes.assembly/1"


@dataclass(eq=False)
class Part:
    """One solid part of the assembly.

    Attributes
    ----------
    vertices : (n, 3) float
        Mesh vertices in the part frame, mm.
    faces : (m, 3) int
        Outward-facing triangles.
    world_from_part : (4, 4) float
        Pose of the part frame in the design frame (the assembled pose).
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    world_from_part: np.ndarray
    category: str
    material: str
    source: str
    category_inferred: bool = False
    material_inferred: bool = False
    color: tuple | None = None

    @cached_property
    def signature(self) -> str:
        """A hash of the part-frame mesh: identical parts (the same part model, whatever
        its pose) share it."""
        import hashlib

        v = np.round(np.asarray(self.vertices, float), 6) + 0.0
        return hashlib.sha1(v.tobytes() + np.asarray(self.faces, np.int64).tobytes()).hexdigest()[:12]

    @cached_property
    def turn(self) -> bytes:
        """The part's orientation in the design frame, rounded to 1e-9 (no negative
        zeros): with its signature, what identical parts turned alike share (their
        grasps, silhouettes and resting poses; their place in a search state)."""
        return (np.round(self.world_from_part[:3, :3], 9) + 0.0).tobytes()

    @cached_property
    def part_from_world(self) -> np.ndarray:
        """The inverse of ``world_from_part``, ``(4, 4)``."""
        return np.linalg.inv(self.world_from_part)

    def pose_of(self, other: "Part") -> bytes:
        """``other``'s pose in this part's frame, rounded to 1e-9 (no negative zeros): with
        the two part models, what a question about the pair depends on, so that identical
        pairs in the same relative pose (a pattern's pins in their holes) share answers.
        Kept by ``other``'s pose (the loader's, the blocking oracle's and the modeler's
        pair keys ask for the same pairs)."""
        key = other.world_from_part.tobytes()
        found = self._poses.get(key)
        if found is None:
            found = self._poses[key] = (np.round(self.part_from_world @ other.world_from_part, 9) + 0.0).tobytes()
        return found

    @cached_property
    def _poses(self) -> dict:
        return {}

    @cached_property
    def design_vertices(self) -> np.ndarray:
        """Vertices in the design frame, ``(n, 3)``."""
        return apply(self.world_from_part, self.vertices)

    @cached_property
    def solid(self):
        """The part as a manifold3d solid in the design frame."""
        from .csg import arrays_to_manifold

        return arrays_to_manifold(self.design_vertices, self.faces)

    def take_solid(self, solid) -> None:
        """Let ``solid`` be :attr:`solid`: the manifold3d solid of this part's own
        vertices and triangles, built elsewhere (the loader's repair), for a part posed
        where its file put it (its design-frame vertices are then its own)."""
        if not np.array_equal(self.world_from_part, np.eye(4)):
            raise ValueError(f"part '{self.name}' is posed: its solid is not that of its own vertices")
        self.__dict__["solid"] = solid

    @cached_property
    def face_areas(self) -> tuple[np.ndarray, np.ndarray]:
        """Each triangle's normal scaled by twice its area, and its area, in the design
        frame: ``(m, 3)`` and ``(m,)`` (the grasps ask for every side up)."""
        tris = self.design_vertices[self.faces]
        n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        return n, 0.5 * np.linalg.norm(n, axis=1)

    @cached_property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounds in the design frame, ``(2, 3)``: min and max corners
        (read-only, as the design vertices are computed once)."""
        v = self.design_vertices
        out = np.array([v.min(axis=0), v.max(axis=0)])
        out.flags.writeable = False
        return out

    def to_data(self) -> dict:
        return {
            "name": self.name,
            "category": self.category,
            "category_inferred": self.category_inferred,
            "material": self.material,
            "material_inferred": self.material_inferred,
            "source": self.source,
            "color": list(self.color) if self.color else None,
            "world_from_part": np.round(self.world_from_part, 12).tolist(),
            "vertices": np.round(self.vertices, 9).tolist(),
            "faces": np.asarray(self.faces).tolist(),
        }

    @classmethod
    def from_data(cls, data: dict) -> "Part":
        return cls(
            name=data["name"],
            vertices=np.asarray(data["vertices"], float).reshape(-1, 3),
            faces=np.asarray(data["faces"], np.int64).reshape(-1, 3),
            world_from_part=np.asarray(data["world_from_part"], float).reshape(4, 4),
            category=data["category"],
            material=data["material"],
            source=data.get("source", ""),
            category_inferred=bool(data.get("category_inferred", False)),
            material_inferred=bool(data.get("material_inferred", False)),
            color=tuple(data["color"]) if data.get("color") else None,
        )


@dataclass(frozen=True)
class Subassembly:
    """A group of parts the designer specified (for inspection, or to build separately)."""

    name: str
    parts: tuple[str, ...]

    def to_data(self) -> dict:
        return {"name": self.name, "parts": list(self.parts)}


@dataclass(frozen=True)
class Weld:
    """A weld specification: the parts joined, the spot points and the welder's approach.

    ``points`` are in the design frame; ``approach`` is the unit direction from the weld
    point towards the welder (the beam travels along ``-approach``).
    """

    name: str
    parts: tuple[str, str]
    points: tuple[tuple[float, float, float], ...]
    approach: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def to_data(self) -> dict:
        return {"name": self.name, "parts": list(self.parts),
                "points": [list(p) for p in self.points], "approach": list(self.approach)}


@dataclass(eq=False)
class Assembly:
    """Parts in their assembled pose, with the designer's subassemblies and welds."""

    name: str
    parts: dict[str, Part]
    subassemblies: list[Subassembly] = field(default_factory=list)
    welds: list[Weld] = field(default_factory=list)
    source: str = ""
    input_units: str = "mm"
    description: str = ""
    warnings: list[str] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        return list(self.parts)

    @cached_property
    def graph(self) -> nx.Graph:
        """Parts as nodes; the relations stage adds contacts as edges."""
        g = nx.Graph(name=self.name)
        for p in self.parts.values():
            g.add_node(p.name, category=p.category, material=p.material)
        return g

    @property
    def bounds(self) -> np.ndarray:
        b = np.array([p.bounds for p in self.parts.values()])
        return np.array([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])

    @cached_property
    def _boxes(self) -> tuple[list[str], np.ndarray]:
        names = self.names
        return names, np.array([self.parts[q].bounds for q in names])

    def near(self, p: str, margin: float) -> frozenset:
        """The other parts whose bounds come within ``margin`` (mm) of ``p``'s along every
        axis: a broad phase over all parts at once."""
        names, boxes = self._boxes
        lo, hi = self.parts[p].bounds
        close = np.all(boxes[:, 0] <= hi + margin, axis=1) & np.all(lo <= boxes[:, 1] + margin, axis=1)
        return frozenset(names[i] for i in np.flatnonzero(close)) - {p}

    def fit_mates(self, p: str, limits) -> frozenset:
        """The parts near enough to ``p`` to guide it in a sliding fit (``limits``: the
        :class:`~archimedes.constants.ModelTolerances`)."""
        lo, hi = self.parts[p].bounds
        return self.near(p, limits.fit_reach(float(np.max(hi - lo))))

    def to_data(self) -> dict:
        return {
            "schema": SCHEMA,
            "name": self.name,
            "units": "mm",
            "input_units": self.input_units,
            "description": self.description,
            "source": self.source,
            "parts": [p.to_data() for p in self.parts.values()],
            "subassemblies": [s.to_data() for s in self.subassemblies],
            "welds": [w.to_data() for w in self.welds],
            "warnings": list(self.warnings),
        }

    @classmethod
    def from_data(cls, data: dict) -> "Assembly":
        if data.get("schema") != SCHEMA:
            raise ValueError(f"not an assembly of schema {SCHEMA}: {data.get('schema')!r}")
        parts = [Part.from_data(p) for p in data["parts"]]
        return cls(
            name=data["name"],
            parts={p.name: p for p in parts},
            subassemblies=[Subassembly(s["name"], tuple(s["parts"])) for s in data.get("subassemblies", [])],
            welds=[Weld(w["name"], tuple(w["parts"]), tuple(tuple(map(float, p)) for p in w["points"]),
                        tuple(map(float, w["approach"]))) for w in data.get("welds", [])],
            source=data.get("source", ""),
            input_units=data.get("input_units", "mm"),
            description=data.get("description", ""),
            warnings=list(data.get("warnings", [])),
        )
