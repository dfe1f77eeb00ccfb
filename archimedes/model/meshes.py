"""Parts and assemblies from files: meshes (trimesh), scenes (GLB, 3MF, STEP) and DXF.

Each reader returns meshes in millimetres in the file's own frame, made solids by
:mod:`archimedes.model.repair` (merged, split at T-junctions, filled; each repair is a
warning, and a mesh that stays open is an error that says where).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..constants import UNITS_TO_MM
from ..errors import InputError, MissingExtraError

MESH_SUFFIXES = {".stl", ".obj", ".ply", ".glb", ".gltf", ".3mf", ".off"}
SCENE_SUFFIXES = {".glb", ".gltf", ".3mf", ".step", ".stp"}
STEP_SUFFIXES = {".step", ".stp"}
# Units a format implies when the file does not say (glTF is metres by its spec).
DEFAULT_UNITS = {".glb": "m", ".gltf": "m", ".3mf": "mm", ".step": "mm", ".stp": "mm"}


def _trimesh():
    import trimesh  # imported here: only file input needs it

    return trimesh


def _load_any(path: Path):
    trimesh = _trimesh()
    suffix = path.suffix.lower()
    if not path.is_file():
        raise InputError("mesh file not found", str(path))
    if suffix in STEP_SUFFIXES:
        try:
            import cascadio  # noqa: F401
        except ImportError:
            raise MissingExtraError("cascadio", "step", f"{path}: reading STEP") from None
    elif suffix not in MESH_SUFFIXES:
        raise InputError(
            f"unsupported mesh format '{suffix}' (use one of {', '.join(sorted(MESH_SUFFIXES | STEP_SUFFIXES))})",
            str(path))
    try:
        return trimesh.load_scene(str(path), process=False)
    except Exception as exc:  # trimesh raises many kinds on corrupt files
        raise InputError(f"cannot read mesh: {type(exc).__name__}: {exc}".strip(), str(path)) from None


def clean_solid(mesh, where: str, warnings: list[str]):
    """``mesh`` as a closed, outward-facing solid (see :mod:`archimedes.model.repair` for
    what is merged, split and filled, and when a mesh is refused)."""
    from ..constants import model_tolerances
    from .repair import solidify

    trimesh = _trimesh()
    limits = model_tolerances()
    v, f = solidify(np.asarray(mesh.vertices, float), np.asarray(mesh.faces), where, warnings,
                    limits.merge_fraction, limits.max_fill_fraction)
    mesh = trimesh.Trimesh(vertices=v, faces=f, process=False)
    if mesh.volume < 0:
        mesh.invert()
    if abs(mesh.volume) < 1e-12:
        raise InputError("mesh encloses no volume", where)
    return mesh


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


def load_mesh(path: Path, units: str | None, default_units: str, warnings: list[str]):
    """One solid from a mesh file, in mm in the file's frame. A scene is merged to one body.

    ``units`` overrides the file; otherwise a format that carries units (glTF, 3MF,
    STEP) keeps its own, and a unitless one (STL, OBJ, PLY) is in ``default_units``.
    """
    scene = _load_any(path)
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


def load_scene(path: Path, units: str | None, warnings: list[str]) -> list[tuple[str, object]]:
    """Every body of a multi-body scene file as ``(name, mesh)`` in mm, in the scene frame.

    Bodies are named after their scene nodes (glTF/3MF) or products (STEP); repeated
    names get ``_2``, ``_3`` suffixes.
    """
    loaded = _load_any(path)
    suffix = path.suffix.lower()
    scale = _scale(units or _scene_units(loaded, suffix), str(path))
    bodies, seen = [], {}
    for node in sorted(loaded.graph.nodes_geometry):
        transform, geom_name = loaded.graph[node]
        geom = loaded.geometry[geom_name]
        if not hasattr(geom, "faces") or len(geom.faces) == 0:
            continue
        mesh = geom.copy()
        mesh.apply_transform(transform)
        mesh.apply_scale(scale)
        name = "".join(ch if ch.isprintable() and ch != " " else "_" for ch in str(node).strip())[:100] or "body"
        seen[name] = seen.get(name, 0) + 1
        if seen[name] > 1:
            name = f"{name}_{seen[name]}"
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

    if not path.is_file():
        raise InputError("DXF file not found", str(path))
    try:
        doc = ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError) as exc:
        raise InputError(f"cannot read DXF: {exc}", str(path)) from None
    if units is None:
        units = DXF_UNITS.get(doc.header.get("$INSUNITS", 4), "mm")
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
