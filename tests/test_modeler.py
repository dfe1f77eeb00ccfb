"""The modeler's queries against hand-computed answers on primitives."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from archimedes.constants import tol
from archimedes.model import load_assembly
from archimedes.modeler import ManifoldModeler, Modeler
from archimedes.modeler import geometry as g
from archimedes.model.csg import build_shape, manifold_to_arrays
from archimedes.yamlio import Where


def solid(spec):
    return manifold_to_arrays(build_shape(spec, Where("test")))


def assembly(write, parts_yaml, welds=""):
    path = write("a/assembly.yaml", "units: mm\nparts:\n" + parts_yaml + welds)
    return load_assembly(path)


PIN_IN_DISK = """
  - {name: disk, shape: {stepped_cylinder: [[20, 2]], holes: [{diameter: 2.04}]}}
  - {name: pin, shape: {stepped_cylinder: [[2.0, 6]]}, pose: {translate: [0, 0, -2]}}
"""


def test_in_process_modeler_implements_the_protocol(write):
    assert isinstance(ManifoldModeler(assembly(write, PIN_IN_DISK)), Modeler)


def test_pin_in_hole_is_free_along_its_axis_and_blocked_sideways(write):
    m = ManifoldModeler(assembly(write, PIN_IN_DISK))
    assert not m.collides_along("pin", "disk", (0, 0, 1))
    assert not m.collides_along("pin", "disk", (0, 0, -1))
    for d in [(1, 0, 0), (0, 1, 0), (-1, 1, 0), (1, 0, 0.3)]:
        assert m.collides_along("pin", "disk", d)
    # sideways it moves only through the radial clearance, 0.02 mm
    assert m.free_distance("pin", "disk", (1, 0, 0)) == pytest.approx(0.02, abs=1e-6)


def test_free_distance_matches_the_gap(write):
    asm = assembly(write, """
  - {name: a, shape: {box: [2, 2, 2]}}
  - {name: b, shape: {box: [2, 40, 4]}, pose: {translate: [7.5, 0, -1]}}
""")
    m = ManifoldModeler(asm)
    assert m.free_distance("a", "b", (1, 0, 0)) == pytest.approx(5.5, abs=1e-9)
    assert m.free_distance("a", "b", (-1, 0, 0)) == math.inf
    # along a diagonal the corner of a meets b's face after 5.5 / cos(45 deg)
    assert m.free_distance("a", "b", (1, 1, 0)) == pytest.approx(5.5 * math.sqrt(2), abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(gap=st.floats(0.05, 30.0), dy=st.floats(-1.5, 1.5), dz=st.floats(-1.5, 1.5),
       angle=st.floats(-60.0, 60.0))
def test_free_distance_between_boxes_is_the_analytic_value(gap, dy, dz, angle):
    va, fa = solid({"box": [2, 2, 2]})
    vb, fb = solid({"box": [1, 2, 2]})
    vb = vb + np.array([1.0 + gap + 0.5, dy, dz])
    d = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle)), 0.0])
    got = g.free_distance(va, fa, vb, fb, d)
    # moving the unit-height-2 boxes along d in the xy plane: they meet when the x gap
    # closes, provided the y ranges still overlap then
    t = gap / d[0]
    y_shift = t * d[1]
    overlap_y = min(1 + y_shift, 1 + dy) - max(-1 + y_shift, -1 + dy)
    # the tolerance model: a clip shallower than the contact tolerance is a graze, so
    # overlaps within a few tolerances of zero may go either way
    if overlap_y > 5 * tol.contact:
        assert got == pytest.approx(t, abs=1e-7)
    elif overlap_y < -tol.contact:
        assert got == math.inf


@settings(max_examples=40, deadline=None)
@given(gap=st.floats(0.0, 3.0), dy=st.floats(-2.5, 2.5), angle=st.floats(-60.0, 60.0), limit=st.floats(0.0, 4.0))
def test_free_within_is_the_free_distance_against_a_limit(gap, dy, angle, limit):
    """``free_within`` (issue 21: the supports' question, often by one boolean) says
    exactly what comparing the free distance with the limit says."""
    va, fa = solid({"box": [2, 2, 2]})
    vb, fb = solid({"box": [1, 2, 2]})
    vb = vb + np.array([1.0 + gap + 0.5, dy, 0.0])
    d = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle)), 0.0])
    assert g.free_within(va, fa, vb, fb, d, limit) == (g.free_distance(va, fa, vb, fb, d) <= limit)


def test_free_within_on_the_pattern_wheel_matches_its_free_distances():
    asm = load_assembly("pattern_wheel")
    m = ManifoldModeler(asm)
    pairs = [("pin_1", "base_disk"), ("top_disk", "pin_1"), ("cog_1", "top_disk"), ("wheel", "arbor"),
             ("washer", "wheel"), ("arbor", "base_disk")]
    for a, b in pairs:
        for d in [(0, 0, -1), (0, 0, 1), (1, 0, 0)]:
            for limit in (0.05, 1.0, 10.0):
                assert m.free_within(a, b, d, limit) == (m.free_distance(a, b, d) <= limit), (a, b, d, limit)


def test_crossed_bars_meet_edge_on_edge():
    # no vertex of either bar ever touches a face of the other: only edge-edge contact
    va, fa = solid({"box": [20, 2, 2]})                                   # along x
    vb, fb = solid({"box": [2, 20, 2], "translate": [0, 0, 7]})           # along y, above
    vb = g.shrink(vb, fb, 0.0)
    rot = np.array([[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)], [0, np.sin(0.3), np.cos(0.3)]])
    va = va @ rot.T                                                       # tilt one bar
    d = np.array([0.0, 0.0, 1.0])
    top_edge = (va @ d).max()
    got = g.free_distance(va, fa, vb, fb, d)
    assert got == pytest.approx(7 - top_edge, abs=1e-9)


def test_linked_chain_links_collide_after_eleven_millimetres():
    asm = load_assembly("chain_links")
    m = ManifoldModeler(asm)
    assert m.free_distance("link_1", "link_2", (1, 0, 0)) == pytest.approx(11.0, abs=1e-9)
    assert m.free_distance("link_1", "link_2", (-1, 0, 0)) == 0.0


def test_a_thin_wall_is_not_missed():
    va, fa = solid({"box": [1, 1, 1]})
    vw, fw = solid({"box": [0.02, 10, 10], "translate": [30, 0, -5]})
    assert g.free_distance(va, fa, vw, fw, (1, 0, 0)) == pytest.approx(30 - 0.5 - 0.01, abs=1e-9)


def test_resting_and_sliding_contact_does_not_block(write):
    m = ManifoldModeler(assembly(write, """
  - {name: lower, shape: {stepped_cylinder: [[20, 2]]}}
  - {name: upper, shape: {stepped_cylinder: [[10, 2]]}, pose: {translate: [0, 0, 2]}}
"""))
    assert not m.collides_along("upper", "lower", (0, 0, 1))
    assert not m.collides_along("upper", "lower", (1, 0, 0))      # slides off
    assert m.free_distance("upper", "lower", (0, 0, -1)) == 0.0   # rests on it


def test_contact_area_of_stacked_disks(write):
    m = ManifoldModeler(assembly(write, """
  - {name: lower, shape: {stepped_cylinder: [[20, 2]]}}
  - {name: upper, shape: {stepped_cylinder: [[10, 2]]}, pose: {translate: [0, 0, 2]}}
"""))
    (c,) = m.contacts("upper", "lower")
    n = tol.circular_segments
    polygon_area = 0.5 * n * 5.0 ** 2 * math.sin(2 * math.pi / n)   # the 48-gon of radius 5
    assert c.kind == "planar"
    assert c.area == pytest.approx(polygon_area, rel=1e-6)
    assert c.area == pytest.approx(math.pi * 25, rel=0.01)
    assert c.normal == pytest.approx((0, 0, -1))


def test_peg_in_hole_contact_is_cylindrical_with_its_axis(write):
    m = ManifoldModeler(assembly(write, PIN_IN_DISK))
    (c,) = m.contacts("pin", "disk")
    assert c.kind == "cylindrical" and c.role == "peg"
    assert c.axis == pytest.approx((0, 0, 1))
    assert c.radius == pytest.approx(1.0, abs=0.01)
    assert c.clearance == pytest.approx(0.02, abs=0.005)
    assert c.area == pytest.approx(2 * math.pi * 1.0 * 2.0, rel=0.02)   # over the disk's 2 mm
    (back,) = m.contacts("disk", "pin")
    assert back.role == "hole"


def test_weld_point_is_hidden_by_an_occluding_part(write):
    asm = assembly(write, """
  - {name: base, shape: {box: [20, 20, 2]}}
  - {name: top, shape: {box: [10, 10, 2]}, pose: {translate: [0, 0, 2]}}
  - {name: cover, shape: {box: [30, 30, 1]}, pose: {translate: [0, 0, 10]}}
""", """
welds:
  - {name: w, parts: [base, top], points: [[5, 0, 2]], approach: [0, 0, 1]}
""")
    m = ManifoldModeler(asm)
    point = asm.welds[0].points
    assert m.visibility(point, [(0, 0, 1)], ["base", "top"]) == [[True]]
    assert m.visibility(point, [(0, 0, 1)], ["base", "top", "cover"]) == [[False]]
    # from the side, under the cover, the beam still reaches it
    assert m.visibility(point, [(1, 0, 0.2)], ["base", "top", "cover"]) == [[True]]


def test_support_penetration_and_interference(write):
    m = ManifoldModeler(assembly(write, PIN_IN_DISK))
    assert m.support_penetration("pin", (0, 0, 0), (0, 0, 1)) == pytest.approx(2.0)
    assert m.support_penetration("disk", (0, 0, 0), (0, 0, 1)) == 0.0
    assert m.interference("pin", "disk") == pytest.approx(0.0, abs=tol.interference)


def test_mass_properties_bounds_and_resting_poses(write):
    m = ManifoldModeler(assembly(write, """
  - {name: brick, material: steel, shape: {box: [40, 20, 10]}}
"""))
    p = m.properties("brick")
    assert p.volume == pytest.approx(8000.0)
    assert p.mass == pytest.approx(8000 * 7.85 / 1000)
    assert p.center_of_mass == pytest.approx((0, 0, 5))
    assert p.sphere_radius == pytest.approx(math.sqrt(20 ** 2 + 10 ** 2 + 5 ** 2), rel=2e-3)
    poses = m.stable_poses("brick")
    assert len(poses) == 6 and all(r.stable for r in poses)
    best = poses[0]
    assert best.height == pytest.approx(5.0)                 # lying flat is the most stable
    assert abs(best.down[2]) == pytest.approx(1.0)
    assert best.tip_angle_deg == pytest.approx(math.degrees(math.atan2(10, 5)))
    area, outline = m.footprint("brick", (0, 0, -1))
    assert area == pytest.approx(800.0) and len(outline) == 4


def test_tall_pin_topples_more_easily_on_its_end(write):
    m = ManifoldModeler(assembly(write, """
  - {name: pin, shape: {stepped_cylinder: [[1.5, 4.4]]}}
"""))
    ends = [r for r in m.stable_poses("pin") if abs(r.down[2]) > 0.99]
    inradius = 0.75 * math.cos(math.pi / tol.circular_segments)     # of the 48-gon end face
    assert ends and ends[0].tip_angle_deg == pytest.approx(math.degrees(math.atan2(inradius, 2.2)), rel=1e-6)
    sides = [r for r in m.stable_poses("pin") if abs(r.down[2]) < 0.01]
    assert sides[0].tip_angle_deg < ends[0].tip_angle_deg            # lying down, it rolls


def test_pattern_wheel_relations_the_planner_needs():
    asm = load_assembly("pattern_wheel")
    m = ManifoldModeler(asm)
    # the pins stick out 0.8 mm below the base disk
    assert m.support_penetration("pin_1", (0, 0, 0), (0, 0, 1)) == pytest.approx(0.8)
    # the wheel covers the weld spots from above; the cogs do not
    pts = asm.welds[0].points
    assert all(not v[0] for v in m.visibility(pts, [(0, 0, 1)], ["wheel"]))
    assert all(v[0] for v in m.visibility(pts, [(0, 0, 1)], ["cog_1", "cog_2", "arbor"]))
    # a cog is onserted on its pin: a cylindrical fit, the cog being the hole
    fits = [c for c in m.contacts("cog_1", "pin_1") if c.kind == "cylindrical"]
    assert fits and fits[0].role == "hole"
    # the pin can be removed downwards but not upwards (the wheel is over it)
    assert m.collides_along("pin_1", "wheel", (0, 0, 1))
    assert not m.collides_along("pin_1", "base_disk", (0, 0, -1))


def _dense_strict_crossings(p, q, tris, eps):
    """Every segment against every triangle, as the crossing test was written before
    its broad phase (issue 21)."""
    n = g.face_normals(tris)
    off = np.einsum("ij,ij->i", n, tris[:, 0])
    dp, dq = p @ n.T - off, q @ n.T - off
    k, m = np.nonzero(((dp > eps) & (dq < -eps)) | ((dp < -eps) & (dq > eps)))
    if len(k) == 0:
        return False
    x = p[k] + (dp[k, m] / (dp[k, m] - dq[k, m]))[:, None] * (q[k] - p[k]) - tris[m, 0]
    e1, e2 = tris[m, 1] - tris[m, 0], tris[m, 2] - tris[m, 0]
    d00, d01, d11 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
    d20, d21 = (x * e1).sum(1), (x * e2).sum(1)
    den = d00 * d11 - d01 * d01
    v, w = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    margin = eps / np.sqrt(np.maximum(d00, d11))
    return bool(np.any((v > margin) & (w > margin) & (v + w < 1 - margin)))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_crossing_tests_broad_phase_drops_no_crossing(seed):
    """Segments paired only with the triangles whose boxes meet theirs say what every
    segment against every triangle says (the strict test behind the penetration check)."""
    rng = np.random.default_rng(seed)
    tris = rng.uniform(0, 10, (40, 3, 3))
    p = rng.uniform(0, 10, (30, 3))
    q = p + rng.normal(0, rng.choice([0.3, 3.0]), (30, 3))
    assert g._strict_crossings(p, q, tris, 1e-6) == _dense_strict_crossings(p, q, tris, 1e-6)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_rays_tested_only_where_they_meet_the_box_say_what_every_ray_says(seed):
    """The rays of a visibility test are tried against a part's triangles only where they
    meet its bounding box: the answer is each ray's full test, for rays from around the
    part, along the axes (zero components: the slab test's divisions by zero), from on
    the box's planes and from inside it."""
    rng = np.random.default_rng(seed)
    v, f = solid({"cylinder": {"diameter": 8.0, "height": 6.0}})
    tris = g.triangles(v, f)
    lo, hi = tris.min(axis=(0, 1)), tris.max(axis=(0, 1))
    origins = rng.uniform(lo - 8.0, hi + 8.0, (120, 3))
    on_plane = rng.random(120) < 0.25                    # some from on a face plane of the box
    axis = rng.integers(0, 3, 120)
    ax = axis[on_plane]
    origins[on_plane, ax] = np.where(rng.random(len(ax)) < 0.5, lo[ax], hi[ax])
    dirs = rng.normal(size=(120, 3))
    flat = rng.random(120) < 0.5                         # along an axis or in a coordinate plane
    dirs[flat, rng.integers(0, 3, flat.sum())] = 0.0
    dirs[rng.random(120) < 0.2] = np.eye(3)[rng.integers(0, 3)] * rng.choice([-1.0, 1.0])
    # and some from well outside aimed at its middle, which pass through it
    centre = 0.5 * (lo + hi)
    away = rng.normal(size=(20, 3))
    origins[:20] = centre + 15.0 * away / np.linalg.norm(away, axis=1)[:, None]
    dirs[:20] = centre - origins[:20]
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    got = g.ray_passes_through(origins, dirs, tris)
    meets = g.rays_meet_box
    try:
        g.rays_meet_box = lambda o, d, a, b: np.ones(len(o), bool)
        want = g.ray_passes_through(origins, dirs, tris)
    finally:
        g.rays_meet_box = meets
    assert got.any() and not got.all()
    assert np.array_equal(got, want)


def test_what_is_derived_from_a_mesh_is_kept_for_those_arrays_and_read_only():
    v, f = solid({"box": [2, 3, 4]})
    edges = g.mesh_edges(f)
    assert g.mesh_edges(f) is edges and not edges.flags.writeable
    other = g.mesh_edges(f.copy())             # equal arrays that are not the same: worked out again
    assert other is not edges and np.array_equal(other, edges)
    assert g._eroded(v, f, 0.1) is g._eroded(v, f, 0.1) and g._eroded(v, f, 0.2) is not g._eroded(v, f, 0.1)
    depth = [0.5 * x for x in (0.2, 0.2)]        # equal depths that are not the same float object
    assert depth[0] is not depth[1] and g._eroded(v, f, depth[0]) is g._eroded(v, f, depth[1])
    assert np.array_equal(g._eroded(v, f, 0.1), g.shrink(v, f, 0.1))
    assert g.shrink(v, f, 0.1) is not g.shrink(v, f, 0.1)      # the function itself keeps nothing


def test_a_parts_own_solid_serves_the_queries_on_its_mesh():
    from archimedes.model.loader import assembly_from_spec

    asm = assembly_from_spec({"units": "mm", "parts": [{"name": "a", "shape": {"box": [2, 2, 2]}},
                                        {"name": "b", "shape": {"box": [2, 2, 2]}, "pose": {"translate": [0, 0, 2]}}]}, "pair")
    m = ManifoldModeler(asm)
    a = asm.parts["a"]
    assert m.collides_along("a", "b", (0, 0, 1)) and not m.collides_along("a", "b", (0, 0, -1))
    v, f = m._mesh("a")
    assert g._manifold_of(v, f) is a.solid                    # the part's own, not built again
    assert g._manifold_of(v.copy(), f) is not a.solid        # equal arrays that are not the same


def _pairwise_ray_hits(origins, direction, tris, eps=1e-9):
    """Moller-Trumbore one ray and one triangle at a time, as the textbook writes it."""
    d = np.broadcast_to(np.asarray(direction, float), origins.shape)
    out = []
    for k, (o, dk) in enumerate(zip(origins, d)):
        for m, (a, b, c) in enumerate(tris):
            e1, e2 = b - a, c - a
            p = np.cross(dk, e2)
            det = float(e1 @ p)
            if abs(det) <= 1e-14:
                continue
            tv = o - a
            u = float(tv @ p) / det
            q = np.cross(tv, e1)
            v = float(dk @ q) / det
            if u >= -eps and v >= -eps and u + v <= 1 + eps:
                out.append((k, m, float(e2 @ q) / det))
    return out


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_ray_tests_matrix_products_are_moller_trumbore(seed):
    """``ray_hits`` (issue 21: every ray against every triangle in matrix products) finds
    the hits the textbook's test finds, one direction for all rays or one each, far from
    the origin too, and rays through a mesh's shared edges and corners hit every face
    that meets there."""
    rng = np.random.default_rng(seed)
    offset = rng.choice([0.0, 850.0])
    tris = rng.uniform(0, 10, (16, 3, 3)) + offset
    origins = rng.uniform(-2, 12, (20, 3)) + offset
    each = rng.normal(size=(20, 3))
    for direction in (each / np.linalg.norm(each, axis=1, keepdims=True), np.array([0.3, -0.2, 0.93])):
        ray, tri, t = g.ray_hits(origins, direction, tris)
        ref = _pairwise_ray_hits(origins, direction, tris)
        got = {(int(k), int(m)): float(x) for k, m, x in zip(ray, tri, t)}
        far = {(k, m) for k, m, _ in ref}
        # a hit within 1e-9 of a triangle's edge may go either way by rounding
        assert len(got.keys() ^ far) <= 1
        for k, m, x in ref:
            if (k, m) in got:
                assert abs(got[k, m] - x) <= 1e-9 * (1 + abs(x))
    v, f = solid({"box": [2, 3, 4]})
    tris = g.triangles(v, f)
    corner = v[np.argmin(v.sum(axis=1))]
    origins = np.array([corner - [1.0, 1.0, 1.0], [0.0, 0.0, -5.0]])
    ray, tri, t = g.ray_hits(origins, np.array([1.0, 1.0, 1.0]), tris)
    assert {(int(k), int(m)) for k, m in zip(ray, tri)} == \
        {(k, m) for k, m, _ in _pairwise_ray_hits(origins, np.array([1.0, 1.0, 1.0]), tris)}
    at_corner = {int(m) for k, m, x in zip(ray, tri, t) if k == 0 and abs(x - 1.0) < 1e-9}
    assert at_corner == {m for m, face in enumerate(f) if np.any(np.all(v[face] == corner, axis=1))}


def test_a_window_of_the_envelope_is_the_whole_grid_there_to_the_bit():
    """The sliding fit rasterises only the window over its mate (issue 21): a window of
    the envelope's lattice holds, to the bit, what the whole grid holds there."""
    from archimedes.modeler.heightfield import envelope, frame_along

    asm = load_assembly("pattern_wheel")
    for name in ("wheel", "pin_1"):
        v, f = asm.parts[name].design_vertices, asm.parts[name].faces
        p = v @ frame_along(np.array([0.0, 0.0, 1.0]))
        lo = p[:, :2].min(0) - 0.37
        h = 0.0731
        shape = tuple(int(x) for x in np.ceil((p[:, :2].max(0) + 0.37 - lo) / h))
        for upper in (True, False):
            whole = envelope(p[f], lo[0], lo[1], h, shape, upper)
            nx, ny = shape
            for i0, j0, ni, nj in ((0, 0, nx // 2, ny // 3), (nx // 4, ny // 3, nx // 2, 9),
                                   (nx - nx // 3, ny - ny // 4, nx // 3, ny // 4)):
                part = envelope(p[f], lo[0], lo[1], h, (ni, nj), upper, start=(i0, j0))
                assert np.array_equal(part, whole[i0:i0 + ni, j0:j0 + nj]), (name, upper, i0, j0)
            assert np.isfinite(whole).sum() > 100


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_a_window_of_the_envelope_of_pixel_sized_faces_is_the_whole_grid_there(seed, upper):
    """The window's envelope rasterises only the faces whose x extent holds a column of
    its centres (issue 21): with faces the size of a pixel, some ending just short of a
    column of centres and some just past it, every window holds, to the bit, what the
    whole grid holds there."""
    from archimedes.modeler.heightfield import envelope

    rng = np.random.default_rng(seed)
    h, nx, ny = 0.5, 24, 20
    corner = rng.uniform(0, [nx * h, ny * h, 10.0], (300, 1, 3))
    tris = corner + rng.uniform(-0.6 * h, 0.6 * h, (300, 3, 3))
    # corners on the lines halfway between centres, and on the centres themselves
    snap = rng.random((300, 3)) < 0.3
    tris[..., 0] = np.where(snap, np.round(tris[..., 0] / h * 2) * h / 2, tris[..., 0])
    whole = envelope(tris, 0.0, 0.0, h, (nx, ny), upper)
    for _ in range(6):
        i0, j0 = int(rng.integers(0, nx - 1)), int(rng.integers(0, ny - 1))
        ni, nj = int(rng.integers(1, nx - i0 + 1)), int(rng.integers(1, ny - j0 + 1))
        part = envelope(tris, 0.0, 0.0, h, (ni, nj), upper, start=(i0, j0))
        assert np.array_equal(part, whole[i0:i0 + ni, j0:j0 + nj]), (i0, j0, ni, nj)


@pytest.mark.parametrize("name", ["pattern_wheel", "shaft_housing"])
def test_planar_patches_skipped_as_facets_of_a_fit_are_those_the_fit_filter_drops(name):
    """The contacts' shortcut (issue 21): the planar patches it does not work out, as
    facets of a cylindrical fit, are exactly those the fit filter would have dropped."""
    import archimedes.modeler.manifold_modeler as mm

    asm = load_assembly(name)
    m = ManifoldModeler(asm)
    skipped = 0
    for i, a in enumerate(asm.names):
        for b in asm.names[i + 1:]:
            va, fa = m._mesh(a)
            vb, fb = m._mesh(b)
            fits = mm._cylindrical_contacts(a, b, va, fa, vb, fb)
            every = mm._planar_contacts(a, b, va, fa, vb, fb, m.gap)
            short = mm._planar_contacts(a, b, va, fa, vb, fb, m.gap, fits)
            assert [c for c in every if not any(mm._on_fit(c, f) for f in fits)] == \
                [c for c in short if not any(mm._on_fit(c, f) for f in fits)], (a, b)
            skipped += len(every) - len(short)
    assert skipped > 0


@pytest.mark.parametrize("name", ["pattern_wheel", "gearbox", "stack_12", "automate_00077", "factory_rect"])
def test_planar_patches_found_past_the_facing_planes_broad_phase_are_all_there_are(name, monkeypatch):
    """The planar contacts' broad phase (issue 21) looks at a normal of A's faces only
    where some face of B opposes it in a plane within reach of one of A's planes: every
    pair near each other has the same patches with it and without it, and it dismisses
    some normals that B's faces oppose (a disk's side facets, opposite the facets of
    the holes in the disk below)."""
    import archimedes.modeler.manifold_modeler as mm

    facing = mm._facing_planes
    dismissed = []

    def counted(units, group, da, nb, db, gap):
        live = facing(units, group, da, nb, db, gap)
        opposed = (units @ nb.T).min(axis=1, initial=np.inf) < -1 + 2e-6
        dismissed.append(int((opposed & ~live).sum()))
        return live

    found, every = _planar_contacts_of_near_pairs(name, monkeypatch, "_facing_planes", counted,
                                                  lambda units, *_: np.ones(len(units), bool))
    assert found == every
    assert sum(map(len, found)) > 0 and sum(dismissed) > 0


def _planar_contacts_of_near_pairs(name, monkeypatch, phase: str, counted, everything):
    """The planar contacts of every pair of model ``name`` (a library model or
    ``family_size``) near each other: with the broad phase ``phase`` of the modeler
    replaced by ``counted`` (which counts what it leaves out), and by ``everything``
    (which leaves nothing out)."""
    import archimedes.modeler.manifold_modeler as mm
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec

    family, _, size = name.partition("_")
    asm = assembly_from_spec(FAMILIES[family](int(size)), name) if family in FAMILIES else load_assembly(name)
    m = ManifoldModeler(asm)
    pairs = [(a, b) for i, a in enumerate(asm.names) for b in asm.names[i + 1:]
             if mm._boxes_near(m._mesh(a)[0], m._mesh(b)[0], 2 * m.gap)]
    out = []
    for phase_now in (counted, everything):
        monkeypatch.setattr(mm, phase, phase_now)
        out.append([mm._planar_contacts(a, b, *m._mesh(a), *m._mesh(b), m.gap) for a, b in pairs])
    return out


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.floats(-50, 50)), min_size=1, max_size=8),
       st.lists(st.tuples(st.integers(0, 3), st.floats(-50, 50), st.sampled_from([-1.7, -1.5, -1.0, 0.0, 0.5, 1.0,
                                                                                  1.4, 1.6, 30.0])),
                min_size=1, max_size=8),
       st.sampled_from([0.0, 0.1, 0.5]))
def test_the_facing_planes_broad_phase_keeps_every_normal_the_patch_test_would_try(a_faces, b_faces, gap):
    """The planar contacts' broad phase (issue 21) keeps every normal of A's faces for
    which the patch test finds faces of B in reach: some face of B opposes it, in a plane
    whose level, against one of A's planes of that normal (rounded as the test rounds
    them), lies within the test's window (B's face up to 1.5 contact tolerances behind
    A's, or across a gap of up to ``gap`` and 1.5 tolerances). B's planes are placed on
    and around the window's two ends, in contact tolerances."""
    import archimedes.modeler.manifold_modeler as mm

    c = tol.contact
    units = np.array([[0, 0, 1.0], [0, 1.0, 0], [0.6, 0.8, 0], [1.0, 0, 0]])
    group = np.array([k for k, _ in a_faces])
    da = np.array([level for _, level in a_faces])
    # B's face k opposes A's normal k; its plane is put against one of A's planes
    nb = -units[[k for k, _, _ in b_faces]]
    db = np.array([-(np.round(da[i % len(da)] / c) * c + (gap if t > 0 else 0.0) + t * c)
                   for i, (_, _, t) in enumerate(b_faces)])
    live = mm._facing_planes(units, group, da, nb, db, gap)
    for k in range(len(units)):
        offs = np.unique(np.round(da[group == k] / c))
        sb = np.flatnonzero(nb @ units[k] < -1 + 1e-6)
        across = -db[sb][:, None] - offs[None, :] * c
        tried = bool(np.any((across >= -1.5 * c) & (across <= gap + 1.5 * c)))
        assert live[k] or not tried, k


@pytest.mark.parametrize("name", ["pattern_wheel", "automate_00255"])
def test_smooth_face_groups_are_the_connected_components_of_smoothly_joined_faces(name):
    """The contacts' face groups (issue 21: numpy label propagation) are the connected
    components of the graph joining faces of the subset that share a vertex with normals
    within the smoothness limit, each sorted and in order of their first face."""
    import networkx as nx

    import archimedes.modeler.manifold_modeler as mm

    asm = load_assembly(name)
    rng = np.random.default_rng(7)
    for part in asm.names:
        v, f = asm.parts[part].design_vertices, asm.parts[part].faces
        normals = g.face_normals(g.triangles(v, f))
        for fraction in (0.05, 0.4, 1.0):
            subset = np.sort(rng.choice(len(f), max(1, int(fraction * len(f))), replace=False))
            graph = nx.Graph()
            graph.add_nodes_from(subset.tolist())
            at = {}
            for face in subset:
                for vertex in f[face]:
                    at.setdefault(int(vertex), []).append(int(face))
            for faces in at.values():
                graph.add_edges_from((a, b) for i, a in enumerate(faces) for b in faces[i + 1:]
                                     if normals[a] @ normals[b] > 0.8)
            want = [sorted(c) for c in sorted(nx.connected_components(graph), key=min)]
            assert [c.tolist() for c in mm._face_components(f, subset, normals)] == want, (part, fraction)


@pytest.mark.parametrize("name", ["pattern_wheel", "automate_00255"])
def test_the_fits_wall_gaps_are_the_same_with_the_broad_phase_and_without(name, monkeypatch):
    """A fit's clearance (issue 21): the rays from a part's walls tested against every
    wall of its mate, and only against the walls their reach meets, give the same fits."""
    import archimedes.modeler.fits as fits

    asm = load_assembly(name)
    down = (0.0, 0.0, -1.0)

    def every_fit():
        m = ManifoldModeler(asm)
        return [m.fit(a, b, d) for a in asm.names for b in asm.names if a != b for d in ((0.0, 0.0, 1.0), down)]

    monkeypatch.setattr(fits, "_ALL_PAIRS", 10**12)
    every = every_fit()
    monkeypatch.setattr(fits, "_ALL_PAIRS", 0)
    assert every_fit() == every
    assert sum(f is not None and f.clearance is not None for f in every) >= 2


def _smallest_sphere_by_brute_force(pts):
    """The textbook definition: of the spheres through 1 to 4 of the points (each the
    least-squares centre in the span of its edges) that hold every point, the smallest."""
    from itertools import combinations

    best = np.inf
    for k in range(1, 5):
        for sub in combinations(range(len(pts)), k):
            s = pts[list(sub)]
            e = s[1:] - s[0]
            c = s[0] + (np.linalg.lstsq(2 * e @ e.T, np.diag(e @ e.T), rcond=None)[0] @ e if k > 1 else 0)
            r = np.linalg.norm(s - c, axis=1).max()
            if np.linalg.norm(pts - c, axis=1).max() <= r * (1 + 1e-9) + 1e-9:
                best = min(best, r)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_the_bounding_sphere_is_the_smallest_that_holds_every_point(seed):
    from archimedes.modeler.manifold_modeler import bounding_sphere

    rng = np.random.default_rng(seed)
    clouds = [rng.normal(size=(9, 3)), rng.normal(size=(10, 3)) * [1, 1, 0],          # coplanar
              np.outer(rng.normal(size=8), [1, 2, 3]), np.round(rng.normal(size=(10, 3))),  # on a line; repeated
              np.c_[np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4), np.zeros(8)] * 5 + 1,
              rng.normal(size=(8, 3)) / np.linalg.norm(rng.normal(size=(8, 3)), axis=1, keepdims=True)]
    for pts in clouds:
        c, r = bounding_sphere(pts)
        assert np.linalg.norm(pts - c, axis=1).max() <= r + 1e-12
        assert r == pytest.approx(_smallest_sphere_by_brute_force(pts), rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("name", ["pattern_wheel", "stack_12", "gearbox"])
def test_fits_dismissed_by_their_boxes_are_those_the_height_fields_dismiss(name, monkeypatch):
    """The fits' box test (issue 21): every pair near enough to guide, along each axis,
    has the same fit (or none) whether or not the pairs whose shifted boxes hold no
    common pixel centre are dismissed before their height fields are rasterised (parts
    that merely touch, moved along their common face, among them); and some are."""
    import archimedes.modeler.fits as fits
    from archimedes.constants import model_tolerances
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec

    family, _, size = name.partition("_")
    asm = assembly_from_spec(FAMILIES[family](int(size)), name) if family in FAMILIES else load_assembly(name)
    limits = model_tolerances()
    axes = [tuple(float(x) for x in s * np.eye(3)[i]) for i in range(3) for s in (1, -1)]
    pairs = [(a, b, d) for a in asm.names for b in sorted(asm.fit_mates(a, limits)) for d in axes]
    dismissed = []
    boxed = fits._may_be_guided

    def counted(*args):
        guided = boxed(*args)
        dismissed.append(not guided)
        return guided

    def every_fit():
        m = ManifoldModeler(asm)
        return [m.fit(a, b, d) for a, b, d in pairs]

    monkeypatch.setattr(fits, "_may_be_guided", counted)
    with_boxes = every_fit()
    monkeypatch.setattr(fits, "_may_be_guided", lambda *_: True)
    without = every_fit()
    assert with_boxes == without
    assert any(dismissed) and any(f is not None for f in with_boxes)


@settings(max_examples=300, deadline=None)
@given(st.tuples(*[st.integers(-12, 12)] * 4), st.tuples(*[st.integers(4, 40)] * 4), st.integers(-3, 3),
       st.integers(-3, 3), st.sampled_from([0.05, 0.07]), st.floats(0.0, 1.0))
def test_a_box_test_that_dismisses_a_shift_leaves_no_common_pixel(at, size, di, dj, h, phase):
    """The fits' box test (issue 21) dismisses a shift of A only when no pixel centre
    lies in both A's box, shifted, and B's: then the height fields share no pixel there.
    The boxes are placed in quarter pixels, so they touch, miss and overlap by less than
    a pixel, on the rows of centres and between them."""
    import trimesh

    from archimedes.modeler.fits import _may_be_guided, _shifted_exit
    from archimedes.modeler.heightfield import envelope

    q = h / 4
    ax, ay, bx, by = (v * q for v in at)
    a = trimesh.creation.box(extents=(size[0] * q, size[1] * q, 1.0))
    b = trimesh.creation.box(extents=(size[2] * q, size[3] * q, 1.0))
    ta = a.triangles + (ax, ay, 0.0)
    tb = b.triangles + (bx, by, -0.5)
    origin = np.array([-20 * q - (phase + 0.5) * h, -20 * q - (phase + 0.5) * h])
    shape = (int(np.ceil(40 * q / h)) + 3, int(np.ceil(40 * q / h)) + 3)
    bottom_a = envelope(ta, *origin, h, shape, upper=False)
    top_b = envelope(tb, *origin, h, shape, upper=True)
    va, vb = ta.reshape(-1, 3)[:, :2], tb.reshape(-1, 3)[:, :2]
    one = ((di, dj), (di, dj))
    if not _may_be_guided(va.min(axis=0), va.max(axis=0), vb.min(axis=0), vb.max(axis=0), [one], h, origin):
        assert _shifted_exit(top_b, bottom_a, di, dj) == -np.inf


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 300), st.integers(1, 3), st.sampled_from([10, 10**7, 2**40]), st.integers(0, 2**32 - 1))
def test_unique_rows_are_numpys(m, k, scale, seed):
    """The rows packed into one integer (issue 21: seven times faster on the contact
    events' lines of a 27 000-triangle part) give what ``np.unique(axis=0)`` gives: the
    rows, their first indices and each row's index, whole floats and ints, packed or
    too wide to pack."""
    from archimedes.arrays import unique_rows

    rng = np.random.default_rng(seed)
    rows = rng.integers(-scale, scale, size=(m, k))
    for x in (rows, np.round(rows / 3.0)):
        want = np.unique(x, axis=0, return_index=True, return_inverse=True)
        got = unique_rows(x, return_index=True, return_inverse=True)
        assert np.array_equal(got[0], want[0]) and got[0].dtype == want[0].dtype
        assert np.array_equal(got[1], want[1]) and np.array_equal(got[2], want[2].ravel())
        assert np.array_equal(unique_rows(x), want[0])


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 80), st.integers(0, 80), st.floats(0.001, 20.0), st.sampled_from([0.0, 0.05]),
       st.booleans(), st.integers(0, 2**32 - 1))
def test_box_pairs_are_every_overlapping_pair(n, m, size, margin, points, seed):
    """The grid hash's pairs, and those of the test of every pair at once that small sets
    take, are exactly the pairs of boxes that overlap, grown by the margin, in order,
    whatever the boxes' sizes (points against boxes, long boxes against short ones: the
    cell is sized by one set, coarsened for the other)."""
    import archimedes.boxes as boxes

    rng = np.random.default_rng(seed)
    lo_a = rng.uniform(0, 10, (n, 3))
    hi_a = lo_a if points else lo_a + rng.exponential(size, (n, 3)) * (rng.random((n, 3)) < 0.8)
    lo_b = rng.uniform(0, 10, (m, 3))
    hi_b = lo_b + rng.exponential(size, (m, 3))
    meet = np.all((lo_a[:, None] - margin <= hi_b[None] + margin) & (lo_b[None] - margin <= hi_a[:, None] + margin),
                  axis=2)
    want_i, want_j = np.nonzero(meet)
    dense = boxes.DENSE_PAIRS
    assert n * m <= dense
    for limit in (dense, 0):                 # all at once; the grid hash
        boxes.DENSE_PAIRS = limit
        try:
            i, j = boxes.box_pairs(lo_a, hi_a, lo_b, hi_b, margin)
        finally:
            boxes.DENSE_PAIRS = dense
        assert i.dtype == j.dtype == np.int64
        assert np.array_equal(i, want_i) and np.array_equal(j, want_j)


def test_a_fit_reports_its_axis_as_asked_each_time():
    """The fits' directions are worked out once per part turn and direction, by the
    direction's bits: -0.0 is not 0.0 in what the plan writes."""
    m = ManifoldModeler(load_assembly("plug_socket"))
    for d in ((0.0, 0.0, 1.0), (-0.0, -0.0, 1.0), (0.0, 0.0, 1.0)):
        assert repr(m.fit("plug", "socket", d).axis) == repr(tuple(d))
    assert m.fit("plug", "socket", (0.0, 0.0, -1.0)) is None
    assert m.fit("plug", "socket", (0.0, 0.0, 2.0)).axis == (0.0, 0.0, 1.0)


@pytest.mark.parametrize("name", ["pattern_wheel", "stack_12", "automate_00014"])
def test_pairs_whose_boxes_share_no_volume_are_not_intersected_for_their_overlap(name, monkeypatch):
    """A pair's tessellation overlap (issue 21), in the loader's interference check and
    in the modeler's contact tolerance: boxes that share less than the interference
    tolerance cannot hold a larger common volume, and their parts are not intersected.
    Every near pair's overlap, and the loader's list of overlapping pairs, are the same
    with that test and without it; the wheel's and the stack's disks on the disks below
    are among those dismissed, and the plug of 00014 still overlaps its socket (0.04 mm
    of tessellation)."""
    import archimedes.model.loader as loader
    import archimedes.modeler.manifold_modeler as mm
    from archimedes.boxes import common_volume
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec

    family, _, size = name.partition("_")
    asm = assembly_from_spec(FAMILIES[family](int(size)), name) if family in FAMILIES else load_assembly(name)
    pairs = [(a, b) for i, a in enumerate(asm.names) for b in asm.names[i + 1:]
             if mm._boxes_near(asm.parts[a].design_vertices, asm.parts[b].design_vertices, 2 * tol.contact)]
    dismissed = []

    def counted(a, b):
        v = common_volume(a, b)
        dismissed.append(v <= 0.5 * tol.interference)
        return v

    monkeypatch.setattr(mm, "common_volume", counted)
    monkeypatch.setattr(loader, "common_volume", counted)
    m = ManifoldModeler(asm)
    found, listed = [m._overlap_depth(a, b) for a, b in pairs], loader._interpenetrations(asm)
    monkeypatch.setattr(mm, "common_volume", lambda *_: np.inf)
    monkeypatch.setattr(loader, "common_volume", lambda *_: np.inf)
    m = ManifoldModeler(asm)
    assert found == [m._overlap_depth(a, b) for a, b in pairs]
    assert listed == loader._interpenetrations(asm)
    assert not all(dismissed)
    if name == "automate_00014":        # a plug in its socket: the boxes share its volume
        assert not any(dismissed) and max(found) > 0.0 and len(listed) == 1
    else:
        assert any(dismissed) and max(found) == 0.0 and not listed


@pytest.mark.parametrize("name", ["pattern_wheel", "automate_00077", "automate_00014", "stack_12"])
def test_planar_patches_from_the_faces_near_the_other_part_are_all_there_are(name, monkeypatch):
    """The planar contacts look only at the faces of each part within the test's reach
    of the other part's box (issue 21): every pair near each other has the same patches,
    to the bit, as from all their faces, and faces are left out (a pin's pair with a
    disk looks at one hole of the disk)."""
    import archimedes.modeler.manifold_modeler as mm

    near = mm._faces_near
    left_out = []

    def counted(tris, vertices, reach):
        keep = near(tris, vertices, reach)
        left_out.append(int((~keep).sum()))
        return keep

    found, every = _planar_contacts_of_near_pairs(name, monkeypatch, "_faces_near", counted,
                                                  lambda tris, *_: np.ones(len(tris), bool))
    assert found == every
    assert sum(map(len, found)) > 0 and sum(left_out) > 0


@pytest.mark.parametrize("name", ["pattern_wheel", "shaft_housing"])
def test_normal_keys_skipped_as_facets_of_a_fit_have_every_patch_on_it(name):
    """The planar contacts' test of a whole normal key (issue 21): every plane of a key it
    skips has its patch on the fit by the patch-by-patch test (:func:`_facets_on_fit`),
    for the fits found and for fits about them (wider and narrower by up to twice the
    tolerance, moved across the axis, the axis tilted by a microradian); and it skips
    keys of the fits found."""
    import dataclasses

    import archimedes.modeler.manifold_modeler as mm

    asm = load_assembly(name)
    m = ManifoldModeler(asm)
    c, inside = tol.contact, tol.fit_clearance + tol.contact
    skipped, checked = 0, 0
    for i, a in enumerate(asm.names):
        for b in asm.names[i + 1:]:
            va, fa = m._mesh(a)
            vb, fb = m._mesh(b)
            fits = mm._cylindrical_contacts(a, b, va, fa, vb, fb)
            if not fits:
                continue
            ta = g.triangles(va, fa)
            na = g.face_normals(ta)
            da = np.einsum("ij,ij->i", na, ta[:, 0])
            keys, group = np.unique(np.round(na, 4) + 0.0, axis=0, return_inverse=True)
            group = group.ravel()
            length = np.linalg.norm(keys, axis=1)
            units = keys / np.where(length > 0.5, length, 1.0)[:, None]
            for f in fits:
                axis = np.array(f.axis)
                side = g.unit(np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0]))
                variants = [dataclasses.replace(f, radius=f.radius + s * inside)
                            for s in (0.0, -2.0, -1.1, -0.9, -0.5, 0.5, 0.9, 1.1, 2.0)]
                variants += [dataclasses.replace(f, point=tuple(np.array(f.point) + s * inside * side))
                             for s in (-1.0, -0.5, 0.5, 1.0)]
                variants.append(dataclasses.replace(f, axis=tuple(g.unit(axis + 1e-6 * side))))
                for v, moved in enumerate(variants):
                    for k in np.flatnonzero(mm._keys_on_fit(units, group, ta, da, [moved]) & (length > 0.5)):
                        sa = np.flatnonzero(group == k)
                        n = g.unit(keys[k])
                        for off in np.unique(np.round(da[sa] / c)):
                            pa = sa[np.abs(da[sa] - off * c) <= c]
                            assert mm._facets_on_fit(ta[pa].reshape(-1, 3), n, off * c, [moved]), (a, b, v, k)
                            checked += 1
                        skipped += v == 0
    assert skipped > 0 and checked > skipped


def test_a_collision_the_halfway_boolean_misses_is_found_by_the_free_distance(monkeypatch):
    """The exact collision test (issue 21) tries one boolean, halfway across the range
    where the two parts can meet, and leaves the rest to the exact free distance: every
    pair and direction the gearbox's blocking asks it answers as the free distance does,
    and some of its collisions are those the free distance finds (the housing moved up
    onto the output gear, a shaft moved sideways into the housing's wall: met away from
    the middle of the range)."""
    from archimedes.model import load_assembly
    from archimedes.relations import analyze

    asked, found_late = [], []
    collides, free_distance = g.collides, g.free_distance

    def recorded(va, fa, vb, fb, d, contact=None):
        asked.append((va, fa, vb, fb, d, contact))
        return collides(va, fa, vb, fb, d, contact)

    def measured(*args, **kwargs):
        out = free_distance(*args, **kwargs)
        found_late.append(bool(np.isfinite(out)))
        return out

    monkeypatch.setattr(g, "collides", recorded)
    monkeypatch.setattr(g, "free_distance", measured)
    asm = load_assembly("gearbox")
    analyze(asm, ManifoldModeler(asm))
    assert any(found_late) and len(asked) > 20
    monkeypatch.setattr(g, "free_distance", free_distance)
    for va, fa, vb, fb, d, contact in asked:
        exact = free_distance(va, fa, vb, fb, g.unit(d), tol.contact if contact is None else contact, snap=False)
        assert collides(va, fa, vb, fb, d, contact) == bool(np.isfinite(exact))


def test_a_footprint_moved_from_an_identical_part_is_the_part_s_own():
    """Identical parts turned alike have their footprint worked out once a direction and
    moved to each (issue 21: a 200-part stack's columns asked for 104 hulls): every
    part's footprint of a stack and the wheel, facing each axis, is its own lowest
    points' hull, its area to 1e-9 mm^2 and its corners to 1e-9 mm."""
    from archimedes.model.generate import FAMILIES
    from archimedes.model.loader import assembly_from_spec

    for asm in (assembly_from_spec(FAMILIES["stack"](13), "stack_13"), load_assembly("pattern_wheel")):
        m = ManifoldModeler(asm)
        downs = [(0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)]
        for name in asm.names:
            for down in downs:
                area, outline = m.footprint(name, down)
                v = asm.parts[name].design_vertices
                level = v @ np.array(down)
                own_area, own = m._hull_area(v[level >= level.max() - tol.contact], g.unit(down))
                assert area == pytest.approx(own_area, abs=1e-9)
                assert np.allclose(outline, own, rtol=0.0, atol=1.5e-9), (name, down)
        kinds = {(asm.parts[n].signature, asm.parts[n].turn) for n in asm.names}
        assert len(m._footprints) == len(downs) * len(kinds) < len(downs) * len(asm.names)


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 40), st.integers(0, 2**31 - 1), st.booleans())
def test_the_distance_inside_a_polygon_from_its_edges_is_the_distance_to_the_nearest_side(k, seed, clockwise):
    """A column's margin is measured against its foot's edges worked out once
    (:func:`inward_edges`, issue 21): for points inside and outside a convex polygon of
    either winding, with repeated corners, the distance is the least signed distance to
    a side's line (positive inside), and distance_inside's."""
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    ring = np.c_[np.cos(angles), np.sin(angles)] * rng.uniform(1, 50) + rng.uniform(-100, 100, 2)
    ring = np.repeat(ring, rng.integers(1, 3, k), axis=0)         # zero-length edges too
    if clockwise:
        ring = ring[::-1]
    edges = g.inward_edges(ring)
    ccw = ring[::-1] if clockwise else ring
    for q in rng.uniform(-150, 150, (20, 2)):
        # the signed distance to each edge's line, positive on its left (inside)
        sides = [((b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])) / np.hypot(*(b - a))
                 for a, b in zip(ccw, np.roll(ccw, -1, axis=0)) if np.hypot(*(b - a)) > 1e-12]
        assert g.distance_within(q, edges) == g.distance_inside(q, ring)
        assert g.distance_within(q, edges) == pytest.approx(min(sides), abs=1e-9)
