"""Parts and assemblies from files: meshes (trimesh), scenes (GLB, 3MF, STEP) and DXF.

Each reader returns meshes in millimetres in the file's own frame, made solids by
:mod:`archimedes.model.repair` (merged, split at T-junctions, filled; each repair is a
warning, and a mesh that stays open is an error that says where).
"""

from __future__ import annotations

from contextvars import ContextVar
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..constants import UNITS_TO_MM
from ..errors import InputError, MissingExtraError
from ..fileio import MB, READ_LIMITS, check_input, read_input

MESH_SUFFIXES = {".stl", ".obj", ".ply", ".glb", ".gltf", ".3mf", ".off"}
SCENE_SUFFIXES = {".glb", ".gltf", ".3mf", ".step", ".stp"}
STEP_SUFFIXES = {".step", ".stp"}
# Units a format implies when the file does not say (glTF is metres by its spec).
DEFAULT_UNITS = {".glb": "m", ".gltf": "m", ".3mf": "mm", ".step": "mm", ".stp": "mm"}


def _trimesh():
    import trimesh  # imported here: only file input needs it

    return trimesh


MAX_TRIANGLES = 5_000_000      # in one file: a mechanical part is rarely past a million
ALLOW_OUTSIDE = ContextVar("allow_outside", default=False)   # --allow-outside: read past the model's folder


def within(path: Path, root: Path, what: str) -> Path:
    """``path`` resolved, refused when it lies outside ``root`` (the model's folder)
    unless ``--allow-outside`` is given: a model names files of its own, not
    ``/etc/passwd``."""
    resolved = Path(path).resolve()
    if not ALLOW_OUTSIDE.get() and not resolved.is_relative_to(Path(root).resolve()):
        raise InputError(f"the {what} lies outside the model's folder {Path(root).resolve()} (pass --allow-outside to read "
                         "files elsewhere)", str(path))
    return resolved


def _resolver(path: Path, root: Path):
    """A resolver of a file's external resources (glTF buffers, OBJ materials) that
    reads only regular files inside the model's folder, each within the size limit."""
    trimesh = _trimesh()

    class FolderResolver(trimesh.resolvers.FilePathResolver):
        def __init__(self, source: str, refused: list):
            super().__init__(source)
            self.refused = refused          # what it refused: trimesh may swallow what a resolver raises

        def namespaced(self, namespace: str):
            return FolderResolver(str(Path(self.parent) / namespace), self.refused)

        def get(self, name: str):
            try:
                target = within(Path(self.parent) / str(name).strip(), root,
                                f"resource '{name}' that {path.name} refers to")
            except InputError as exc:
                self.refused.append(exc)
                raise
            return read_input(target, "mesh", f"resource '{name}'")

    return FolderResolver(str(path), [])


def _zip_inflation(path: Path) -> None:
    """A 3MF is a zip: refuse one whose members inflate past the mesh limit (a 3 MB
    file of 3 GB of XML)."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            inflated = sum(i.file_size for i in z.infolist())
    except (zipfile.BadZipFile, OSError) as exc:
        raise InputError(f"not a 3MF (zip) file: {exc}", str(path)) from None
    limit = READ_LIMITS["mesh"]
    if inflated > limit:
        raise InputError(f"the 3MF inflates to {inflated / MB:.0f} MB; the limit is {limit // MB} MB", str(path))


def _load_any(path: Path, root: Path | None = None):
    trimesh = _trimesh()
    suffix = path.suffix.lower()
    check_input(path, "mesh", "mesh file")
    if suffix == ".3mf":
        _zip_inflation(path)
    if suffix in STEP_SUFFIXES:
        try:
            import cascadio  # noqa: F401
        except ImportError:
            raise MissingExtraError("cascadio", "step", f"{path}: reading STEP") from None
    elif suffix not in MESH_SUFFIXES:
        raise InputError(
            f"unsupported mesh format '{suffix}' (use one of {', '.join(sorted(MESH_SUFFIXES | STEP_SUFFIXES))})",
            str(path))
    resolver = _resolver(path, root if root is not None else path.parent)
    try:
        scene = trimesh.load_scene(str(path), process=False, resolver=resolver)
    except Exception as exc:  # trimesh raises many kinds on corrupt files
        if resolver.refused:
            raise resolver.refused[0] from None
        raise InputError(f"cannot read mesh: {type(exc).__name__}: {exc}".strip(), str(path)) from None
    if resolver.refused:
        raise resolver.refused[0]
    triangles = sum(len(getattr(g, "faces", ())) for g in scene.geometry.values())
    if triangles > MAX_TRIANGLES:
        raise InputError(f"the file holds {triangles:,} triangles; the limit is {MAX_TRIANGLES:,}", str(path))
    return scene


class Solid(NamedTuple):
    """A closed, outward-facing solid read from a file: its vertices and triangles, and
    the manifold3d solid of those very arrays when the repair built it (``None`` when
    the triangles were turned after it), so that the part need not build it again."""

    vertices: np.ndarray
    faces: np.ndarray
    manifold: object | None


def clean_solid(mesh, where: str, warnings: list[str]) -> Solid:
    """``mesh`` as a closed, outward-facing solid (see :mod:`archimedes.model.repair` for
    what is merged, split and filled, and when a mesh is refused)."""
    from ..constants import model_tolerances
    from .repair import solidify

    limits = model_tolerances()
    v, f, solid = solidify(np.asarray(mesh.vertices, float), np.asarray(mesh.faces), where, warnings,
                           limits.merge_fraction, limits.max_fill_fraction)
    volume = solid.volume()          # signed: negative for a solid turned inside out
    if abs(volume) < 1e-12:
        raise InputError("mesh encloses no volume", where)
    if volume < 0:
        f, solid = np.ascontiguousarray(f[:, ::-1]), None
    return Solid(v, f, solid)


def _scale(units: str, where: str) -> float:
    if units not in UNITS_TO_MM:
        raise InputError(f"unknown units '{units}' (use one of {', '.join(sorted(UNITS_TO_MM))})", where)
    return UNITS_TO_MM[units]


def _scene_units(scene, suffix: str) -> str:
    units = getattr(scene, "units", None)
    if units:
        units = str(units).lower()
        aliases = {"millimeters": "mm", "millimeter": "mm", "meters": "m", "meter": "m",
                   "inches": "in", "centimeters": "cm", "centimeter": "cm"}
        units = aliases.get(units, units)
        if units in UNITS_TO_MM:
            return units
    return DEFAULT_UNITS.get(suffix, "mm")


def load_mesh(path: Path, units: str | None, default_units: str, warnings: list[str],
              root: Path | None = None) -> Solid:
    """One solid from a mesh file, in mm in the file's frame. A scene is merged to one body.

    ``units`` overrides the file; otherwise a format that carries units (glTF, 3MF,
    STEP) keeps its own, and a unitless one (STL, OBJ, PLY) is in ``default_units``.
    """
    scene = _load_any(path, root)
    suffix = path.suffix.lower()
    if not scene.geometry:
        raise InputError("file holds no geometry", str(path))
    if not any(len(getattr(g, "faces", ())) for g in scene.geometry.values()):
        raise InputError("file holds no triangles (a point cloud or an empty mesh?)", str(path))
    scale = _scale(units or (_scene_units(scene, suffix) if suffix in SCENE_SUFFIXES else default_units),
                   str(path))
    mesh = scene.to_mesh()                            # every body, placed by the scene graph
    mesh.apply_scale(scale)
    return clean_solid(mesh, str(path), warnings)


def load_scene(path: Path, units: str | None, warnings: list[str], root: Path | None = None) -> list[tuple[str, Solid]]:
    """Every body of a multi-body scene file as ``(name, solid)`` in mm, in the scene frame.

    Bodies are named after their scene nodes (glTF/3MF) or products (STEP); repeated
    names get ``_2``, ``_3`` suffixes.
    """
    loaded = _load_any(path, root)
    suffix = path.suffix.lower()
    scale = _scale(units or _scene_units(loaded, suffix), str(path))
    bodies, used = [], set()
    for node in sorted(loaded.graph.nodes_geometry):
        transform, geom_name = loaded.graph[node]
        geom = loaded.geometry[geom_name]
        if not hasattr(geom, "faces") or len(geom.faces) == 0:
            continue
        mesh = geom.copy()
        mesh.apply_transform(transform)
        mesh.apply_scale(scale)
        name = "".join(ch if ch.isprintable() and ch != " " else "_" for ch in str(node).strip())[:100] or "body"
        if name in used:                 # "a b" and "a_b" both spell a_b; a_b_2 may be taken too
            k = 2
            while f"{name}_{k}" in used:
                k += 1
            name = f"{name}_{k}"
        used.add(name)
        bodies.append((name, clean_solid(mesh, f"{path} body '{name}'", warnings)))
    if not bodies:
        raise InputError("scene holds no solid bodies", str(path))
    return bodies


DXF_UNITS = {1: "in", 4: "mm", 5: "cm", 6: "m", 13: "um"}


def load_dxf(path: Path, units: str | None, layer: str | None, warnings: list[str]):
    """A 2 3/4-D part from a DXF drawing, in mm.

    Closed LWPOLYLINE, POLYLINE and CIRCLE entities are profiles; each is extruded from
    its ``elevation`` by its ``thickness`` (a negative thickness extrudes downwards).
    Profiles that share an extrusion span combine even-odd, so a circle inside an outline
    is a hole. The spans are then united. Units come from ``$INSUNITS`` unless given.
    """
    import ezdxf
    import manifold3d as mf

    from .csg import manifold_to_arrays

    check_input(path, "mesh", "DXF file")
    try:
        doc = ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError) as exc:
        raise InputError(f"cannot read DXF: {exc}", str(path)) from None
    if units is None:
        code = doc.header.get("$INSUNITS", 0)
        if code in DXF_UNITS:
            units = DXF_UNITS[code]
        elif code in (0, None):
            units = "mm"
            warnings.append(f"{path}: the drawing names no units ($INSUNITS 0): read as mm")
        else:
            raise InputError(f"the drawing's units are $INSUNITS {code}, which archimedes does not read "
                             f"(it reads {', '.join(f'{k} ({v})' for k, v in DXF_UNITS.items())}); "
                             "give the file's 'units:' in the assembly", str(path))
    scale = _scale(units, str(path))
    spans: dict[tuple[float, float], list[np.ndarray]] = {}
    for e in doc.modelspace():
        if layer is not None and e.dxf.layer != layer:
            continue
        kind = e.dxftype()
        thickness = float(e.dxf.get("thickness", 0.0) or 0.0)
        if kind == "CIRCLE":
            c, r = e.dxf.center, float(e.dxf.radius)
            n = 64
            ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
            pts = np.c_[c.x + r * np.cos(ang), c.y + r * np.sin(ang)]
            z0 = float(c.z)
        elif kind == "LWPOLYLINE":
            if not e.closed:
                continue
            pts = np.array([(p[0], p[1]) for p in e.get_points("xy")], float)
            z0 = float(e.dxf.get("elevation", 0.0) or 0.0)
        elif kind == "POLYLINE":
            if not e.is_closed:
                continue
            verts = [v.dxf.location for v in e.vertices]
            pts = np.array([(v.x, v.y) for v in verts], float)
            z0 = float(verts[0].z) if verts else 0.0
        else:
            continue
        if thickness == 0.0 or len(pts) < 3:
            continue
        lo, hi = sorted((z0, z0 + thickness))
        spans.setdefault((lo, hi), []).append(pts)
    if not spans:
        raise InputError("DXF holds no closed profile with a thickness (2 3/4-D part)"
                         + (f" on layer '{layer}'" if layer else ""), str(path))
    solids = []
    for (lo, hi), contours in sorted(spans.items()):
        section = mf.CrossSection.even_odd([c * scale for c in contours])
        if section.area() <= 0:
            continue
        solids.append(mf.Manifold.extrude(section, (hi - lo) * scale).translate((0, 0, lo * scale)))
    if not solids:
        raise InputError("DXF profiles enclose no area", str(path))
    solid = mf.Manifold.batch_boolean(solids, mf.OpType.Add)
    v, f = manifold_to_arrays(solid)
    return _trimesh().Trimesh(v, f, process=False)
