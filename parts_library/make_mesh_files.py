"""Regenerate the mesh and drawing files of the file-based library entries.

    python parts_library/make_mesh_files.py

``bracket/``: a base plate (STL), two pegs (OBJ, PLY), two spacer tubes (one 3MF file
each) and a top plate drawn as a 2 3/4-D DXF profile. ``plug_socket/``: a two-body glTF
scene (metres, as glTF requires) of a square plug in its socket.
The shapes are built with archimedes' own CSG module, so the files are exact solids.
"""

from pathlib import Path

import ezdxf
import trimesh

from archimedes.model.csg import build_shape, manifold_to_arrays
from archimedes.model.yamlio import Where

HERE = Path(__file__).resolve().parent


def mesh(spec: dict) -> trimesh.Trimesh:
    v, f = manifold_to_arrays(build_shape(spec, Where("make_mesh_files")))
    return trimesh.Trimesh(v, f, process=False)


def bracket() -> None:
    out = HERE / "bracket"
    holes = [{"diameter": 6.02, "at": [-20, 0]}, {"diameter": 6.02, "at": [20, 0]}]
    mesh({"box": [60, 40, 5], "holes": holes}).export(out / "base_plate.stl")
    peg = mesh({"stepped_cylinder": [[6.0, 20.0]]})
    peg.export(out / "peg.obj")
    peg.export(out / "peg.ply", encoding="ascii")
    mesh({"stepped_cylinder": [[10.0, 10.0]], "holes": [{"diameter": 6.05}]}).export(out / "spacer.3mf")
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 4  # millimetres
    msp = doc.modelspace()
    outline = msp.add_lwpolyline([(-30, -20), (30, -20), (30, 20), (-30, 20)], close=True)
    outline.dxf.thickness = 4.0
    outline.dxf.elevation = 0.0
    for x in (-20, 20):
        c = msp.add_circle((x, 0, 0), 3.01)
        c.dxf.thickness = 4.0
    doc.saveas(out / "top_plate.dxf")


def plug_socket() -> None:
    socket = mesh({"difference": [{"box": [20, 20, 15]}, {"box": [8.04, 8.04, 11], "translate": [0, 0, 5]}]})
    plug = mesh({"box": [8.0, 8.0, 20], "translate": [0, 0, 5]})
    scene = trimesh.Scene()
    for name, m in (("socket", socket), ("plug", plug)):
        m = m.copy()
        m.apply_scale(1e-3)  # glTF is metres
        scene.add_geometry(m, node_name=name, geom_name=name)
    (HERE / "plug_socket" / "plug_socket.glb").write_bytes(scene.export(file_type="glb"))


if __name__ == "__main__":
    bracket()
    plug_socket()
