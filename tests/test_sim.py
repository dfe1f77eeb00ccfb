"""The simulation stage: the cell, the executor, the V+ interpreter and their verdicts."""

import copy
import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from archimedes import load_assembly
from archimedes.compiler.workcell import load_workcell
from archimedes.errors import InputError
from archimedes.optional import pybullet, quiet_stdout
from archimedes.resources import data_dir
from archimedes.sim import parse_program
from archimedes.sim.execute import correct
from archimedes.sim.shapes import convex_polygons
from archimedes.sim.vplus import Expr, Frame, cell_pose, trans

PATTERN_WHEEL_PARTS = ["base_disk", "top_disk", "pin_1", "pin_2", "pin_3", "pin_4", "arbor",
                       "cog_1", "cog_2", "cog_3", "cog_4", "wheel", "washer"]


@pytest.fixture(scope="module")
def wheel_run(tmp_path_factory):
    """``archimedes run pattern_wheel``: plan, compile, simulate with pictures."""
    from archimedes.cli import main

    out = tmp_path_factory.mktemp("wheel")
    assert main(["run", "pattern_wheel", "--budget", "5", "--out", str(out)]) == 0
    return out


def test_the_shipped_urdf_matches_the_kinematic_model():
    p = pybullet()
    with quiet_stdout():
        cid = p.connect(p.DIRECT)
    try:
        rid = p.loadURDF(str(data_dir("knowledge_base") / "scara.urdf"), useFixedBase=True, physicsClientId=cid)
        assert p.getNumJoints(rid, physicsClientId=cid) == 4
        robot = load_workcell().robot
        rng = np.random.default_rng(3)
        for _ in range(20):
            j = [rng.uniform(-100, 100), rng.uniform(-145, 145), rng.uniform(0, 200), rng.uniform(-180, 180)]
            for k, v in enumerate(j):
                p.resetJointState(rid, k, np.radians(v) if k != 2 else v / 1000, physicsClientId=cid)
            flange = np.array(p.getLinkState(rid, 3, computeForwardKinematics=True, physicsClientId=cid)[4]) * 1000
            assert flange == pytest.approx(robot.forward4(*j)[:3], abs=1e-4)   # pybullet works in float32
            for k, name in enumerate(("j1", "j2", "j3", "j4")):
                lo, hi = p.getJointInfo(rid, k, physicsClientId=cid)[8:10]
                scale = 1000 if name == "j3" else np.degrees(1)
                assert (lo * scale, hi * scale) == pytest.approx(robot.limits[name], abs=0.01)
    finally:
        p.disconnect(cid)


def test_the_compiled_sim_program_parses(wheel_run):
    prog = parse_program((wheel_run / "pattern_wheel.sim").read_text(), "pattern_wheel.sim")
    picked = [c.args["part"] for c in prog.commands if c.op == "PICK"]
    assert sorted(picked) == sorted(PATTERN_WHEEL_PARTS)
    assert sum(c.op == "WELD" for c in prog.commands) == 4
    assert sum(c.op == "GUARDED" for c in prog.commands) == 11      # every insertion and onsertion
    assert [c.args["n"] for c in prog.commands if c.op == "STEP"] == list(range(1, 9))
    fits = [c for c in prog.commands if c.op == "VISION_FIT"]
    assert fits and all(len(c.args["matrix"]) == 4 * c.args["n"] for c in fits)
    assert all(c.args["loc"] in prog.locations for c in prog.commands if "loc" in c.args)


@pytest.mark.parametrize("text, message", [
    ("LOCATION a 1 2 3 0\n", "must start with PROGRAM"),
    ("PROGRAM p\nBEGIN\nPICK x AT nowhere CLEAR 30\nEND p\n", "location 'nowhere' is not defined"),
    ("PROGRAM p\nBEGIN\nFLY away\nEND p\n", "not a sim command: FLY away"),
    ("PROGRAM p\nBEGIN\nEND q\n", "END q closes PROGRAM p"),
    ("PROGRAM p\nBEGIN\n", "no PROGRAM ... END"),
    ("PROGRAM p\nVISION_FIT a 2 ORIGIN 0 0 MATRIX 1,2,3\nBEGIN\nEND p\n", "has 3 numbers, not 4 x 2"),
])
def test_malformed_sim_programs_are_named(text, message):
    with pytest.raises(InputError, match=message):
        parse_program(text, "bad.sim")


# --- the pattern wheel in the cell ------------------------------------------------------

def _final(log):
    return log["final"]["parts"]


def test_the_pattern_wheel_assembles_from_the_sim_program(wheel_run):
    summary = json.loads((wheel_run / "summary.json").read_text())
    assert summary["simulation_ok"] is True and summary["simulation"].startswith("OK pattern_wheel (sim)")
    log = json.loads((wheel_run / "sim" / "log.json").read_text())
    assert log["ok"] and [s["status"] for s in log["steps"]] == ["ok"] * 8
    final = _final(log)
    assert sorted(final) == sorted(PATTERN_WHEEL_PARTS)
    assert all(v["position_mm"] <= 0.5 and v["angle_deg"] <= 2.0 for v in final.values())
    # every designed fit was entered, and the compliance had little to take up
    assert log["fits"]["engaged"] == log["fits"]["designed"] == 16
    lateral = sorted(c["lateral_mm"] for c in log["fits"]["corrections"])
    assert lateral[len(lateral) // 2] < 0.02 and lateral[-1] < load_workcell().data["compliance"]["capture_mm"]
    assert set(log["welds"]) == {"disk_weld"}
    # the vision fits corrected the parts that lay loose in the tray
    assert sum(a["action"] == "vision_fit" for s in log["steps"] for a in s["actions"]) == 7
    assert log["toppling_cross_check"]["disagreements"] == []


def test_the_simulation_writes_key_frames_and_an_animation(wheel_run):
    from PIL import Image

    frames = sorted(p.name for p in (wheel_run / "sim").glob("step_*.png"))
    assert frames == [f"step_{k:02d}.png" for k in range(1, 9)]
    gif = Image.open(wheel_run / "sim" / "assembly.gif")
    assert gif.n_frames > 50 and gif.size == (880, 300)
    # the last key frame shows the wheel (brass) at the station, in the close-up half
    img = np.asarray(Image.open(wheel_run / "sim" / "step_08.png").convert("RGB")).astype(int)
    close = img[20:, 360:]
    brass = (close[..., 0] > 170) & (close[..., 1] > 120) & (close[..., 2] < 110)
    assert brass.sum() > 2000


def test_the_pattern_wheel_assembles_from_the_vplus_program_too(wheel_run, run_cli, tmp_path):
    code, out, err = run_cli("simulate", wheel_run, "--program", "vplus", "--no-frames", "--out", tmp_path)
    assert code == 0, err + out
    assert out.startswith("OK pattern_wheel (vplus): 8 steps, 13 parts within 0.5 mm and 2 deg")
    log = json.loads((tmp_path / "log.json").read_text())
    assert log["program"] == "vplus"
    assert all(v["ok"] for v in _final(log).values())
    # the V+ program's own vision subroutine did the corrections: parts picked turned
    # are placed square (a sign error in vis.correct doubles the turn instead)
    assert max(v["angle_deg"] for v in _final(log).values()) < 2.0


def test_simulation_is_deterministic(wheel_run, run_cli, tmp_path):
    """A second run gives the same log and animation byte for byte. It runs without key
    frames: drawing happens in a world of its own, so pictures do not change the physics
    (the log is the main job's, which drew them), and a GIF asked for by name is written
    without the key frames (the same frames as the main job's GIF)."""
    bare = tmp_path / "bare"
    code, out, err = run_cli("simulate", wheel_run, "--no-frames", "--gif", bare / "a.gif", "--out", bare)
    assert code == 0, err
    assert (bare / "log.json").read_bytes() == (wheel_run / "sim" / "log.json").read_bytes()
    assert (bare / "a.gif").read_bytes() == (wheel_run / "sim" / "assembly.gif").read_bytes()
    assert not list(bare.glob("step_*.png")) and "(log.json, a.gif)" in out
    assert "step 8 of 8: onsert washer: ok" in err


def _reordered(wheel_run, tmp_path, order_of):
    """The wheel's plan in another order, as a hand edit that passes the plan's checks
    would give it: each step builds only on what is already in place (the physics, not
    the plan check, is to find the order wrong)."""
    plan = yaml.safe_load((wheel_run / "plan.yaml").read_text())
    steps = plan["steps"]
    order = order_of(steps)
    new = copy.deepcopy(plan)
    new["steps"] = [copy.deepcopy(steps[i]) for i in order]
    placed = set()
    for k, s in enumerate(new["steps"]):
        s["index"] = k
        s["base"] = [p for p in s["base"] if p in placed]
        placed.update(s["moving"])
    new["precedence"] = [[k, k + 1] for k in range(len(steps) - 1)]
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(new, sort_keys=True))
    (tmp_path / "nest_plate.stl").write_bytes((wheel_run / "nest_plate.stl").read_bytes())
    return path


def _reversed_welding_last(steps):
    """The parts in the reverse order; the weld last (a weld before its parts are in
    place is refused by the plan check, before any physics)."""
    welds = [i for i, s in enumerate(steps) if s["operator"] == "weld"]
    return [i for i in reversed(range(len(steps))) if i not in welds] + welds


def test_a_reversed_plan_fails_at_its_first_step(wheel_run, run_cli, tmp_path):
    plan = _reordered(wheel_run, tmp_path, _reversed_welding_last)
    code, out, err = run_cli("simulate", plan, "--no-frames")
    assert code == 4, err
    first = yaml.safe_load(plan.read_text())["steps"][0]
    assert out.startswith(f"FAIL pattern_wheel (sim): step 1 ({first['operator']} {first['moving'][0]}): "
                          f"{first['moving'][0]} ends ")
    log = json.loads((tmp_path / "sim" / "log.json").read_text())
    assert log["failed_step"] == 1 and log["steps"][0]["status"] == "failed"
    # the rules judged the first part as resting on the table; the physics saw it fall
    row = log["toppling_cross_check"]["disagreements"][0]
    assert row["step"] == 1 and row["rule"] == "stable" and row["physics"] in ("fell", "toppled")


def test_welding_after_the_wheel_fails_at_the_weld(wheel_run, run_cli, tmp_path):
    def wheel_first(steps):
        order = list(range(len(steps)))
        weld = next(i for i, s in enumerate(steps) if s["operator"] == "weld")
        wheel = next(i for i, s in enumerate(steps) if s["moving"] == ["wheel"])
        order.remove(weld)
        order.insert(order.index(wheel) + 1, weld)
        return order

    plan = _reordered(wheel_run, tmp_path, wheel_first)
    code, out, err = run_cli("simulate", plan, "--no-frames")
    assert code == 4, err
    assert "(weld base_disk top_disk): weld disk_weld spot 1: the beam is stopped by wheel" in out


def test_simulate_names_a_missing_run(run_cli, tmp_path):
    code, out, err = run_cli("simulate", tmp_path)
    assert code == 2 and "no plan.yaml in this directory" in err and len(err.strip().splitlines()) == 1


# --- pieces, the V+ subset -----------------------------------------------------------

def test_convex_pieces_of_a_region_with_holes_cover_it_exactly():
    from scipy.spatial import ConvexHull

    from archimedes.sim.shapes import CONVEX_TOL

    t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    outer = np.c_[np.cos(t), np.sin(t)] * 15
    holes = [(np.c_[np.cos(-t), np.sin(-t)] * 0.76 + c) for c in ([9, 0], [0, 9], [-9, 0], [0, -9])]

    def area(r):
        return 0.5 * float(np.dot(r[:, 0], np.roll(r[:, 1], -1)) - np.dot(np.roll(r[:, 0], -1), r[:, 1]))

    exact = convex_polygons([outer] + holes, tol=0.0)
    near = convex_polygons([outer] + holes)
    for pieces in (exact, near):      # a partition of the region, whatever the tolerance
        assert sum(area(p) for p in pieces) == pytest.approx(area(outer) + sum(area(h) for h in holes), rel=1e-12)
        assert len(pieces) < 4 * 48 * 2
    for p in exact:                   # every piece convex and counter-clockwise
        d = np.roll(p, -1, axis=0) - p
        assert np.all(d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0] > -1e-9)
    for p in near:                    # each hull adds at most CONVEX_TOL across its outline
        hull = ConvexHull(p)
        assert hull.volume - area(p) <= CONVEX_TOL * hull.area + 1e-12
    assert len(near) <= len(exact)


def test_the_pattern_wheel_assembles_from_the_rapid_module_too(wheel_run, run_cli, tmp_path):
    """The RAPID module through an interpreter of the controller's subset: its vision
    corrects copies of CONST picks, its guarded moves are Seat's SearchL, its grips are
    confirmed; every step ends at the design pose. With the vision's turn of the sense
    the module used to have, the first part it corrects ends 2.6 deg off."""
    import shutil

    code, out, err = run_cli("simulate", wheel_run, "--program", "rapid", "--no-frames", "--out", tmp_path / "ok")
    assert code == 0, err + out
    assert out.startswith("OK pattern_wheel (rapid): 8 steps, 13 parts within 0.5 mm and 2 deg")
    log = json.loads((tmp_path / "ok" / "log.json").read_text())
    assert log["program"] == "rapid" and all(v["ok"] for v in _final(log).values())
    assert sum(a["action"] == "camera" for s in log["steps"] for a in s["actions"]) == 7
    run = tmp_path / "run"
    shutil.copytree(wheel_run, run, ignore=shutil.ignore_patterns("sim*"))
    mod = run / "pattern_wheel.mod"
    mod.write_text(mod.read_text().replace("\\Rz:=-ATan2(", "\\Rz:=ATan2(", 1))
    code, out, err = run_cli("simulate", run, "--program", "rapid", "--no-frames", "--out", tmp_path / "bad")
    assert code == 4 and re.match(r"FAIL pattern_wheel \(rapid\): step 1 \(place base_disk\): base_disk ends "
                                  r"\S+ mm and 2\.\d deg from its design pose", out), out + err
    # a procedure the module does not define cannot be called, as the controller's loader says
    mod.write_text(mod.read_text().replace("PROC Confirm(", "PROC Confirmed(", 1))
    code, out, err = run_cli("simulate", run, "--program", "rapid", "--no-frames", "--out", tmp_path / "undefined")
    assert code == 2 and "Confirm is called, and the module defines no such procedure" in err, out + err
    # the camera loads a job in program mode only, as Integrated Vision does
    mod.write_text(mod.read_text().replace("PROC Confirmed(", "PROC Confirm(", 1)
                   .replace("    CamSetProgramMode camVision;\n", "", 1))
    code, out, err = run_cli("simulate", run, "--program", "rapid", "--no-frames", "--out", tmp_path / "mode")
    assert code != 0 and "ERR_CAM_NO_PROGMODE" in out + err, out + err


def _no_breaks(text):
    return "\n".join(x for x in text.splitlines() if x.strip() != "BREAK") + "\n"


@pytest.mark.parametrize("unsynchronise,why", [
    # the program as it was before BREAKs: the changer locks as the flange starts down
    (_no_breaks, "the flange is 60.0 mm from the vacuum's rack slot, leant 0.0 deg, when the changer locks"),
    # one BREAK less: the vacuum comes on as the tool starts down to the part
    (lambda t: t.replace("    MOVES pick.base_disk\n    BREAK\n", "    MOVES pick.base_disk\n", 1),
     "the vacuum closes on nothing at (267.8, 268.3, 31.2)"),      # 30 mm over the part (vision-corrected)
])
def test_vplus_without_its_breaks_fails_as_the_controller_would(wheel_run, run_cli, tmp_path, unsynchronise, why):
    """V+ runs the instructions after a motion as it starts: the interpreter does too, so
    a signal that does not wait for its motion with a BREAK acts on the way there."""
    import shutil

    run = tmp_path / "run"
    shutil.copytree(wheel_run, run, ignore=shutil.ignore_patterns("sim*"))
    v2 = run / "pattern_wheel.v2"
    v2.write_text(unsynchronise(v2.read_text()))
    code, out, err = run_cli("simulate", run, "--program", "vplus", "--no-frames", "--out", tmp_path / "sim")
    assert code != 0 and f"FAIL pattern_wheel (vplus): step 1 (place base_disk): {why}" in out, out + err


def test_vplus_expressions_and_arrays():
    env = Frame("t.v2", {})
    env.array("q")[(0,)] = 2.0
    env.array("q")[(1,)] = 3.0
    env.array("fit")[(1, 1)] = 0.5
    assert Expr("-2+3*4/(1+1)", env, "t").value() == pytest.approx(4.0)
    assert Expr("q[0]*fit[1,1]+LAST(q[])", env, "t").value() == pytest.approx(2.0)
    assert Expr("ATAN2(1, 1)", env, "t").value() == pytest.approx(45.0)
    with pytest.raises(InputError, match="not in the subset"):
        Expr("SQRT(4)", env, "t").value()
    # an element never given a value stops the program, as on the controller; an AUTO
    # array has the size it is declared with
    with pytest.raises(InputError, match=r"q\[5\] has no value"):
        Expr("q[5]", env, "t").value()
    env.auto("REAL k, p[4]")
    env.assign("p", (3,), 1.0)
    with pytest.raises(InputError, match=r"outside the array's declared size \[4\]"):
        env.assign("p", (4,), 1.0)
    with pytest.raises(InputError, match="needs its size"):
        env.auto("q[]")


def test_vplus_locations_point_the_tool_down_turned_the_cell_way():
    # TRANS(x, y, z, 0, 180, r) is the tool down, turned by -r about the cell's z
    assert cell_pose(trans(1, 2, 3, 0, 180, 0)) == pytest.approx((1, 2, 3, 0, 0, 0))
    assert cell_pose(trans(1, 2, 3, 0, 180, -30))[3] == pytest.approx(30)
    # a leant tool: the target's location hook and the interpreter agree on the angles
    from archimedes.compiler.skeleton import registry

    f = registry()["vplus"].location(1.0, 2.0, 3.0, 10.0, 45.0, 30.0)
    pose = cell_pose(trans(1, 2, 3, float(f["ya"]), float(f["pb"]), float(f["roll"])))
    assert pose == pytest.approx((1, 2, 3, 10, 45, 30), abs=1e-9)
    # which the SCARA cannot do: its tool points only straight down
    with pytest.raises(ValueError, match="straight down"):
        load_workcell().robot.solve(cell_pose(trans(450, 0, 50, 0, 90, 0)), 120.0, (0, 0, 0, 0))


def test_the_vision_correction_matches_the_compile_time_fit():
    from archimedes.compiler.vision import precompute

    feats = np.array([[1.0, 0], [0, 1], [-1, 0], [0, -1], [0.7, 0.7]])
    fit = precompute("p", feats)
    th = math.radians(1.5)
    r = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    q = (fit.nominal @ r.T + [0.3, -0.2]).reshape(-1)
    x, y, z, yaw = correct((10.0, 20.0, 5.0, 0.0), fit.matrix, q)
    assert (x, y, z, yaw) == pytest.approx((10.3, 19.8, 5.0, 1.5), abs=1e-9)


def test_a_shape_that_is_no_stack_of_prisms_goes_to_vhacd_and_keeps_its_hole(tmp_path, monkeypatch):
    import trimesh
    from scipy.spatial import Delaunay

    from archimedes.model.csg import arrays_to_manifold
    from archimedes.sim import shapes
    from archimedes.sim.shapes import convex_pieces

    ring = trimesh.creation.torus(10, 3)
    v, f = np.asarray(ring.vertices), np.asarray(ring.faces)
    pieces = convex_pieces(v, f, np.zeros(3), arrays_to_manifold(v, f), tmp_path)
    assert pieces.method == "vhacd" and len(pieces.hulls) >= 4
    centre = np.zeros((1, 3))               # the middle of the hole is in no piece
    assert all(Delaunay(h).find_simplex(centre)[0] < 0 for h in pieces.hulls)

    # the same mesh again: V-HACD's pieces come from the cache, bit for bit; one
    # vertex moved is another mesh, and runs V-HACD
    class Ran(Exception):
        pass

    class NoVhacd:
        def vhacd(self, *args, **kwargs):
            raise Ran

    monkeypatch.setattr(shapes, "pybullet", NoVhacd)
    again = convex_pieces(v, f, np.zeros(3), arrays_to_manifold(v, f), tmp_path)
    assert len(again.hulls) == len(pieces.hulls)
    assert all(np.array_equal(a, b) for a, b in zip(again.hulls, pieces.hulls))
    moved = v.copy()
    moved[0, 2] += 0.01
    with pytest.raises(Ran):
        convex_pieces(moved, f, np.zeros(3), arrays_to_manifold(moved, f), tmp_path)


def test_a_real_socket_is_cut_in_slabs_at_its_slots_floor(tmp_path):
    """00014's hook rests on the floor of its socket's slots (z 13.589). No piece of the
    socket reaches across that level (a V-HACD hull across it stood 0.4 mm proud of the
    floor and propped the hook), one tops at it, and none leaves the socket's hull."""
    import manifold3d as mf

    from archimedes.sim.shapes import convex_pieces

    socket = load_assembly(str(data_dir("parts_library") / "automate_00014")).parts["socket"]
    pieces = convex_pieces(socket.design_vertices, socket.faces, np.zeros(3), socket.solid, tmp_path)
    assert pieces.method == "slabs"
    floor = 13.589
    assert all(h[:, 2].max() <= floor + 1e-3 or h[:, 2].min() >= floor - 1e-3 for h in pieces.hulls)
    assert any(abs(h[:, 2].max() - floor) < 1e-3 for h in pieces.hulls)
    hull = socket.solid.hull()
    assert all((mf.Manifold.hull_points(h.tolist()) - hull).volume() < 1e-3 for h in pieces.hulls)


def test_a_cradle_with_a_seat_is_decomposed_exactly_as_a_terrain(tmp_path):
    import manifold3d as mf

    from archimedes.model.csg import arrays_to_manifold
    from archimedes.planner.fixtures import design_cradle
    from archimedes.sim.shapes import convex_pieces

    asm = load_assembly(str(Path(__file__).parent / "data" / "realcad" / "00768.glb"))
    cradle = design_cradle(asm, "socket", (0.0, 0.0, 1.0), 0.0)
    solid = arrays_to_manifold(cradle.vertices, cradle.faces)
    pieces = convex_pieces(cradle.vertices, cradle.faces, np.zeros(3), solid, tmp_path, others=None, exact_holes=True)
    assert pieces.method == "terrain"
    union = mf.Manifold.batch_boolean([mf.Manifold.hull_points(h.tolist()) for h in pieces.hulls], mf.OpType.Add)
    assert (union - solid).volume() < 1e-3 and (solid - union).volume() < 1e-3


def test_a_flat_piece_is_dropped_not_handed_to_qhull():
    """A decomposition's flat sliver (a real CAD tray once crashed Qhull with QH6154)."""
    from scipy.spatial import ConvexHull

    from archimedes.sim.shapes import Pieces

    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0.5, 0.5, 0]], float)
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    pieces = Pieces((flat, cube, flat[:3]), "vhacd")
    assert len(pieces.hulls) == 1 and ConvexHull(pieces.hulls[0]).volume == pytest.approx(1.0)


def test_the_gearbox_assembles_from_its_vplus_program_with_the_work_turned():
    """The gearbox's plan places the housing -x up for the shafts and turns it x up for
    the rest, onto a nest of that orientation. The V+ program selects the flipper's
    program on its program outputs, starts it and waits for its done input; the
    interpreter turns the work only on that, the other orientation's nest is stowed, and
    every step ends at the design pose. The housing's opening is the cover's fit hole;
    it is not filled for the sim, since the bearings and gears are in there too."""
    import archimedes

    asm = load_assembly("gearbox")
    program = archimedes.compile_plan(archimedes.plan_assembly(asm), asm)
    text = program.texts["vplus"]
    turn = re.search(r"    MOVE (flip\.\w+)\n    BREAK\n    BITS 11, 3 = 1\n    SIGNAL 7\n"
                     r'    CALL io.confirm\(1007, 30, "step (\d+): the flipper turned the work"\)\n    SIGNAL -7\n', text)
    assert turn and len(re.findall("BITS 11, 3 =", text)) == 1
    assert "BITS 11, 3 = 2" not in text
    with quiet_stdout():
        result = archimedes.simulate_program(program, target="vplus", frames=False)
    assert result.ok, result.verdict
    log = result.log
    turns = [a for s in log["steps"] for a in s["actions"] if a["action"] == "invert"]
    assert [(a["up"], a["parts"]) for a in turns] == [([1.0, 0.0, 0.0], ["housing", "input_shaft", "output_shaft"])]
    final = _final(log)
    assert len(final) == 8 and all(v["position_mm"] <= 0.5 and v["angle_deg"] <= 2.0 for v in final.values())
    # a program that waits on the flipper without starting it stops when its wait times out
    stuck = text.replace("    SIGNAL 7\n    CALL io.confirm(1007,", "    CALL io.confirm(1007,", 1)
    with quiet_stdout():
        result = archimedes.simulate_program(dataclasses.replace(program, texts={**program.texts, "vplus": stuck}),
                                             target="vplus", frames=False)
    assert not result.ok and result.verdict.endswith(
        f"the program halted at gearbox.v2:{stuck.splitlines().index('        HALT') + 1}: "
        f"not confirmed: step {turn.group(2)}: the flipper turned the work")
