"""Assembly input: the library, every input format, and each bad input of issue 2."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from archimedes.model import Assembly, library_names, load_assembly
from archimedes.model.categories import infer_category, shape_summary
from archimedes.modeler.manifold_modeler import mass_properties

LIBRARY = ["automate_00014", "automate_00077", "automate_00255", "automate_00437", "bracket", "chain_links",
           "factory_rect", "factory_round", "gearbox", "pattern_wheel", "plug_socket", "shaft_housing", "tall_stack", "two_handed"]


def test_library_lists_every_bundled_entry():
    assert library_names() == LIBRARY


def test_pattern_wheel_is_the_papers_thirteen_parts():
    asm = load_assembly("pattern_wheel")
    assert len(asm.parts) == 13
    cats = [p.category for p in asm.parts.values()]
    assert cats.count("disk") == 2 and cats.count("pin") == 4 and cats.count("cog") >= 4
    assert asm.subassemblies[0].parts == ("base_disk", "top_disk")
    assert asm.welds[0].parts == ("base_disk", "top_disk")
    base_bottom = asm.parts["base_disk"].bounds[0, 2]
    assert min(asm.parts[f"pin_{i}"].bounds[0, 2] for i in range(1, 5)) < base_bottom


def test_every_input_format_loads_in_millimetres():
    asm = load_assembly("bracket")
    sources = {p.name: p.source for p in asm.parts.values()}
    assert sources["base_plate"].endswith(".stl") and sources["peg_left"].endswith(".obj")
    assert sources["peg_right"].endswith(".ply") and sources["spacer_left"].endswith(".3mf")
    assert sources["top_plate"].startswith("dxf:")
    top = asm.parts["top_plate"]
    # the DXF outline 60 x 40 with two 6.02 holes, 4 thick, placed at z = 15
    assert np.allclose(top.bounds, [[-30, -20, 15], [30, 20, 19]], atol=1e-6)
    vol, _ = mass_properties(top.design_vertices, top.faces)
    assert vol == pytest.approx(60 * 40 * 4 - 2 * math.pi * 3.01 ** 2 * 4, rel=2e-3)


def test_a_glb_scene_is_an_assembly_in_millimetres(tmp_path):
    lib = load_assembly("plug_socket")
    assert sorted(lib.parts) == ["plug", "socket"]
    assert lib.parts["socket"].category == "housing"          # label from the YAML
    raw = load_assembly(lib.source.replace("assembly.yaml", "plug_socket.glb"))
    assert raw.parts["plug"].category_inferred
    assert np.allclose(raw.parts["plug"].bounds, [[-4, -4, 5], [4, 4, 25]], atol=1e-5)


def test_step_files_load_through_cascadio(tmp_path, write):
    pytest.importorskip("cascadio")
    from step_writer import box_step

    (tmp_path / "block.step").write_text(box_step((0, 0, 0), (10, 20, 5)))
    scene = load_assembly(tmp_path / "block.step")          # a STEP file is an assembly
    (part,) = scene.parts.values()
    assert np.allclose(part.bounds, [[0, 0, 0], [10, 20, 5]], atol=1e-5)   # metres -> mm
    asm = load_assembly(write("a.yaml", """
        units: mm
        parts:
          - {name: block, mesh: block.step, pose: {translate: [0, 0, 1]}}
    """))
    assert asm.parts["block"].solid.volume() == pytest.approx(1000.0, rel=1e-5)


def test_step_without_the_extra_says_what_to_install(tmp_path, run_cli, monkeypatch):
    import sys

    from step_writer import box_step

    (tmp_path / "block.step").write_text(box_step((0, 0, 0), (1, 1, 1)))
    monkeypatch.setitem(sys.modules, "cascadio", None)        # as if not installed
    code, _, err = run_cli("check", tmp_path / "block.step")
    assert code == 2 and "pip install 'archimedes[step]'" in err


def test_inch_units_are_converted(write):
    asm = load_assembly(write("a.yaml", """
        units: in
        parts:
          - {name: bar, shape: {box: [1, 1, 2]}, pose: {translate: [1, 0, 0]}}
    """))
    assert np.allclose(asm.parts["bar"].bounds, [[12.7, -12.7, 0], [38.1, 12.7, 50.8]])


def test_categories_are_inferred_from_geometry():
    from archimedes.model.csg import build_shape, manifold_to_arrays
    from archimedes.yamlio import Where

    def cat(spec):
        v, f = manifold_to_arrays(build_shape(spec, Where("t")))
        vol, c = mass_properties(v, f)
        return infer_category(shape_summary(v, f, vol, c))

    assert cat({"stepped_cylinder": [[2, 10]]}) == "pin"
    assert cat({"stepped_cylinder": [[20, 80]]}) == "shaft"
    assert cat({"stepped_cylinder": [[30, 2]], "holes": [{"diameter": 3}]}) == "disk"
    assert cat({"stepped_cylinder": [[10, 1]], "holes": [{"diameter": 5}]}) == "washer"
    assert cat({"stepped_cylinder": [[8, 8]], "holes": [{"diameter": 6}]}) == "spacer"
    assert cat({"box": [10, 10, 30]}) == "block"          # a square bar is not round
    assert cat({"box": [60, 40, 3]}) == "plate"
    assert cat({"difference": [{"box": [40, 40, 40]}, {"box": [36, 36, 40], "translate": [0, 0, 2]}]}) == "housing"


def test_assembly_data_round_trips():
    asm = load_assembly("pattern_wheel")
    data = json.loads(json.dumps(asm.to_data()))
    back = Assembly.from_data(data)
    assert back.names == asm.names
    assert np.allclose(back.parts["pin_1"].design_vertices, asm.parts["pin_1"].design_vertices)
    assert back.welds == asm.welds and back.subassemblies == asm.subassemblies


# --- bad input: one clear line, exit status 2, no traceback -----------------------------

def _fails(run_cli, path, *needles):
    code, out, err = run_cli("check", path)
    assert code == 2, (out, err)
    assert "Traceback" not in err and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, err
    return err


def test_yaml_syntax_error_names_its_line(write, run_cli):
    p = write("bad.yaml", "units: mm\nparts:\n  - name: a\n    shape: {box: [1, 1, 1]\n")
    _fails(run_cli, p, "bad.yaml:", "YAML syntax error")


def test_yaml_reads_as_the_pure_python_safe_loader_does():
    """The loader takes its events from libyaml: every YAML file of the project (and of
    the shared models) gives the same data, with the same line of each key, as PyYAML's
    safe loader in Python with the same mapping constructor."""
    import yaml

    from archimedes import yamlio

    class Pure(yaml.SafeLoader):
        pass

    Pure.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, yamlio._construct_mapping)

    def with_lines(x):
        if isinstance(x, yamlio.Node):
            return x.line, dict(x.key_lines), {k: with_lines(v) for k, v in x.items()}
        return [with_lines(v) for v in x] if isinstance(x, list) else x

    root = Path(__file__).resolve().parents[1]
    files = sorted(p for p in root.rglob("*.yaml") if ".venv" not in p.parts)
    assert len(files) >= 20
    for path in files:
        text = path.read_text()
        assert with_lines(yaml.load(text, Loader=yamlio._Loader)) == with_lines(yaml.load(text, Loader=Pure)), path


@pytest.mark.parametrize("text, needle", [
    ("units: mm\nparts: " + "[" * 100_000 + "]" * 100_000 + "\n", "bad.yaml:"),     # the C parser's limit
    ("".join("  " * i + "- \n" for i in range(3000)), "nested too deeply"),
    ("units: mm\nparts: [a\x07]\n", "bad.yaml:2: YAML error: "),                     # a control character
])
def test_hostile_yaml_fails_on_one_line(write, run_cli, text, needle):
    _fails(run_cli, write("bad.yaml", text), needle)


def test_unknown_key_suggests_the_right_one(write, run_cli):
    p = write("a.yaml", """
        units: mm
        parts:
          - name: disk
            shape: {stepped_cylinder: [[10, 1]], holes: [{diamter: 2}]}
    """)
    _fails(run_cli, p, "a.yaml:5", "part 'disk'", "unknown key 'diamter'", "did you mean 'diameter'")


def test_missing_units(write, run_cli):
    p = write("a.yaml", "parts:\n  - {name: a, shape: {box: [1, 1, 1]}}\n")
    _fails(run_cli, p, "a.yaml", "missing 'units'")


def test_unknown_units(write, run_cli):
    p = write("a.yaml", "units: furlong\nparts:\n  - {name: a, shape: {box: [1, 1, 1]}}\n")
    _fails(run_cli, p, "a.yaml:1", "unknown units 'furlong'")


def test_missing_mesh_file(write, run_cli):
    p = write("a.yaml", "units: mm\nparts:\n  - {name: a, mesh: nowhere.stl}\n")
    _fails(run_cli, p, "part 'a'", "nowhere.stl", "not found")


def _open_box(path, holes: int):
    box = trimesh.creation.box((10, 10, 10))
    keep = np.ones(len(box.faces), bool)
    keep[:holes] = False
    trimesh.Trimesh(box.vertices, box.faces[keep], process=False).export(path)


def test_a_mesh_with_a_small_hole_is_repaired_and_reported(tmp_path, write, run_cli):
    _open_box(tmp_path / "open.stl", holes=1)
    p = write("a.yaml", "units: mm\nparts:\n  - {name: a, mesh: open.stl}\n")
    code, out, err = run_cli("check", p)
    assert code == 0, err
    assert "mesh repaired:" in out and "closed 3 open edges in 1 boundary loop" in out


@pytest.mark.parametrize("drop", [0, 1, 5, 40])
def test_open_edges_are_the_edges_whose_reverse_no_face_runs(drop):
    from archimedes.model.repair import open_edges

    rng = np.random.default_rng(drop)
    faces = np.asarray(trimesh.creation.icosphere(3).faces)
    faces = faces[rng.permutation(len(faces))[drop:]]
    faces[:2] = faces[:2, ::-1]                       # two turned faces: their edges run twice one way
    edges = [(int(f[i]), int(f[(i + 1) % 3])) for i in range(3) for f in faces]     # as open_edges lists them
    runs = set(edges)
    assert open_edges(faces).tolist() == [list(e) for e in edges if (e[1], e[0]) not in runs]


def test_an_unrepairable_open_mesh_fails(tmp_path, write, run_cli):
    sheet = trimesh.Trimesh([[0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 0.5]], [[0, 1, 2], [1, 3, 2]])
    sheet.export(tmp_path / "sheet.stl")
    p = write("a.yaml", "units: mm\nparts:\n  - {name: a, mesh: sheet.stl}\n")
    _fails(run_cli, p, "part 'a'", "sheet.stl", "not a closed solid", "4 open edges", "a sheet or a shell")


def test_interpenetrating_parts_name_the_pair_and_the_volume(write, run_cli):
    p = write("a.yaml", """
        units: mm
        parts:
          - {name: left, shape: {box: [10, 10, 10]}}
          - {name: right, shape: {box: [10, 10, 10]}, pose: {translate: [9, 0, 0]}}
    """)
    _fails(run_cli, p, "'left' and 'right' interpenetrate", "100 mm^3")


def test_duplicate_part_names(write, run_cli):
    p = write("a.yaml", """
        units: mm
        parts:
          - {name: a, shape: {box: [1, 1, 1]}}
          - {name: a, shape: {box: [1, 1, 1]}, pose: {translate: [5, 0, 0]}}
    """)
    _fails(run_cli, p, "a.yaml:5", "part 'a'", "duplicate part name")


def test_empty_assembly(write, run_cli):
    _fails(run_cli, write("a.yaml", "units: mm\nparts: []\n"), "no parts")
    _fails(run_cli, write("b.yaml", ""), "empty")


def test_weld_naming_an_unknown_part(write, run_cli):
    p = write("a.yaml", """
        units: mm
        parts:
          - {name: base, shape: {box: [10, 10, 1]}}
          - {name: top, shape: {box: [5, 5, 1]}, pose: {translate: [0, 0, 1]}}
        welds:
          - {name: w, parts: [base, tpo], points: [[2.5, 0, 1]]}
    """)
    _fails(run_cli, p, "weld 'w'", "unknown part 'tpo'", "did you mean 'top'")


def test_subassembly_naming_an_unknown_part(write, run_cli):
    p = write("a.yaml", """
        units: mm
        parts:
          - {name: base, shape: {box: [10, 10, 1]}}
        subassemblies:
          - {name: s, parts: [bsae]}
    """)
    _fails(run_cli, p, "subassembly 's'", "unknown part 'bsae'", "did you mean 'base'")


def test_unknown_category_and_material(write, run_cli):
    p = write("a.yaml", "units: mm\nparts:\n  - {name: a, category: pn, shape: {box: [1, 1, 1]}}\n")
    _fails(run_cli, p, "unknown category 'pn'", "did you mean 'pin'")
    p = write("b.yaml", "units: mm\nparts:\n  - {name: a, material: stel, shape: {box: [1, 1, 1]}}\n")
    _fails(run_cli, p, "unknown material 'stel'", "did you mean 'steel'")


def test_a_missing_assembly_path(run_cli, tmp_path):
    _fails(run_cli, tmp_path / "nothing.yaml", "nothing.yaml", "no such file")


def test_a_shape_whose_holes_remove_everything(write, run_cli):
    p = write("a.yaml", "units: mm\nparts:\n  - {name: a, shape: {stepped_cylinder: [[2, 1]], holes: [{diameter: 5}]}}\n")
    _fails(run_cli, p, "part 'a'", "empty")


def test_a_non_rigid_pose_matrix(write, run_cli):
    p = write("a.yaml", """
        units: mm
        parts:
          - name: a
            shape: {box: [1, 1, 1]}
            pose: {matrix: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}
    """)
    _fails(run_cli, p, "part 'a'", "not a rigid transform")


def test_grasp_candidates_are_worked_out_once_per_side_and_tool_limits():
    """The cost model asks for a part's grasps for every candidate plan: the answer is
    kept per side up and tool limits, and other limits give their own answer."""
    import copy

    from archimedes.expert import load_params
    from archimedes.model.grasping import _candidates, candidates

    part = load_assembly("pattern_wheel").parts["base_disk"]
    tools = load_params()["tools"]
    for up in ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)):
        assert candidates(part, up, tools) == candidates(part, up, tools) == _candidates(part, up, tools)
    narrow = copy.deepcopy(tools)
    narrow["gripper"]["max_width_mm"] = 1.0
    narrow["vacuum"]["min_flat_area_mm2"] = 1e9
    assert candidates(part, (0.0, 0.0, 1.0), narrow) == [] != candidates(part, (0.0, 0.0, 1.0), tools)


@pytest.mark.parametrize("model", ["pattern_wheel", "automate_00437"])
def test_the_vacuum_cups_flat_top_is_every_face_up_at_the_top(model):
    """The cup's area is the area of the faces that look up (within 2.6 degrees) and lie
    at the part's top, from the part's kept face normals as from its triangles."""
    from archimedes.expert import load_params
    from archimedes.model.grasping import _candidates

    tools = dict(load_params()["tools"])
    tools["vacuum"] = dict(tools["vacuum"], min_flat_area_mm2=1e-9)
    for part in load_assembly(model).parts.values():
        for up in ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)):
            u = np.array(up)
            tris = part.design_vertices[part.faces]
            n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
            area = 0.5 * np.linalg.norm(n, axis=1)
            up_faces = (n @ u) / np.maximum(2 * area, 1e-30) > 0.999
            top = np.all(np.abs(tris @ u - (part.design_vertices @ u).max()) < 1e-6, axis=1)
            want = float(area[up_faces & top].sum())
            got = dict((tool, a) for tool, a, _ in _candidates(part, up, tools)).get("vacuum", 0.0)
            assert got == pytest.approx(want, rel=1e-12, abs=1e-12), (part.name, up)


def test_a_shape_spelt_as_one_built_before_is_not_built_again(monkeypatch):
    """The loader builds each distinct shape once (issue 21: a 1000-part stack has seven),
    and every part gets the mesh a build of its own would give, in arrays of its own."""
    import archimedes.model.csg as csg
    from archimedes.model.csg import manifold_to_arrays
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec
    from archimedes.yamlio import Where

    spec = FAMILIES["stack"](30)
    built = []
    real = csg.build_shape
    monkeypatch.setattr(csg, "build_shape", lambda s, w, depth=0: built.append(1) or real(s, w, depth))
    asm = assembly_from_spec(spec, "stack_30")
    distinct = {json.dumps(p["shape"], sort_keys=True) for p in spec["parts"]}
    assert len(built) == len(distinct) < len(spec["parts"])
    for p in spec["parts"]:
        v, f = manifold_to_arrays(real(p["shape"], Where("spec")))
        part = asm.parts[p["name"]]
        assert np.array_equal(part.vertices, v) and np.array_equal(part.faces, f)
    by_shape = {}
    for p in spec["parts"]:
        by_shape.setdefault(json.dumps(p["shape"], sort_keys=True), []).append(asm.parts[p["name"]])
    first, second = next(same for same in by_shape.values() if len(same) > 1)[:2]
    assert first.vertices is not second.vertices and np.array_equal(first.vertices, second.vertices)


def test_a_parts_pose_of_another_is_kept_by_that_others_pose():
    """``Part.pose_of`` is kept (issue 21: the loader's, the blocking oracle's and the
    modeler's pair keys ask for the same pairs): it is the relative pose worked out
    afresh for every pair, and a part of the same name posed elsewhere (another model
    in the same process) gets its own pose, not the one kept."""
    from dataclasses import replace

    asm = load_assembly("pattern_wheel")
    parts = list(asm.parts.values())
    for a in parts:
        for b in parts:
            assert a.pose_of(b) == (np.round(np.linalg.inv(a.world_from_part) @ b.world_from_part, 9) + 0.0).tobytes()
    a, b = asm.parts["base_disk"], asm.parts["pin_1"]
    moved = replace(b, world_from_part=b.world_from_part.copy())
    moved.world_from_part[:3, 3] += (1.0, 0.0, 0.0)
    assert a.pose_of(moved) != a.pose_of(b)
    assert a.pose_of(b) == (np.round(a.part_from_world @ b.world_from_part, 9) + 0.0).tobytes()


@pytest.mark.parametrize("case", ["scene", "inside_out", "two_shells", "posed"])
def test_a_part_read_from_a_file_has_the_solid_of_its_own_triangles(tmp_path, case):
    """The loader's repair builds each file's solid; a part posed where its file put it
    takes that solid rather than build it again. It must be the solid of the part's own
    triangles: after the triangles of an inside-out file are turned, after overlapping
    shells are united, and for a part posed elsewhere (which builds its own)."""
    from archimedes.model.csg import arrays_to_manifold, manifold_to_arrays

    box = trimesh.creation.box((10, 10, 10))
    if case == "scene":
        asm = load_assembly("automate_00437")
    else:
        if case == "inside_out":
            trimesh.Trimesh(box.vertices, np.asarray(box.faces)[:, ::-1], process=False).export(tmp_path / "m.stl")
        elif case == "two_shells":
            other = box.copy()
            other.apply_translation((5, 5, 5))
            trimesh.util.concatenate([box, other]).export(tmp_path / "m.stl")
        else:
            box.export(tmp_path / "m.stl")
        pose = ", pose: {translate: [1, 2, 3], rotate: [0, 0, 30]}" if case == "posed" else ""
        (tmp_path / "a.yaml").write_text(f"units: mm\nparts:\n  - {{name: a, mesh: m.stl{pose}}}\n")
        asm = load_assembly(tmp_path / "a.yaml")
    for part in asm.parts.values():
        own = arrays_to_manifold(part.design_vertices, part.faces)
        assert part.solid.volume() > 0
        for got, want in zip(manifold_to_arrays(part.solid), manifold_to_arrays(own)):
            np.testing.assert_array_equal(got, want)
    if case == "posed":
        with pytest.raises(ValueError, match="posed"):
            asm.parts["a"].take_solid(own)


@pytest.mark.parametrize("seed", range(12))
def test_the_winding_check_is_trimeshs(seed):
    """The repair's own check of consistent winding answers as trimesh's does, on meshes
    with turned, missing and repeated faces (an edge three or four faces share)."""
    from archimedes.model.repair import winds_consistently

    rng = np.random.default_rng(seed)
    mesh = trimesh.creation.icosphere(2)
    faces = np.asarray(mesh.faces).copy()
    if seed % 4 == 1:
        turned = rng.choice(len(faces), 1 + seed // 4, replace=False)
        faces[turned] = faces[turned][:, ::-1]
    elif seed % 4 == 2:
        faces = faces[rng.permutation(len(faces))[1 + seed:]]
    elif seed % 4 == 3:
        extra = faces[rng.choice(len(faces), 1 + seed // 4)]
        faces = np.concatenate([faces, extra if seed % 8 == 3 else extra[:, ::-1]])
    faces = faces[rng.permutation(len(faces))]
    want = trimesh.Trimesh(mesh.vertices, faces, process=False).is_winding_consistent
    assert want == (seed % 4 != 1)      # a turned face's edges run twice one way
    assert winds_consistently(faces) == want
    assert winds_consistently(faces[:0]) is trimesh.Trimesh(mesh.vertices, faces[:0], process=False).is_winding_consistent
