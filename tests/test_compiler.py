"""Compiler cores: the SCARA's reach, the precomputed vision fit, the PERT schedule."""

import math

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
    x, y, z, _ = robot.forward(j1, j2, j3, 0.0, tcp=120.0)
    sol = robot.inverse(x, y, z, yaw, tcp=120.0, lefty=j2 > 0)
    back = robot.forward(*sol, tcp=120.0)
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
    needed = parts_needed_by([{"index": 1, "moving": ["pin"]}, {"index": 2, "moving": ["cog"]}], s)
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
