"""The simulation stage's foundations: the SCARA's URDF and the sim program reader."""

import numpy as np
import pytest

from archimedes.compiler.workcell import load_workcell
from archimedes.errors import InputError
from archimedes.optional import pybullet, quiet_stdout
from archimedes.resources import data_dir
from archimedes.sim import parse_program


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
            assert flange == pytest.approx(robot.forward(*j)[:3], abs=1e-4)   # pybullet works in float32
            for k, name in enumerate(("j1", "j2", "j3", "j4")):
                lo, hi = p.getJointInfo(rid, k, physicsClientId=cid)[8:10]
                scale = 1000 if name == "j3" else np.degrees(1)
                assert (lo * scale, hi * scale) == pytest.approx(robot.limits[name], abs=0.01)
    finally:
        p.disconnect(cid)


def test_the_compiled_sim_program_parses(run_cli, tmp_path):
    code, _, err = run_cli("run", "pattern_wheel", "--budget", "5", "--out", tmp_path)
    assert code == 0, err
    prog = parse_program((tmp_path / "pattern_wheel.sim").read_text(), "pattern_wheel.sim")
    picked = [c.args["part"] for c in prog.commands if c.op == "PICK"]
    assert sorted(picked) == sorted(["base_disk", "top_disk", "pin_1", "pin_2", "pin_3", "pin_4", "arbor",
                                     "cog_1", "cog_2", "cog_3", "cog_4", "wheel", "washer"])
    assert sum(c.op == "WELD" for c in prog.commands) == 4
    assert sum(c.op == "GUARDED" for c in prog.commands) == 11      # every insertion and onsertion
    assert all(c.args["loc"] in prog.locations for c in prog.commands if "loc" in c.args)


@pytest.mark.parametrize("text, message", [
    ("LOCATION a 1 2 3 0\n", "must start with PROGRAM"),
    ("PROGRAM p\nBEGIN\nPICK x AT nowhere CLEAR 30\nEND p\n", "location 'nowhere' is not defined"),
    ("PROGRAM p\nBEGIN\nFLY away\nEND p\n", "not a sim command: FLY away"),
    ("PROGRAM p\nBEGIN\nEND q\n", "END q closes PROGRAM p"),
    ("PROGRAM p\nBEGIN\n", "no PROGRAM ... END"),
])
def test_malformed_sim_programs_are_named(text, message):
    with pytest.raises(InputError, match=message):
        parse_program(text, "bad.sim")
