"""Reading an assembly: a YAML file, a directory holding ``assembly.yaml``, a scene file,
or the name of a bundled ``parts_library`` entry.

The YAML format (README, "Input format") in brief::

    assembly: pattern_wheel          # name
    units: mm                        # mm, cm, m, in, um
    description: ...
    scene: bodies.glb                # optional: parts from a multi-body scene file
    parts:
      - name: base_disk
        category: disk               # optional: inferred from the geometry
        material: brass              # optional: the category's default
        shape: {stepped_cylinder: [[30, 1.2]], holes: [...]}   # or mesh: / dxf:
        pose: {translate: [0, 0, 0], rotate: [0, 0, 0]}         # or {matrix: 4x4}
    subassemblies:
      - {name: disk_pair, parts: [base_disk, top_disk]}
    welds:
      - {name: w1, parts: [base_disk, top_disk], points: [[x, y, z]], approach: [0, 0, 1]}
"""

from __future__ import annotations

import difflib
import json
from pathlib import Path

import numpy as np

from ..constants import model_tolerances, UNITS_TO_MM, tol
from ..errors import InputError
from ..resources import data_dir, knowledge
from ..transforms import pose
from .assembly import Assembly, Part, Subassembly, Weld
from .categories import default_material, infer_category, known_categories, shape_summary
from ..boxes import common_volume, overlapping_pairs
from ..yamlio import Where, check_keys, number, read_yaml, vector

TOP_KEYS = {"assembly", "units", "description", "scene", "parts", "subassemblies", "welds"}
PART_KEYS = {"name", "category", "material", "shape", "mesh", "dxf", "pose", "color"}
POSE_KEYS = {"translate", "rotate", "matrix"}
WELD_KEYS = {"name", "parts", "points", "approach"}
SUB_KEYS = {"name", "parts"}


def resolve(path_or_name: str | Path) -> Path:
    """The file an ASSEMBLY argument names: a file, a directory with ``assembly.yaml``,
    or a bundled library entry such as ``pattern_wheel``."""
    p = Path(path_or_name)
    if p.is_dir():
        p = p / "assembly.yaml"
        if not p.is_file():
            raise InputError("directory has no assembly.yaml", str(path_or_name))
        return p
    if p.is_file():
        return p
    lib = data_dir("parts_library")
    entry = lib / str(path_or_name) / "assembly.yaml"
    if p.parent == Path(".") and entry.is_file():
        return entry
    names = library_names()
    near = difflib.get_close_matches(str(path_or_name), names, n=1)
    hint = f" (did you mean the library entry '{near[0]}'?)" if near else ""
    raise InputError(f"no such file, directory or library entry{hint}", str(path_or_name))


def library_names() -> list[str]:
    """Names of the bundled ``parts_library`` entries."""
    lib = data_dir("parts_library")
    return sorted(d.name for d in lib.iterdir() if (d / "assembly.yaml").is_file())


def load_assembly(path_or_name: str | Path, check_interference: bool = True) -> Assembly:
    """Read and validate an assembly; every problem raises :class:`InputError`."""
    from .meshes import SCENE_SUFFIXES

    path = resolve(path_or_name)
    if path.suffix.lower() in SCENE_SUFFIXES:
        asm = _from_scene_file(path)
    else:
        asm = _from_yaml(path)
    _validate(asm, check_interference)
    return asm


# --- YAML -----------------------------------------------------------------------------

def _from_yaml(path: Path) -> Assembly:
    return _from_spec(read_yaml(path), path)


def assembly_from_spec(spec: dict, name: str = "generated", check_interference: bool = True) -> Assembly:
    """An assembly from spec data in the YAML format (for generated assemblies); mesh and
    DXF paths are relative to the working directory."""
    asm = _from_spec(spec, Path(name) / "assembly.yaml")
    asm.source = name
    _validate(asm, check_interference)
    return asm


def _from_spec(data, path: Path) -> Assembly:
    from .meshes import load_scene

    where = Where(path)
    if data is None:
        raise where.error("the file is empty; an assembly needs 'units' and 'parts'")
    check_keys(data, TOP_KEYS, where.at(data))
    if "units" not in data:
        raise where.at(data).error("missing 'units' (one of: " + ", ".join(sorted(UNITS_TO_MM)) + ")")
    units = data["units"]
    if not isinstance(units, str) or units not in UNITS_TO_MM:
        raise where.at(data, "units").error(
            f"unknown units {units!r} (use one of: {', '.join(sorted(UNITS_TO_MM))})")
    scale = UNITS_TO_MM[units]
    name = _checked_name(data.get("assembly") or path.resolve().parent.name, where.at(data), "assembly")
    warnings: list[str] = []
    parts: dict[str, Part] = {}

    specs = data.get("parts") or []
    shapes: dict = {}        # the meshes of the shapes built so far, by their spec
    if not isinstance(specs, list):
        raise where.at(data, "parts").error("'parts' must be a list")
    if len(specs) > MAX_PARTS:
        raise where.at(data, "parts").error(f"an assembly has at most {MAX_PARTS:,} parts, got {len(specs):,}")
    overrides = {}
    if "scene" in data:
        from .meshes import within

        try:
            scene_path = within(path.parent / str(data["scene"]), path.parent, "scene file")
            bodies = load_scene(scene_path, None, warnings, root=path.parent)
        except InputError as exc:
            raise where.at(data, "scene").error(f"{exc.where}: {exc.message}") from None
        for body, mesh in bodies:
            parts[body] = _part_from_mesh(body, mesh, np.eye(4), f"scene:{data['scene']}")
        overrides = {}
        for s in specs:
            if isinstance(s, dict) and not any(k in s for k in ("shape", "mesh", "dxf")):
                if not isinstance(s.get("name"), str):
                    raise where.at(s, "name").error("a part of the scene is named by a string, got "
                                                    f"{s.get('name')!r}")
                overrides[s["name"]] = s

    for spec in specs:
        w = where.at(spec, context="")
        if not isinstance(spec, dict):
            raise w.error(f"each part must be a mapping, got {spec!r}")
        check_keys(spec, PART_KEYS, w)
        pname = spec.get("name")
        if not isinstance(pname, str) or not pname.strip():
            raise w.error("a part needs a 'name'")
        _checked_name(pname, w, "part")
        w = where.at(spec, context=f"part '{pname}'")
        if pname in overrides and overrides[pname] is spec:
            if pname not in parts:
                near = difflib.get_close_matches(pname, list(parts), n=1)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                raise w.error(f"names no body of the scene and has no shape, mesh or dxf{hint}")
            _apply_labels(parts[pname], spec, w)
            continue
        if pname in parts:
            raise w.error("duplicate part name")
        parts[pname] = _part_from_spec(pname, spec, w, path.parent, scale, warnings, shapes)
        _apply_labels(parts[pname], spec, w)

    if not parts:
        raise where.at(data).error("the assembly has no parts")
    subs = [_subassembly(s, where, parts) for s in _list(data, "subassemblies", where)]
    welds = [_weld(s, where, parts, scale) for s in _list(data, "welds", where)]
    return Assembly(name=name, parts=parts, subassemblies=subs, welds=welds, source=str(path),
                    input_units=units, description=str(data.get("description") or ""),
                    warnings=warnings)


NAME_LIMIT = 100     # characters in a name of an assembly, part, weld or subassembly
MAX_PARTS = 10_000   # parts in one assembly (the bench plans 1000 in about 40 s)


def _checked_name(value, where: Where, what: str) -> str:
    """A name as robot programs and file names will carry it: text of 1 to 100
    printable characters (any script; no control, format or line-break characters).
    Programs spell it as an identifier of their own (``archimedes.compiler.names``)."""
    if not isinstance(value, (str, int)) or isinstance(value, bool):
        raise where.error(f"a {what} name must be text, got {value!r}")
    name = str(value)
    if not name.strip() or len(name) > NAME_LIMIT:
        raise where.error(f"a {what} name must have 1 to {NAME_LIMIT} characters, got {len(name)}")
    bad = next((ch for ch in name if not ch.isprintable()), None)
    if bad is not None:
        raise where.error(f"{what} name {name!r} has the unprintable character U+{ord(bad):04X}")
    return name


def _list(data, key, where):
    value = data.get(key) or []
    if not isinstance(value, list):
        raise where.at(data, key).error(f"'{key}' must be a list")
    return value


def _part_from_spec(name: str, spec, w: Where, base: Path, scale: float, warnings, shapes: dict) -> Part:
    """One part; a shape spelt as one built before (a stack's identical blocks) is not
    built again: ``shapes`` keeps each built shape's mesh by its spec."""
    from .csg import build_shape, manifold_to_arrays
    from .meshes import load_dxf, load_mesh, within

    kinds = [k for k in ("shape", "mesh", "dxf") if k in spec]
    if len(kinds) != 1:
        raise w.error(f"a part needs exactly one of 'shape', 'mesh' or 'dxf' (got {kinds or 'none'})")
    kind = kinds[0]
    world_from_part = _pose(spec.get("pose"), w.at(spec, "pose"), scale)
    if kind == "shape":
        try:
            key = json.dumps([spec["shape"], scale], sort_keys=True)
        except (TypeError, ValueError):            # keys of several types, values JSON lacks
            key = None
        arrays = shapes.get(key) if key is not None else None
        if arrays is None:
            solid = build_shape(spec["shape"], w.at(spec, "shape"))
            if scale != 1.0:
                solid = solid.scale((scale, scale, scale))
            arrays = manifold_to_arrays(solid)
            if key is not None:
                shapes[key] = arrays
        v, f = arrays
        return Part(name, v.copy(), f.copy(), world_from_part, "", "", "csg")
    ref = spec[kind]
    if isinstance(ref, str):
        ref = {"file": ref}
    allowed = {"file", "units"} | ({"layer"} if kind == "dxf" else set())
    check_keys(ref, allowed, w.at(spec, kind), {"file"})
    file_units = ref.get("units")
    if file_units is not None and file_units not in UNITS_TO_MM:
        raise w.at(spec, kind).error(f"unknown units {file_units!r} for {ref['file']}")
    try:
        fpath = within(base / str(ref["file"]), base, f"{kind} file")
        if kind == "mesh":
            mesh = load_mesh(fpath, file_units, _units_of(scale), warnings, root=base)
        else:
            mesh = load_dxf(fpath, file_units, ref.get("layer"), warnings)
    except InputError as exc:
        raise w.at(spec, kind).error(f"{exc.where}: {exc.message}") from None
    return _part_from_mesh(name, mesh, world_from_part, f"{kind}:{ref['file']}")


def _units_of(scale: float) -> str:
    return next(u for u, s in UNITS_TO_MM.items() if s == scale)


def _part_from_mesh(name, mesh, world_from_part, source) -> Part:
    part = Part(name, np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64),
                world_from_part, "", "", source)
    solid = getattr(mesh, "manifold", None)         # the repair's (a file's solid)
    if solid is not None and np.array_equal(world_from_part, np.eye(4)):
        part.take_solid(solid)
    return part


def _pose(spec, w: Where, scale: float) -> np.ndarray:
    if spec is None:
        return np.eye(4)
    check_keys(spec, POSE_KEYS, w)
    if "matrix" in spec:
        if set(spec) != {"matrix"}:
            raise w.error("a pose gives either 'matrix' or 'translate'/'rotate', not both")
        m = np.asarray(spec["matrix"], dtype=object)
        if m.shape != (4, 4):
            raise w.error("pose matrix must be 4 rows of 4 numbers")
        m = np.array([[number(x, w, "pose matrix entry") for x in row] for row in spec["matrix"]])
        r = m[:3, :3]
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0 or \
                not np.allclose(m[3], [0, 0, 0, 1]):
            raise w.error("pose matrix is not a rigid transform (rotation and translation only)")
        m[:3, 3] *= scale
        return m
    t = np.array(vector(spec.get("translate", [0, 0, 0]), w, "translate")) * scale
    return pose(t, vector(spec.get("rotate", [0, 0, 0]), w, "rotate"))


def _apply_labels(part: Part, spec, w: Where) -> None:
    cats = known_categories()
    mats = knowledge("materials")["materials"]
    if "category" in spec:
        cat = spec["category"]
        if not isinstance(cat, str) or cat not in cats:
            near = difflib.get_close_matches(str(cat), list(cats), n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else \
                " (add it to knowledge_base/categories.yaml)"
            raise w.at(spec, "category").error(f"unknown category '{cat}'{hint}")
        part.category, part.category_inferred = cat, False
    if "material" in spec:
        mat = spec["material"]
        if not isinstance(mat, str) or mat not in mats:
            near = difflib.get_close_matches(str(mat), list(mats), n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else \
                " (add it to knowledge_base/materials.yaml)"
            raise w.at(spec, "material").error(f"unknown material '{mat}'{hint}")
        part.material, part.material_inferred = mat, False
    if "color" in spec:
        c = vector(spec["color"], w.at(spec, "color"), "color (r, g, b from 0 to 1)")
        part.color = tuple(c)


def _names(value, where: Where, parts, what: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not value:
        raise where.error(f"{what} must list part names")
    for n in value:
        if not isinstance(n, str):
            raise where.error(f"{what} must list part names, got {n!r}")
        if n not in parts:
            near = difflib.get_close_matches(str(n), list(parts), n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            raise where.error(f"names unknown part '{n}'{hint}")
    if len(set(value)) != len(value):
        raise where.error(f"{what} names a part twice")
    return tuple(value)


def _subassembly(spec, where: Where, parts) -> Subassembly:
    w = where.at(spec)
    check_keys(spec, SUB_KEYS, w, {"name", "parts"})
    name = _checked_name(spec["name"], w, "subassembly")
    w = where.at(spec, "parts", context=f"subassembly '{name}'")
    return Subassembly(name, _names(spec["parts"], w, parts, "parts"))


def _weld(spec, where: Where, parts, scale: float) -> Weld:
    w = where.at(spec)
    check_keys(spec, WELD_KEYS, w, {"name", "parts", "points"})
    name = _checked_name(spec["name"], w, "weld")
    w = where.at(spec, context=f"weld '{name}'")
    names = _names(spec["parts"], w.at(spec, "parts"), parts, "parts")
    if len(names) != 2:
        raise w.at(spec, "parts").error("a weld joins exactly two parts")
    pts = spec["points"]
    if not isinstance(pts, list) or not pts:
        raise w.at(spec, "points").error("points must be a list of [x, y, z]")
    points = tuple(tuple(float(c) * scale for c in vector(p, w.at(spec, "points"), "weld point"))
                   for p in pts)
    approach = np.array(vector(spec.get("approach", [0, 0, 1]), w.at(spec, "approach"), "approach"))
    if np.linalg.norm(approach) < 1e-9:
        raise w.at(spec, "approach").error("approach must not be zero")
    approach /= np.linalg.norm(approach)
    return Weld(name, names, points, tuple(float(a) for a in approach))


# --- scene files ----------------------------------------------------------------------

def _from_scene_file(path: Path) -> Assembly:
    from .meshes import load_scene

    warnings: list[str] = []
    bodies = load_scene(path, None, warnings)
    parts = {name: _part_from_mesh(name, mesh, np.eye(4), f"scene:{path.name}") for name, mesh in bodies}
    if len(parts) < 1:
        raise InputError("scene holds no bodies", str(path))
    return Assembly(name=path.stem, parts=parts, source=str(path), warnings=warnings,
                    input_units="from file")


# --- validation -----------------------------------------------------------------------

def _validate(asm: Assembly, check_interference: bool) -> None:
    """Fill inferred labels, check each solid, and reject interpenetrating parts."""
    for part in asm.parts.values():
        where = f"{asm.source}: part '{part.name}'"
        try:
            solid = part.solid
        except ValueError as exc:
            raise InputError(str(exc), where) from None
        volume = solid.volume()
        if volume <= 0:
            raise InputError("part has no volume", where)
        if not part.category:
            summary = shape_summary(part.vertices, part.faces, volume,
                                    part.vertices.mean(axis=0))
            part.category, part.category_inferred = infer_category(summary), True
        if not part.material:
            part.material, part.material_inferred = default_material(part.category), True
    if check_interference:
        for a, b, vol, depth, tessellation in interpenetrations(asm):
            deep = f"{depth:.3g} mm deep" if np.isfinite(depth) else f"more than {model_tolerances().overlap_depth:g} mm deep"
            if tessellation:
                asm.warnings.append(
                    f"parts '{a}' and '{b}' overlap by {vol:.3g} mm^3, {deep}: "
                    "tessellation of their mating faces or a press fit (the plan says which), taken as contact")
                continue
            raise InputError(
                f"parts '{a}' and '{b}' interpenetrate in the assembled pose: {vol:.4g} mm^3 "
                f"in common, {deep} (up to {model_tolerances().overlap_depth:g} mm deep, or "
                f"{model_tolerances().overlap_fraction:g} of the smaller part, is taken as "
                "tessellation or a press fit: knowledge_base/tolerances.yaml)", asm.source)


def interpenetrations(asm: Assembly) -> list[tuple[str, str, float, float, bool]]:
    """Pairs of parts with a common volume, as ``(a, b, volume mm^3, depth mm,
    tessellation)``: ``depth`` is :func:`~archimedes.modeler.geometry.overlap_depth`
    (``inf`` past the overlap tolerance of ``knowledge_base/tolerances.yaml``), and
    ``tessellation`` says it is within that tolerance or a tiny fraction of the smaller
    part. They depend only on the geometry: kept in the user's cache
    (:mod:`archimedes.store`), so that a re-plan does not intersect the parts again."""
    from .. import store

    def key():
        return [store.code_digest("model/loader.py", "model/csg.py", "modeler/geometry.py", "constants.py",
                                  "boxes.py"), knowledge("tolerances"), store.geometry_digest(asm)]

    return store.kept("interference", key, lambda: _interpenetrations(asm), lambda found: [list(x) for x in found],
                      lambda kept: [(str(a), str(b), float(v), float(d), bool(t)) for a, b, v, d, t in kept])


def _interpenetrations(asm: Assembly) -> list[tuple[str, str, float, float, bool]]:
    from ..modeler.geometry import overlap_depth

    limits = model_tolerances()
    names = asm.names
    boxes = np.array([asm.parts[n].bounds for n in names])
    found, seen = [], {}
    for i, j in overlapping_pairs(boxes):
        a, b = asm.parts[names[i]], asm.parts[names[j]]
        # identical parts in the same relative pose have the same common volume
        key = (a.signature, b.signature, a.pose_of(b))
        if key not in seen:
            # (boxes that share less than the interference tolerance hold no larger overlap)
            vol = (a.solid ^ b.solid).volume() if common_volume(a.bounds, b.bounds) > 0.5 * tol.interference else 0.0
            depth = (overlap_depth(a.design_vertices, a.faces, b.design_vertices, b.faces, limits.overlap_depth)
                     if vol > tol.interference else 0.0)
            smaller = min(a.solid.volume(), b.solid.volume())
            seen[key] = (vol, depth, depth <= limits.overlap_depth or vol <= limits.overlap_fraction * smaller)
        vol, depth, tessellation = seen[key]
        if vol > tol.interference:
            found.append((a.name, b.name, float(vol), float(depth), bool(tessellation)))
    return found
