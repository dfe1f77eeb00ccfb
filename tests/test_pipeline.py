"""The pipeline as four calls (archimedes.load_assembly, plan_assembly, compile_plan,
simulate_program), the typed plan between the stages, and data that flows one way."""

import json
import subprocess
import sys

import pytest

import archimedes
from archimedes.planner.plan import Fixture, Plan, Step, schema


@pytest.fixture(scope="module")
def wheel():
    asm = archimedes.load_assembly("pattern_wheel")
    return asm, archimedes.plan_assembly(asm, budget=20)


def test_the_plan_is_typed_and_frozen(wheel):
    _, plan = wheel
    assert isinstance(plan, Plan) and all(isinstance(s, Step) for s in plan.steps)
    with pytest.raises(AttributeError):
        plan.steps[0].operator = "weld"                     # frozen: a stage cannot edit another's data
    pins = next(s for s in plan.steps if s.operator == "multi-insert")
    assert pins.items == ("pin_1", "pin_2", "pin_3", "pin_4") and pins.direction == (0.0, 0.0, -1.0)
    assert pins.tool == "gripper" and pins.duration_s == 9.0 + 3 * 5.0
    # a pin goes through both 1.2 mm disks and stands 0.8 mm below: 3.2 mm to draw out,
    # and 1 mm more (fit.free_mm) before it is free
    assert pins.engagement_mm == pytest.approx(3.2 + 1.0) and 0 < pins.clearance_mm < 0.05
    assert all(s.engagement_mm is None for s in plan.steps if s.operator in ("place", "weld"))
    (nest,) = plan.fixtures
    assert isinstance(nest, Fixture) and nest.lift_mm == pytest.approx(2.3) and nest.vertices is not None


def test_a_plan_round_trips_through_its_data_and_its_files(wheel, tmp_path):
    _, plan = wheel
    data = plan.to_data()
    assert Plan.from_data(data).to_data() == data
    assert Plan.from_data(json.loads(json.dumps(data))) == plan
    for name in ("plan.yaml", "plan.json"):
        written = plan.to_file(tmp_path / name)
        back = Plan.from_file(tmp_path / name)
        assert back == written and back.to_data() == written.to_data()
        assert back.fixtures[0].stl_data == (tmp_path / "nest_plate.stl").read_bytes()
        assert (back.fixtures[0].vertices == written.fixtures[0].vertices).all()


def test_the_schema_and_the_types_name_the_same_fields(wheel):
    _, plan = wheel
    s = schema()
    assert set(s["properties"]) == set(plan.to_data())
    # a turn before a step and a pocket floor are written only where there is one
    assert set(s["$defs"]["step"]["properties"]) - {"reorient"} == set(plan.steps[0].to_data())
    assert set(s["$defs"]["fixture"]["properties"]) - {"floors"} == set(plan.fixtures[0].to_data())
    turned = archimedes.plan_assembly(archimedes.load_assembly("shaft_housing"))
    assert set(s["$defs"]["step"]["properties"]) == set(turned.steps[2].to_data())
    assert set(s["$defs"]["fixture"]["properties"]) == set(turned.fixtures[0].to_data())
    assert set(s["required"]) <= set(plan.to_data())


def test_four_calls_from_the_model_to_the_cell(wheel):
    asm, plan = wheel
    program = archimedes.compile_plan(plan, asm)
    assert isinstance(program, archimedes.Program) and program.plan is plan
    assert set(program.texts) == {"vplus", "rapid", "sim"}
    assert program.texts["vplus"].startswith(".PROGRAM pattern_wheel()")
    assert set(program.layout) == {"layout", "grasps", "vision", "locations"}
    result = archimedes.simulate_program(program, frames=False)
    assert result.ok, result.verdict
    assert [s["status"] for s in result.steps] == ["ok"] * len(plan.steps)
    assert result.log["toppling_cross_check"]["disagreements"] == []


def test_the_compiler_and_the_simulator_take_the_plan_without_the_planner():
    """Data flows one way: the late stages import no relations, rules or search."""
    code = ("import sys, archimedes.compiler.compile, archimedes.sim.simulate, archimedes.sim.vplus; "
            "print(' '.join(sorted(m for m in sys.modules if m.startswith('archimedes.'))))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert "archimedes.planner.plan" in loaded
    upstream = [m for m in loaded if m.startswith(("archimedes.relations", "archimedes.expert"))
                or (m.startswith("archimedes.planner.") and m != "archimedes.planner.plan")]
    assert not upstream, upstream


def test_a_plain_import_loads_no_stage():
    code = "import sys, archimedes; print(' '.join(m for m in sys.modules if m.startswith('archimedes.')))"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.split() == []


def test_a_program_round_trips_and_refuses_another_workcell(wheel, tmp_path):
    from archimedes.compiler.workcell import load_workcell
    from archimedes.errors import InputError
    from archimedes.resources import data_dir

    asm, plan = wheel
    plan = plan.to_file(tmp_path / "plan.yaml")
    program = archimedes.compile_plan(plan, asm, out=tmp_path)
    data = json.loads(json.dumps(program.to_data()))
    back = archimedes.Program.from_data(data, asm)
    assert back.texts == program.texts and back.layout == program.layout
    assert back.to_data() == program.to_data()
    on_disk = archimedes.Program.from_file(tmp_path, asm)
    assert on_disk.texts == program.texts and on_disk.plan == plan
    copy = tmp_path / "copy"
    on_disk.to_file(copy)                  # writes what compile --out wrote, byte for byte
    for name in ("plan.yaml", "nest_plate.stl", "layout.json", "pattern_wheel.v2", "pattern_wheel.mod"):
        assert (copy / name).read_bytes() == (tmp_path / name).read_bytes(), name
    with pytest.raises(InputError, match="no solid to write"):
        back.to_file(tmp_path / "bare")    # its plan came from data alone: no fixture solid
    # another tray moves the slots: the programs no longer fit this compilation
    other = tmp_path / "cell.yaml"
    other.write_text((data_dir("knowledge_base") / "workcell.yaml").read_text()
                     .replace("corner: [250.0, 250.0, 0.0]", "corner: [260.0, 250.0, 0.0]"))
    load_workcell(other)
    with pytest.raises(InputError, match="layout is not what compiling its plan"):
        archimedes.Program.from_file(tmp_path, asm, workcell=other)
