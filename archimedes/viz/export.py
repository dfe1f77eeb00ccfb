"""Writers for pictures and viewers of a set of bodies, chosen by file extension.

``.png``: a labelled headless render; ``.glb``: a glTF binary scene (metres, as glTF
requires), one node per part; ``.html``: a self-contained WebGL viewer.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fileio import atomic_write
from ..modeler.geometry import face_normals, triangles
from ..resources import template
from .render import Body, labelled_png

FORMATS = (".png", ".glb", ".html")


def glb_bytes(bodies: list[Body]) -> bytes:
    import trimesh

    scene = trimesh.Scene()
    for b in bodies:
        mesh = trimesh.Trimesh(b.vertices * 1e-3, b.faces, process=False)
        rgba = (np.array([*b.color, 1.0]) * 255).astype(np.uint8)
        material = trimesh.visual.material.PBRMaterial(
            name=b.name, baseColorFactor=rgba, metallicFactor=0.6, roughnessFactor=0.4)
        mesh.visual = trimesh.visual.TextureVisuals(material=material)
        scene.add_geometry(mesh, node_name=b.name, geom_name=b.name)
    return scene.export(file_type="glb")


def html_text(bodies: list[Body], title: str, subtitle: str, info: dict[str, str] | None = None) -> str:
    info = info or {}
    parts = []
    all_v = np.concatenate([b.vertices for b in bodies])
    lo, hi = all_v.min(axis=0), all_v.max(axis=0)
    for b in bodies:
        tris = triangles(b.vertices, b.faces)
        normals = np.repeat(face_normals(tris), 3, axis=0)
        parts.append({
            "name": b.name,
            "info": info.get(b.name, ""),
            "color": [round(c, 4) for c in b.color],
            "positions": np.round(tris.reshape(-1), 4).tolist(),
            "normals": np.round(normals.reshape(-1), 4).tolist(),
        })
    scene = {"center": ((lo + hi) / 2).round(4).tolist(),
             "radius": float(np.linalg.norm(hi - lo) / 2), "parts": parts}
    payload = json.dumps(scene, separators=(",", ":")).replace("</", "<\\/")
    return (template("viewer.html").replace("{{TITLE}}", html.escape(title))
            .replace("{{SUBTITLE}}", html.escape(subtitle)).replace("{{SCENE_JSON}}", payload))


def write_view(bodies: list[Body], out: str | Path, title: str, subtitle: str = "",
               info: dict[str, str] | None = None, elevation_deg: float = 28.0) -> Path:
    """Write ``bodies`` to ``out`` as PNG, GLB or HTML according to its extension."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix == ".png":
        data = labelled_png(bodies, title, subtitle, elevation_deg=elevation_deg)
    elif suffix == ".glb":
        data = glb_bytes(bodies)
    elif suffix == ".html":
        data = html_text(bodies, title, subtitle, info)
    else:
        raise InputError(f"unknown output format '{suffix or '(none)'}' (use {', '.join(FORMATS)})", str(out))
    return atomic_write(out, data)
