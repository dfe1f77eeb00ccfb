"""Compiler cores: the SCARA's reach, the precomputed vision fit, the PERT schedule."""

import math
import re
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from archimedes.compiler.pert import parts_needed_by, schedule
from archimedes.compiler.vision import features_of, precompute, solve
from archimedes.compiler.workcell import load_workcell
from archimedes.model import load_assembly


@pytest.fixture(scope="module")
def robot():
    return load_workcell().robot


@settings(max_examples=60, deadline=None)
@given(j1=st.floats(-100, 100), j2=st.floats(-145, 145), j3=st.floats(0, 200), yaw=st.floats(-170, 170))
def test_inverse_kinematics_inverts_forward(robot, j1, j2, j3, yaw):
    if abs(j2) < 2:            # the elbow straight: a singular point
        return
    x, y, z, _ = robot.forward4(j1, j2, j3, 0.0, tcp=120.0)
    sol = robot.inverse(x, y, z, yaw, tcp=120.0, lefty=j2 > 0)
    back = robot.forward4(*sol, tcp=120.0)
    assert back[:3] == pytest.approx([x, y, z], abs=1e-6)
    assert (back[3] - yaw + 180) % 360 - 180 == pytest.approx(0.0, abs=1e-6)


def test_reach_limits_are_named(robot):
    assert robot.reaches(450.0, 0.0, 0.0, tcp=120.0)
    with pytest.raises(ValueError, match="outside the reach 50 to 800 mm"):
        robot.inverse(900.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="joint j3"):
        robot.inverse(450.0, 0.0, -150.0, tcp=120.0)       # below the quill's stroke
    assert robot.dexterity(450.0, 0.0) > robot.dexterity(795.0, 0.0) > 0


def test_vision_fit_recovers_a_pose_offset_from_noisy_points():
    """Stated tolerance: with 0.02 mm (1 sigma) of feature noise on a 30 mm disk's eight
    outline points, the offset comes back within 0.03 mm and 0.15 degrees."""
    asm = load_assembly("pattern_wheel")
    feats = features_of(asm.parts["base_disk"])
    fit = precompute("base_disk", feats)
    rng = np.random.default_rng(7)
    for dx, dy, dth in [(1.3, -0.7, 2.5), (-4.0, 2.0, -12.0), (0.0, 0.0, 90.0)]:
        t = math.radians(dth)
        rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        moved = (feats - fit.origin) @ rot.T + fit.origin + [dx, dy]
        got = solve(fit, moved + rng.normal(0, 0.02, moved.shape))
        assert got["dx"] == pytest.approx(dx, abs=0.03) and got["dy"] == pytest.approx(dy, abs=0.03)
        assert got["dtheta_deg"] == pytest.approx(dth, abs=0.15)
        assert got["scale"] == pytest.approx(1.0, abs=2e-3)
    assert fit.matrix.shape == (4, 2 * len(feats))             # one multiply at run time


def test_vision_needs_features_that_fix_the_pose():
    with pytest.raises(ValueError, match="at least two features"):
        precompute("p", [[0.0, 0.0]])


def test_pert_critical_path_and_slack_by_hand():
    """A: 3 s; B: 2 s after A; C: 4 s after A; D: 1 s after B and C.
    By hand: ES A0 B3 C3 D7; makespan 8; slack B 2, others 0; critical path A-C-D."""
    s = schedule({0: 3.0, 1: 2.0, 2: 4.0, 3: 1.0}, [(0, 1), (0, 2), (1, 3), (2, 3)])
    assert s.earliest_start == {0: 0.0, 1: 3.0, 2: 3.0, 3: 7.0}
    assert s.makespan == 8.0
    assert s.latest_start == {0: 0.0, 1: 5.0, 2: 3.0, 3: 7.0}
    assert [s.slack(t) for t in range(4)] == [0.0, 2.0, 0.0, 0.0]
    assert s.critical_path == [0, 2, 3]
    needed = parts_needed_by([SimpleNamespace(index=1, moving=("pin",)), SimpleNamespace(index=2, moving=("cog",))], s)
    assert needed == {"pin": 5.0, "cog": 3.0}


def test_pert_refuses_a_cycle():
    with pytest.raises(ValueError, match="cycle"):
        schedule({0: 1.0, 1: 1.0}, [(0, 1), (1, 0)])


def test_bad_workcell_files_are_named(tmp_path):
    from archimedes.errors import InputError

    bad = tmp_path / "cell.yaml"
    bad.write_text("workcell:\n  robot: {link_1: 425, link_2: 375, flange_height: 300, joints: {j1: [10, -10]}}\n"
                   "  tools: {}\n  assembly_station: [450, 0, 0]\n  tray: {}\n")
    with pytest.raises(InputError, match="missing key 'j2'|limits must be"):
        load_workcell(bad)


@pytest.mark.parametrize("section, bad, message", [
    ("force_sensor", "force_sensor: {guard_threshold_n: 5.0, search_speed_mm_s: fast}", "search_speed_mm_s must be a number"),
    ("force_sensor", "force_sensor: {guard_threshold_n: 5.0, search_speed_mm_s: 10.0, press_di: 1002}",
     "press_threshold_n and press_di go together"),
    ("simulation", "simulation: {tolerance_mm: -1}", "tolerance_mm must be a number from"),
    ("flipper", "flipper: {position: [300, -300, 150], io: 7, done_io: 7, program_io: 11, program_bits: 3}",
     "done_io must be a whole number from 1001"),
    ("flipper", "flipper: {position: [300, -300, 150], io: 12, done_io: 1007, program_io: 11, program_bits: 3}",
     "start output is one of its program outputs"),
    ("flipper", "flipper: {position: [300, -300], io: 7, done_io: 1007, program_io: 11, program_bits: 3}",
     r"position must be \[x, y, z\]"),
])
def test_bad_workcell_numbers_are_named(tmp_path, section, bad, message):
    import re

    from archimedes.errors import InputError
    from archimedes.resources import data_dir

    text = (data_dir("knowledge_base") / "workcell.yaml").read_text()
    # the section as one flow mapping, replaced by the bad one
    start = text.index(f"  {section}:")
    after = re.search(r"\n  [a-z_]+:", text[start + 3:])
    end = after.start() + start + 3 if after else len(text.rstrip("\n"))
    cell = tmp_path / "cell.yaml"
    cell.write_text(text[:start] + "  " + bad + text[end:])
    with pytest.raises(InputError, match=message):
        load_workcell(cell)


# --- compiling the pattern wheel -------------------------------------------------------

import json as _json

from archimedes.compiler.compile import compile_plan
from archimedes.compiler.skeleton import registry, render
from archimedes.expert import load_params
from archimedes.modeler import ManifoldModeler
from archimedes.planner import plan_assembly

check_vplus = registry()["vplus"].check          # each target's own syntax check
check_rapid = registry()["rapid"].check

ACTIONS = ["header", "locations", "begin", "end", "place", "insert", "onsert", "multi-insert",
           "multi-onsert", "weld", "join", "tool_change", "vision", "invert"]


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    asm = load_assembly("pattern_wheel")
    params = load_params()
    plan = plan_assembly(asm, params, budget=20)
    out = tmp_path_factory.mktemp("wheel")
    result = compile_plan(plan, asm, ManifoldModeler(asm), load_workcell(), params,
                          ["vplus", "rapid", "sim", "pert"], out)
    return asm, plan, out, result


def test_the_pattern_wheel_compiles_to_every_target(compiled):
    asm, plan, out, result = compiled
    assert set(result["targets"]) == {"vplus", "rapid", "sim", "pert"}
    for files in result["targets"].values():
        for f in files:
            assert (out / f).stat().st_size > 0 if not str(f).startswith("/") else __import__("os").path.getsize(f) > 0


def test_generated_programs_pass_the_syntax_check(compiled):
    _, _, out, _ = compiled
    errors, vlocs = check_vplus((out / "pattern_wheel.v2").read_text())
    assert errors == [] and len(vlocs) > 20
    errors, rlocs = check_rapid((out / "pattern_wheel.mod").read_text())
    assert errors == [] and set(n.replace(".", "_") for n in vlocs) == set(rlocs)


@pytest.mark.parametrize("target, ext", [("vplus", "v2"), ("rapid", "mod")])
def test_the_skeletons_use_exactly_the_statements_their_reference_lists(compiled, two_handed, target, ext):
    """reference.yaml lists the statements the skeletons emit, in the manual's forms:
    every line of the wheel's and the two-handed assembly's programs (between them every
    skeleton, the vision helper, the flipper and the join) takes one of its forms, and
    every statement and function it lists is used."""
    t = registry()[target]
    ref = t.reference
    used, functions = set(), set()
    for out, name in ((compiled[2], "pattern_wheel"), (two_handed[2], "two_handed")):
        for line in (out / f"{name}.{ext}").read_text().splitlines():
            line = line.strip()
            if not line or line.startswith(t.comment):
                continue
            kind = ref.statement_of(line)
            assert kind is not None, f"{name}.{ext}: {line}"
            assert ref._statement_of(line) == kind        # a line's shape is judged as the line itself
            used.add(kind)
            functions |= {f for f in ref.functions if re.search(rf"(?<![\w.$]){re.escape(f)}\(", line, re.I)}
    assert used == set(ref.statements)
    assert functions == set(ref.functions)


# lines in the manuals' own forms, and lines a controller refuses (an argument too many or
# too few, a missing zone or separator, a function called wrongly, an unsized AUTO array)
TAKEN = {"vplus": ["SIGNAL 1, -2, 3", "SPEED 50, 30 ALWAYS", "SPEED 20 MMPS", "REACTI 1001, alarm, 10",
                   "APPRO pick.pin_1, 30.0", "MOVES place.pin_1", "DEPARTS -4.2", "TOOL NULL",
                   "SET loc = SHIFT(loc BY p[2], p[3], 0):RZ(-ATAN2(p[1], p[0]))", "WAIT SIG(1011) OR TIMER(1) > 2",
                   "AUTO REAL k, q[64]", "VLOCATE (1, 2) $name, feat", "VPICTURE (1)", "BITS 11, 3 = 1",
                   ".PROGRAM vis.correct(fit[,], loc, $part, n)", 'TYPE "vision: ", $name, " not located"',
                   "CALL io.confirm(1011, 2, $msg)", "FOR k = 0 TO 2*n-1", "q[2*k-1] = DY(feat)"],
         "rapid": ["MoveL p10, v1000, z30, tool2;", "MoveJ Offs(p1,0,0,60), v500, z10, tool0 \\WObj:=wobj1;",
                   "SearchL \\Stop, di1, sp, p10, v100, probe;", "WaitDI di4, 1 \\MaxTime:=5 \\TimeFlag:=flag1;",
                   "CamGetResult mycamera, mycameratarget \\MaxTime:=5;", "WaitRob \\InPos;", "WaitTime 0.4;",
                   "CONST robtarget p1 := [[1,2,3],[0,1,0,0],[0,-1,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];",
                   "seen := RelTool(Offs(nominal, p{3}, p{4}, 0), 0, 0, 0 \\Rz:=-ATan2(p{2}, p{1}));",
                   'IF ct.name <> part + ".f" + NumToStr(i, 0) THEN', "FOR r FROM 1 TO 4 DO", "RAISE;",
                   'Confirm di1011, 1, 2, "step 3: pin_1 held";', "PROC Seat(robtarget seat, VAR signaldi stop)",
                   f"CONST robtarget p{'1' * 31} := [[1,2,3],[0,1,0,0],[0,-1,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];",
                   "VAR num q{64};"]}
REFUSED = {"vplus": ["SIGNAL", "MOVES a, b", "APPRO loc", "DEPART", "TOOL TRANS(0, 0, 110, 0, 0)",
                     "AUTO k, q[]", "DELAY", "VLOCATE (1, 2) $name", "IF NOT SIG(1) ", "FOR k = 1 n",
                     "SET loc = SHIFT(loc BY 1, 2)", "WAIT SIG(1) OR", "TIMER 1", "SPEED 50 ALWAYS MMPS",
                     "CALL io.confirm", "x = ", "MOVESloc", "BITS 11 = 1", "AUTO REAL k, q[6.4]", "AUTO REAL _k",
                     "MOVES _place.pin_1"],
           "rapid": ["MoveL p10, v100, tool0;", "MoveL p10, v100, fine, tool0", "SetDO do1;",
                     "WaitDI di1, 1 \\MaxTime=2;", "CamGetResult camVision;", "seen := RelTool(p, 0, 0);",
                     "MoveJ Offs(p,0,0), v100, z10, tool0;", "MoveL p10, v100, fine, tool0, tool1;",
                     "SearchL \\Stop, di1, p10, v100, probe;", "WaitRob;", "IF a THEN;", "x := ;",
                     "FOR r FROM 1 TO 4", "TPWrite \\Num:=3;", "VAR num q{6.4};", "VAR num q{6e4};",
                     # a name one past RAPID's 32 characters, one that begins with no letter
                     f"CONST robtarget p{'1' * 32} := [[1,2,3],[0,1,0,0],[0,-1,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];",
                     "CONST robtarget _p1 := [[1,2,3],[0,1,0,0],[0,-1,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];",
                     "MoveL _p10, v1000, z30, tool2;", "x := _y + 1;"]}


@pytest.mark.parametrize("target", ["vplus", "rapid"])
def test_the_reference_forms_take_the_manuals_lines_and_refuse_the_controllers_errors(target):
    ref = registry()[target].reference
    for judge in (ref.statement_of, ref._statement_of):        # by the line's shape, and as it stands
        assert [line for line in TAKEN[target] if judge(line) is None] == []
        assert [line for line in REFUSED[target] if judge(line) is not None] == []


def test_a_broken_reference_file_is_named(tmp_path):
    from archimedes.compiler.reference import load
    from archimedes.errors import InputError

    (tmp_path / "reference.yaml").write_text("language: X\nmanual: m\nstatements:\n  move: 'MOVE [location'\n")
    with pytest.raises(InputError, match=r"reference.yaml.*'move': an unclosed '\['"):
        load(tmp_path)
    (tmp_path / "reference.yaml").write_text("language: X\nmanual: m\nstatements:\n  signal: 'SIGNAL a, ..., b'\n")
    with pytest.raises(InputError, match=r"'signal': '\.\.\.' must stand as 'x, \.\.\., x'"):
        load(tmp_path)


def test_a_program_that_fails_its_syntax_check_is_not_written(compiled, tmp_path):
    """A skeleton edited into what the controller refuses (a MoveL without its zone) stops
    the compile, naming the target and the line, and leaves no program behind."""
    import shutil

    from archimedes.errors import InputError

    asm, plan, _, _ = compiled
    folder = tmp_path / "targets" / "rapid_edited"
    shutil.copytree(registry()["rapid"].folder, folder)
    (folder / "target.yaml").write_text((folder / "target.yaml").read_text().replace("name: rapid", "name: rapid_edited"))
    place = folder / "place.tmpl"
    place.write_text(re.sub(r"(MoveL \{\{place\}\}, v\d+), fine,", r"\1,", place.read_text(), count=1))
    assert place.read_text() != (registry()["rapid"].folder / "place.tmpl").read_text()
    with pytest.raises(InputError, match=r"rapid_edited program fails its syntax check: line \d+: takes none of the "
                                         r"RAPID reference forms .*MoveL") as err:
        compile_plan(plan, asm, ManifoldModeler(asm), load_workcell(), load_params(), ["rapid_edited"],
                     tmp_path / "out", [tmp_path / "targets"])
    assert "rapid_edited" in str(err.value) and not (tmp_path / "out" / "pattern_wheel.mod").exists()


def test_the_syntax_check_can_fail():
    bad = ".PROGRAM x()\n    MOVES nowhere\n    FLY away\n"
    errors, _ = check_vplus(bad)
    assert any("used before it is set" in e for e in errors)
    assert any("not in the V+ subset: FLY away" in e for e in errors)
    assert any("no .END" in e for e in errors)
    errors, _ = check_rapid("MODULE m\nPROC main()\n    MoveL p1, v100, fine, tool0;\nENDPROC\n")
    assert any("robtarget 'p1'" in e for e in errors) and any("not closed" in e for e in errors)


def test_every_location_is_reachable_by_the_robot(compiled):
    _, _, out, result = compiled
    comp = result["compilation"]
    robot, tcp = comp.robot, comp.tcp
    for text, check, target in ((out / "pattern_wheel.v2", check_vplus, "vplus"),
                                (out / "pattern_wheel.mod", check_rapid, "rapid")):
        _, locs = check(text.read_text())
        tools = comp.location_tools[target]
        for name, values in locs.items():
            x, y, z = values[:3]
            t = tcp.get(tools.get(name) or "", 0.0)
            assert robot.reaches(x, y, z, 0.0, t), (target, name, values)


def test_the_v_plus_program_reads_like_a_programmers(compiled):
    _, plan, out, _ = compiled
    text = (out / "pattern_wheel.v2").read_text()
    lines = text.splitlines()
    assert lines[0] == ".PROGRAM pattern_wheel()"
    assert "assembly pattern_wheel" in lines[1] and "archimedes.plan/2" in lines[1]
    for s in plan.steps:
        assert f"; --- step {s.index + 1}: {s.operator}" in text
    # every location set is used by a motion, and nothing is repeated idly
    _, locs = check_vplus(text)
    for name in locs:
        assert f"APPRO {name}," in text or f"MOVES {name}" in text or f"MOVE {name}\n" in text, name
    assert "\n\n\n" not in text
    assert "VPICTURE (1)" in text and "VLOCATE (1, 2) $name, feat" in text and "IF NOT VFEATURE(1) THEN" in text
    assert 'CALL vis.correct(fit_base_disk[,], pick.base_disk, "base_disk", 8)' in text
    assert "REACTI 1001" in text and "TOOL TRANS(0, 0, 160, 0, 0, 0)" in text
    # starts and ends at home, every tool released; the first rack approach with no tool
    body = lines[:lines.index(".END")]
    assert body.index("    TOOL NULL") < body.index("    APPRO rack.vacuum, 60")
    assert body.count("    MOVE home.cell") == 2 and body[-5:] == [
        "    SIGNAL -1, 2, -3, 4, -5", "    TOOL NULL", "    MOVE home.cell", "    BREAK",
        '    TYPE "pattern_wheel: assembly complete"']
    # every grip, release and tool lock is confirmed on the cell's input, or the program stops
    assert text.count('CALL io.confirm(1013, 2, "step 1: base_disk held")') == 1
    changes = text.count("; --- tool change:")
    assert changes >= 3 and text.count("CALL io.confirm(1016, 2,") == changes
    assert text.count("CALL io.confirm(-1016, 2,") == changes - 1          # the first takes a tool, drops none
    assert ".PROGRAM io.confirm(sig, secs, $what)" in text and ".PROGRAM vis.correct(fit[,], loc, $part, n)" in text


def test_v_plus_signals_wait_for_their_motions(compiled):
    """V+ forward-processes: what follows a motion runs as it starts. Every signal, dwell,
    wait and picture of the program comes after a BREAK; the check finds each one that
    does not, and every CALL of a program the file does not define."""
    _, _, out, _ = compiled
    text = (out / "pattern_wheel.v2").read_text()
    assert check_vplus(text)[0] == []
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.split(" ")[4:5] and line.split()[0] in ("SIGNAL", "DELAY", "VPICTURE", "WAIT"):
            before = next(x.strip() for x in reversed(lines[:i]) if not x.strip().startswith(";"))
            assert before.split()[0] not in ("MOVE", "MOVES", "APPRO", "APPROS", "DEPART", "DEPARTS"), (i, line)
    unsynchronised = "\n".join(x for x in lines if x.strip() != "BREAK") + "\n"
    errors = check_vplus(unsynchronised)[0]
    assert len(errors) > 40 and all("with no BREAK: it would run as that motion starts" in e for e in errors)
    errors = check_vplus(text.replace("CALL io.confirm(1013, 2,", "CALL io.confirmed(1013, 2,", 1)
                         .replace('"step 8: washer held")', '"step 8: washer held", 3)'))[0]
    assert any("CALL of io.confirmed, which the file does not define" in e for e in errors)
    assert any("CALL of io.confirm with 4 arguments; it takes 3" in e for e in errors)
    # a variable nothing gives a value (a controller stops on it: "undefined value")
    line = next(no for no, x in enumerate(lines, 1) if x.strip() == "p[r] = p[r]+fit[r,k]*q[k]")
    errors = check_vplus(text.replace("p[r] = p[r]+fit[r,k]*q[k]", "p[r] = p[r]+fit[r,kk]*q[k]"))[0]
    assert errors == [f"{line}: 'kk' is used, and nothing in the file gives it a value"]


def test_the_rapid_module_reads_like_an_abb_programmers(compiled):
    """Every procedure it calls is defined in it; transfers are MoveJ, from and back to
    home; I/O follows fine points and is confirmed on the cell's inputs; a guarded move
    handles the search that ends without a hit and stops a part that ends short; the
    vision corrects a copy of a CONST pick; robconfs name the arm's configuration."""
    _, plan, out, _ = compiled
    text = (out / "pattern_wheel.mod").read_text()
    assert check_rapid(text)[0] == []
    main = [x for x in text[text.index("PROC main()"):text.index("ENDPROC")].splitlines() if x.strip()]
    assert main[1] == "    MoveJ home_cell, v1000, fine, tool0;" and main[-2] == main[1]
    assert "PERS robtarget" not in text
    confs = re.findall(r"^  CONST robtarget \w+ := \[\[.*\],\[.*\],\[(-?\d+),(-?\d+),0,([01])\]", text, re.M)
    assert len(confs) > 20 and len(set(confs)) > 1
    for i, line in enumerate(main):
        if line.startswith(("    SetDO do1,", "    SetDO do3,", "    SetDO do5,", "    SetDO do6,")):
            before = next(x for x in reversed(main[:i]) if x.startswith(("    Move", "    Seat", "    SetDO", "    WaitRob")))
            assert ", fine, " in before or before.startswith(("    Seat", "    SetDO", "    WaitRob \\InPos;")), (i, line)
    guarded = sum(len(s.moving) for s in plan.steps if s.operator in ("insert", "onsert", "multi-insert",
                                                                      "multi-onsert"))
    assert sum(line.startswith("    Seat place_") for line in main) == guarded
    assert "IF ERRNO = ERR_WHLSEARCH THEN" in text and "Distance(hit.trans, seat.trans) > 0.5" in text
    assert 'VisCorrect "base_disk", 8, fit_base_disk, pick_base_disk, seen_base_disk;' in text
    assert "    MoveL seen_base_disk, v200, fine, t_vacuum;" in main
    assert "robtarget nominal, INOUT robtarget seen)" in text and "seen := RelTool(Offs(nominal," in text
    held = [line for line in main if re.match(r"    Confirm di10(11|13), 1, 2, ", line)]
    assert len(held) == sum(len(s.moving) for s in plan.steps if s.operator != "weld")
    # the controller's loader: an undefined procedure, or one called with the wrong count
    errors = check_rapid(text.replace("PROC Confirm(", "PROC Confirmed(", 1))[0]
    assert errors and all("confirm is called, and the module defines no such procedure" in e for e in errors)
    errors = check_rapid(text.replace('"step 1: base_disk held";', '"step 1: base_disk held", 3;', 1))[0]
    line = next(no for no, x in enumerate(text.splitlines(), 1) if "step 1: base_disk held" in x)
    assert errors == [f"{line}: confirm is called with 5 arguments; it takes 4"]
    # data that neither the routine nor the module declares
    line = next(no for no, x in enumerate(text.splitlines(), 1) if x.strip() == "hit := seat;")
    assert check_rapid(text.replace("hit := seat;", "hit := seet;"))[0] == [
        f"{line}: 'seet' is used, and neither the routine nor the module declares it"]
    # the module as it was: a vision driver it never defined
    errors = check_rapid(text.replace("    n := 2 * count;", "    VisFeatures part, q, n;", 1))[0]
    assert any("visfeatures is called, and the module defines no such procedure" in e for e in errors)


def test_rapidchecker_finds_the_module_well_formed(compiled, tmp_path):
    """A second opinion on the RAPID output: rapidchecker (PyPI; AGPL, so run as a
    program by the tests and never imported), its grammar and ABB's layout."""
    import subprocess
    import sys

    pytest.importorskip("rapidchecker")
    _, _, out, _ = compiled
    (tmp_path / "pattern_wheel.mod").write_text((out / "pattern_wheel.mod").read_text())
    run = subprocess.run([sys.executable, "-m", "rapidchecker", "pattern_wheel.mod"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "No RAPID format errors found" in run.stdout, run.stdout + run.stderr
    # and it can fail: the module before this layout (declarations at the margin)
    text = "\n".join(x[2:] if x.startswith("  CONST robtarget") else x
                     for x in (out / "pattern_wheel.mod").read_text().splitlines()) + "\n"
    (tmp_path / "old.mod").write_text(text)
    run = subprocess.run([sys.executable, "-m", "rapidchecker", "old.mod"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert "Bad indentation" in run.stdout, run.stdout + run.stderr


def test_v_plus_and_rapid_turn_a_vision_correction_the_same_way(compiled):
    """The same fit output (a, b, tx, ty) through the last line of V+'s ``vis.correct``
    and of RAPID's ``VisCorrect``, as the program and the module have them, each
    evaluated by its language's rules (V+: SHIFT in the cell, RZ about the tool's z;
    RAPID: Offs in the cell, RelTool's \\Rz about the tool's z), gives the pose the
    simulator's ``correct`` gives. Both tools point down, so each turns about its own z
    by minus the fit's angle; the RAPID module used to turn the other way."""
    from archimedes.compiler.targets.rapid import hook as rapid_hook
    from archimedes.sim.execute import correct
    from archimedes.sim.vplus import Frame, Interpreter, cell_pose, trans

    _, _, out, _ = compiled
    angle = 7.0
    a, b, tx, ty = math.cos(math.radians(angle)), math.sin(math.radians(angle)), 0.3, -0.2
    nominal = (268.012, 268.012, 1.2, 20.0)
    want = correct(nominal, np.eye(4), np.array([a, b, tx, ty]))
    # V+
    v2 = (out / "pattern_wheel.v2").read_text()
    (expr,) = re.findall(r"^    SET loc = (.+)$", v2, re.M)
    env = Frame("test", {})
    env.set("loc", trans(*nominal[:3], 0.0, 180.0, -nominal[3]))
    env.array("p").update({(0,): a, (1,): b, (2,): tx, (3,): ty})
    got = cell_pose(Interpreter._transform(None, expr, env, "test"))
    assert got[:4] == pytest.approx(want[:4], abs=1e-4)
    # RAPID
    mod = (out / "pattern_wheel.mod").read_text()
    m = re.search(r"seen := RelTool\(Offs\(nominal, p\{(\d)\}, p\{(\d)\}, 0\), 0, 0, 0 "
                  r"\\Rz:=(-?)ATan2\(p\{(\d)\}, p\{(\d)\}\)\);", mod)
    assert m
    p = {1: a, 2: b, 3: tx, 4: ty}
    w, qx, qy, qz = (float(v) for v in rapid_hook.location(*nominal)["q"].split(","))
    rot = np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * w), 2 * (qx * qz + qy * w)],
                    [2 * (qx * qy + qz * w), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * w)],
                    [2 * (qx * qz - qy * w), 2 * (qy * qz + qx * w), 1 - 2 * (qx * qx + qy * qy)]])
    position = np.array(nominal[:3]) + [p[int(m.group(1))], p[int(m.group(2))], 0.0]     # Offs
    turn = (-1 if m.group(3) else 1) * math.degrees(math.atan2(p[int(m.group(4))], p[int(m.group(5))]))
    c, s_ = math.cos(math.radians(turn)), math.sin(math.radians(turn))
    rot = rot @ np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])                         # RelTool \\Rz
    yaw = math.degrees(math.atan2(rot[1, 0], rot[0, 0]))
    assert (*position, yaw) == pytest.approx(want[:4], abs=1e-4)      # the quaternion has 6 decimals


def test_pert_outputs_agree_with_the_plan(compiled):
    _, plan, out, _ = compiled
    data = _json.loads((out / "pert" / "schedule.json").read_text())
    rows = {r["step"]: r for r in data["steps"]}
    for u, v in plan.precedence:
        assert rows[v]["earliest_start"] >= rows[u]["earliest_finish"] - 1e-9
    path = data["critical_path"]
    assert sum(rows[i]["duration_s"] for i in path) == pytest.approx(data["makespan_s"])
    assert all(rows[i]["slack"] == 0 for i in path)
    assert data["parts_needed_by_s"]["base_disk"] == 0.0
    assert (out / "pert" / "gantt.mmd").read_text().startswith("gantt")
    import xml.etree.ElementTree as ET

    ns = "{http://www.w3.org/2000/svg}"
    gantt = ET.parse(out / "pert" / "gantt.svg").getroot()
    bars = [e for e in gantt.iter(f"{ns}rect") if e.find(f"{ns}title") is not None]
    assert len(bars) == len(rows)                       # one bar a step, red on the critical path
    assert sum(e.get("fill") == "#c0392b" for e in bars) == len(path)
    # one robot: the plan's order with its tool changes, as long as the plan's makespan
    robot = data["one_robot"]
    assert [t["step"] for t in robot["tasks"] if t["step"] != ""] == [s.index for s in plan.steps]
    changes = [t for t in robot["tasks"] if t["operator"] == "tool change"]
    assert len(changes) == plan.cost["tool_changes"]
    assert robot["makespan_s"] == pytest.approx(plan.cost["makespan_s"])
    assert robot["makespan_s"] > data["makespan_s"]         # one robot is slower than the precedence allows
    assert all(b["earliest_start"] == pytest.approx(a["earliest_finish"])
               for a, b in zip(robot["tasks"], robot["tasks"][1:]))      # never two things at once
    network = ET.parse(out / "pert" / "pert.svg").getroot()
    assert len(list(network.iter(f"{ns}circle"))) == len(rows)
    assert len([e for e in network.iter(f"{ns}line") if e.get("marker-end")]) == len(plan.precedence)


def test_the_layout_keeps_slots_apart_and_in_the_tray(compiled):
    _, _, out, result = compiled
    layout = result["compilation"].layout
    tray = load_workcell().data["tray"]
    slots = list(layout.slots.values())
    for i, a in enumerate(slots):
        assert tray["corner"][0] - 1e-6 <= a.center[0] - a.radius
        assert a.center[1] + a.radius <= tray["corner"][1] + tray["size"][1] + 1e-6
        for b in slots[i + 1:]:
            assert np.hypot(a.center[0] - b.center[0], a.center[1] - b.center[1]) >= a.radius + b.radius
    # parts used first are nearest the station
    order = result["compilation"].order
    assert order[0] == "base_disk"
    import xml.etree.ElementTree as ET

    picture = ET.parse(out / "layout.svg").getroot()
    labels = [t.text for t in picture.iter("{http://www.w3.org/2000/svg}text")]
    assert set(layout.slots) <= set(labels) and "station main" in labels


def test_a_full_tray_presents_identical_parts_from_feeders():
    from archimedes.compiler.workspace import TrayFull, plan_layout

    tray = {"corner": [0.0, 0.0, 0.0], "size": [100.0, 60.0], "spacing": 2.0}
    order = [f"pin_{i}" if i % 3 else f"disk_{i}" for i in range(60)] + ["cover"]
    radius = {p: 3.0 if p.startswith("pin") else 6.0 for p in order} | {"cover": 9.0}
    up = {p: (0.0, 0.0, 1.0) for p in order}
    sig = {p: p.split("_")[0] for p in order}
    layout = plan_layout(order, radius, up, tray, (50.0, -100.0, 0.0), None, sig)
    assert list(layout.slots) == order
    feeders = {s.feeder for s in layout.slots.values()}
    assert feeders == {"feeder_1", "feeder_2", None}         # pins, disks, and the cover's own slot
    pins = [s for p, s in layout.slots.items() if p.startswith("pin")]
    assert {s.center for s in pins} == {pins[0].center} and layout.slots["cover"].feeder is None
    assert layout.to_data()["slots"][1]["feeder"] == layout.slots[order[1]].feeder
    roomy = plan_layout(order[:6], radius, up, tray, (50.0, -100.0, 0.0), None, sig)
    assert not any(s.feeder for s in roomy.slots.values())   # feeders only when the tray is full
    with pytest.raises(TrayFull, match="too small"):
        plan_layout([f"p{i}" for i in range(60)], {f"p{i}": 6.0 for i in range(60)}, {f"p{i}": (0, 0, 1.0)
                    for i in range(60)}, tray, (50.0, -100.0, 0.0), None, {f"p{i}": str(i) for i in range(60)})


def test_grasps_need_no_regrasp_and_use_the_planned_tools(compiled):
    _, _, _, result = compiled
    grasps = result["compilation"].grasps
    assert not any(g.regrasp for g in grasps.values())
    assert grasps["base_disk"].tool == "vacuum" and grasps["pin_1"].tool == "gripper"
    assert grasps["pin_1"].kit_hole            # slender pins wait in kit holes (paper §VI)


def test_the_cost_model_and_the_grasp_planner_choose_the_same_tool(compiled):
    _, plan, _, result = compiled
    grasps = result["compilation"].grasps
    chosen = {(p, s.tool) for s in plan.steps if s.operator not in ("weld", "join") for p in s.moving}
    assert chosen and chosen == {(p, grasps[p].tool) for p, _ in chosen}
    assert {tool for _, tool in chosen} == {"gripper", "vacuum"}


def test_compiling_is_deterministic(compiled, tmp_path):
    asm, plan, out, _ = compiled
    params = load_params()
    compile_plan(plan, asm, ManifoldModeler(asm), load_workcell(), params, ["vplus", "rapid", "sim"], tmp_path)
    for name in ("pattern_wheel.v2", "pattern_wheel.mod", "pattern_wheel.sim"):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes()


def test_a_new_target_needs_only_a_folder(compiled, tmp_path):
    asm, plan, _, _ = compiled
    folder = tmp_path / "mytargets" / "listing"
    folder.mkdir(parents=True)
    (folder / "target.yaml").write_text("name: listing\nextension: txt\n")
    for a in ACTIONS:
        body = {"locations": "{{#locations}}at {{name}}\n{{/locations}}", "begin": "begin",
                "header": "listing of {{assembly}}", "end": "end {{program}}"}.get(a, f"{a} {{{{index}}}}")
        (folder / f"{a}.tmpl").write_text(body + "\n")
    assert "listing" in registry([tmp_path / "mytargets"])
    out = tmp_path / "out"
    compile_plan(plan, asm, ManifoldModeler(asm), load_workcell(), load_params(), ["listing"], out,
                 [tmp_path / "mytargets"])
    text = (out / "pattern_wheel.txt").read_text()
    assert text.startswith("listing of pattern_wheel") and "multi-insert 3" in text


def test_a_skeleton_naming_an_unknown_field_is_refused():
    from archimedes.errors import InputError

    with pytest.raises(InputError, match="'{{colour}}'"):
        render("MOVE {{colour}}", {"part": "x"})
    assert render("{{#parts}}[{{part}}@{{x}}]{{/parts}}", {"x": 1, "parts": [{"part": "a"}, {"part": "b"}]}) == "[a@1][b@1]"


def test_compile_and_run_commands(run_cli, tmp_path):
    code, out, err = run_cli("run", "pattern_wheel", "--budget", "10", "--out", tmp_path / "run", "--no-simulate")
    assert code == 0, err
    summary = _json.loads((tmp_path / "run" / "summary.json").read_text())
    assert set(summary["targets"]) == {"vplus", "rapid", "sim", "pert"}
    code, out, err = run_cli("compile", tmp_path / "run" / "plan.yaml", "--target", "rapid", "--out", tmp_path / "c")
    assert code == 0, err and (tmp_path / "c" / "pattern_wheel.mod").exists()
    code, _, err = run_cli("compile", tmp_path / "run" / "plan.yaml", "--target", "vpls", "--out", tmp_path / "d")
    assert code == 2 and "did you mean 'vplus'" in err
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "archimedes.plan/2", "steps": []}')
    code, _, err = run_cli("compile", bad, "--target", "vplus", "--out", tmp_path / "e")
    assert code == 2 and "not a valid archimedes.plan/2 plan" in err


@pytest.fixture(scope="module")
def two_handed(tmp_path_factory):
    """The two-handed assembly compiled: its programs hold what the wheel's do not (the
    flipper, the join of a subassembly)."""
    asm = load_assembly("two_handed")
    params = load_params()
    plan = plan_assembly(asm, params, budget=5)
    out = tmp_path_factory.mktemp("two_handed")
    result = compile_plan(plan, asm, ManifoldModeler(asm), load_workcell(), params, ["vplus", "rapid", "sim"], out)
    return asm, plan, out, result


def test_a_second_subassembly_is_built_where_the_first_freed_the_tray(two_handed):
    _, _, tmp_path, result = two_handed
    comp = result["compilation"]
    _, locs = check_vplus((tmp_path / "two_handed.v2").read_text())
    assert check_rapid((tmp_path / "two_handed.mod").read_text())[0] == []      # a join in every program
    station = load_workcell().station
    built = np.array(locs["place.pin_b"][:2])
    assert np.linalg.norm(built - station[:2]) > 100            # not on the main station
    reclaimed = comp.layout.freed[0]
    assert reclaimed["from"] == ["channel_a", "pin_a"] and reclaimed["free_radius"] >= reclaimed["needed_radius"]
    assert locs["pick.sub_pin_b"][:3] == locs["place.pin_b"][:3]   # the join picks it there
    text = (tmp_path / "two_handed.v2").read_text()
    assert "the flipper turns the work" in text and "join channel_b, pin_b onto channel_a, pin_a" in text


def _cell_with_tray(size):
    from dataclasses import replace

    cell = load_workcell()
    return replace(cell, data=dict(cell.data, tray=dict(cell.data["tray"], size=list(size))))


def test_a_tray_too_small_is_named_and_a_feeder_layout_is_not_simulated(compiled, tmp_path):
    from archimedes.errors import InputError
    from archimedes.sim.simulate import simulate

    asm, plan, _, _ = compiled
    params = load_params()
    with pytest.raises(InputError, match=r"workcell 'adept_two_cell'.*tray \(20 x 20 mm\) is too small"):
        compile_plan(plan, asm, ManifoldModeler(asm), _cell_with_tray((20, 20)), params, ["vplus"], tmp_path)
    assert not list(tmp_path.iterdir())
    # 100 x 60 mm holds the pattern wheel only with feeders for its pins and its cogs
    snug = _cell_with_tray((100, 60))
    result = compile_plan(plan, asm, ManifoldModeler(asm), snug, params, ["vplus"], tmp_path)
    slots = result["compilation"].layout.slots
    assert slots["pin_1"].feeder and slots["pin_1"].center == slots["pin_4"].center
    assert slots["cog_1"].feeder != slots["pin_1"].feeder and slots["wheel"].feeder is None
    program = (tmp_path / "pattern_wheel.v2").read_text()
    assert program.count(f"SET pick.{slots['pin_1'].feeder} =") == 1      # the pins share their feeder's pick
    assert "SET pick.pin_1 " not in program
    assert 'CALL vis.correct(fit_cog_1[,], pick.cog_1, "cog_1", 8)' in program      # vision corrects a pick of its own
    with pytest.raises(InputError, match="2 feeders, which the simulation does not model"):
        simulate(plan, asm, ManifoldModeler(asm), snug, params, frames=False)


def test_identical_parts_share_one_vision_fit(tmp_path):
    from archimedes.model.generate import pin_stack
    from archimedes.sim.program import parse_program

    asm = pin_stack(4)
    params = load_params()
    plan = plan_assembly(asm, params, budget=0)
    result = compile_plan(plan, asm, ManifoldModeler(asm), load_workcell(), params, ["vplus", "sim"], tmp_path)
    assert set(result["compilation"].fits) == {"disk_1", "disk_2", "disk_3", "disk_4"}
    vplus = (tmp_path / "pin_stack_4.v2").read_text()
    assert vplus.count("fit_disk_1[0,0] =") == 1 and "fit_disk_2[" not in vplus
    assert "; disk_1, disk_2, disk_3, disk_4: from 16 feature coordinates" in vplus
    assert 'CALL vis.correct(fit_disk_1[,], pick.disk_3, "disk_3", 8)' in vplus
    prog = parse_program((tmp_path / "pin_stack_4.sim").read_text(), "pin_stack_4.sim")
    fits = {c.args["fit"] for c in prog.commands if c.op == "VISION_FIT"}
    located = [(c.args["part"], c.args["fit"]) for c in prog.commands if c.op == "LOCATE"]
    assert fits == {"fit_disk_1"} and sorted(located) == [(f"disk_{k}", "fit_disk_1") for k in range(1, 5)]


# --- any name works --------------------------------------------------------------------

ODD_NAMES = """
assembly: "00007"
units: mm
parts:
  - {name: "00007", category: plate,
     shape: {box: [30, 30, 4], holes: [{diameter: 6.04, at: [-6, 0]}, {diameter: 6.04, at: [6, 0]}]}}
  - {name: "M8 bolt", category: pin, shape: {stepped_cylinder: [[6, 8]]}, pose: {translate: [-6, 0, 0]}}
  - {name: "plaque-été", category: pin, shape: {stepped_cylinder: [[6, 8]]}, pose: {translate: [6, 0, 0]}}
"""


def test_names_become_identifiers_one_to_one():
    from archimedes.compiler.names import Names, spell

    assert [spell(n) for n in ("00007", "2nd plate", "plaque-été", "M8 bolt", "pin_1")] == \
        ["n00007", "n2nd_plate", "plaque_ete", "M8_bolt", "pin_1"]
    names = Names(15)
    idents = [names(n) for n in ("a-b", "a_b", "a b", "a_very_long_part_name_1", "a_very_long_part_name_2")]
    assert len(set(idents)) == 5 and all(len(i) <= 15 for i in idents)
    assert names("a-b") == idents[0] and names.name_of[idents[1]] == "a_b"
    assert {r["name"] for r in names.respelt()} == {"a-b", "a_b", "a b", "a_very_long_part_name_1",
                                                   "a_very_long_part_name_2"}


def test_an_assembly_of_odd_names_compiles_and_assembles(write, run_cli, tmp_path):
    path = write("odd/assembly.yaml", ODD_NAMES)
    out = tmp_path / "out"
    code, text, err = run_cli("run", path, "--out", out)
    assert code == 0, err
    assert "OK 00007 (sim)" in text
    vplus, rapid = (out / "00007.v2").read_text(), (out / "00007.mod").read_text()
    assert vplus.startswith(".PROGRAM n00007()") and check_vplus(vplus)[0] == []
    assert rapid.startswith("MODULE n00007") and check_rapid(rapid)[0] == []
    assert '; M8_bolt is the model\'s "M8 bolt"' in vplus and '; plaque_ete is the model\'s "plaque-\\xe9t\\xe9"' in vplus
    assert vplus.isascii() and rapid.isascii()           # what the controllers read
    from archimedes.sim.program import parse_program

    sim = parse_program((out / "00007.sim").read_text(), "00007.sim")
    assert sim.name == "n00007" and {"pick_M8_bolt", "place_plaque_ete"} <= set(sim.locations)


def test_a_name_with_a_control_character_is_refused(write, run_cli):
    path = write("bad/assembly.yaml", ODD_NAMES.replace('"M8 bolt"', '"M8\\nSIGNAL 97"'))
    code, _, err = run_cli("check", path)
    assert code == 2 and "unprintable character U+000A" in err and len(err.strip().splitlines()) == 1


def test_no_name_writes_outside_the_output_folder(write, run_cli, tmp_path):
    path = write("esc/deep/assembly.yaml", ODD_NAMES.replace('assembly: "00007"', 'assembly: "../../../ESCAPED"'))
    out = tmp_path / "esc" / "deep" / "out"
    before = set(tmp_path.rglob("*"))
    code, _, err = run_cli("run", path, "--out", out, "--no-simulate")
    assert code == 0, err
    new = {p for p in set(tmp_path.rglob("*")) - before if p.is_file()}
    assert new and all(out in p.parents for p in new), sorted(map(str, new))
    assert (out / "_.._.._.._ESCAPED.v2").is_file()


def test_a_step_the_robot_cannot_move_along_is_refused_by_name():
    # the skeletons move along the cell's -z: a step 25 degrees off it must not be
    # compiled as a vertical move
    import dataclasses

    import archimedes
    from archimedes.errors import InputError

    asm = archimedes.load_assembly("pattern_wheel")
    plan = archimedes.plan_assembly(asm)
    k = next(i for i, s in enumerate(plan.steps) if s.operator == "multi-insert")
    s = plan.steps[k]
    a = math.radians(25.0)
    up = s.orientation.up[2]                 # upright: the design's -z is the cell's -z
    tilted = dataclasses.replace(s, direction=(math.sin(a), 0.0, -math.cos(a) * (1 if up > 0 else -1)))
    bad = dataclasses.replace(plan, steps=plan.steps[:k] + (tilted,) + plan.steps[k + 1:])
    with pytest.raises(InputError, match=rf"step {k + 1} \(multi-insert pin_1, .*25\.0 deg from straight down.*"
                                         r"approach_cone_deg"):
        archimedes.compile_plan(bad, asm)


def test_a_targets_hook_and_reference_forms_are_read_once_until_their_files_change(tmp_path):
    """A target's hook module and reference forms are read once a process (issue 21: a
    batch compiled every model with the hooks executed and the forms parsed again), and
    read again when their files change: a hook edited to refuse every program is the
    hook the next compilation takes."""
    import shutil

    folder = tmp_path / "targets" / "rapid_copy"
    shutil.copytree(registry()["rapid"].folder, folder)
    (folder / "target.yaml").write_text((folder / "target.yaml").read_text().replace("name: rapid", "name: rapid_copy"))
    first, second = (registry([tmp_path / "targets"])["rapid_copy"] for _ in range(2))
    assert first is not second
    assert first.hook is second.hook and first.reference is second.reference
    program = "MODULE m\nPROC main()\nENDPROC\nENDMODULE\n"
    assert first.check(program)[0] == []
    hook = folder / "hook.py"
    hook.write_text(hook.read_text() + "\n\n_check = check\n\n\ndef check(text):\n    return ['1: refused'], {}\n")
    edited = registry([tmp_path / "targets"])["rapid_copy"]
    assert edited.hook is not first.hook and edited.check(program)[0] == ["1: refused"]
    (folder / "reference.yaml").write_text((folder / "reference.yaml").read_text() + "\n")
    assert registry([tmp_path / "targets"])["rapid_copy"].reference is not first.reference
