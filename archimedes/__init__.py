"""Archimedes: from the solid model of a finished assembly to an executable assembly plan.

The pipeline is four calls, one a stage::

    import archimedes

    asm = archimedes.load_assembly("pattern_wheel")
    plan = archimedes.plan_assembly(asm)            # a Plan: frozen steps, to_data(), write()
    program = archimedes.compile_plan(plan, asm)    # a Program: every target's text, the layout
    archimedes.simulate_program(program).ok         # the pybullet cell, against the design poses

The package follows the pipeline, one subpackage a stage::

    archimedes.model      stage 1: the assembly input (YAML, CSG, meshes, DXF, scenes)
    archimedes.modeler    the geometric queries the planner asks (manifold3d)
    archimedes.relations  stage 2: contacts, blocking, precedence, the exploded view
    archimedes.expert     stage 3: the experta rules over relation facts
    archimedes.planner    stage 4: the controller and the generic Plan
    archimedes.compiler   stage 5: the retargetable compiler and its targets
    archimedes.sim        stage 6: the pybullet workcell
    archimedes.viz        pictures and viewers of models

Lengths are millimetres throughout; see :mod:`archimedes.constants`.
"""

__version__ = "0.2.0"

# the four calls and their types, imported when first named (a plain ``import
# archimedes`` loads none of the stages)
_API = {
    "load_assembly": "archimedes.model",
    "plan_assembly": "archimedes.pipeline",
    "compile_plan": "archimedes.pipeline",
    "simulate_program": "archimedes.pipeline",
    "Program": "archimedes.pipeline",
    "SimulationResult": "archimedes.pipeline",
    "Plan": "archimedes.planner.plan",
    "Step": "archimedes.planner.plan",
    "ArchimedesError": "archimedes.errors",
    "InputError": "archimedes.errors",
    "MissingExtraError": "archimedes.errors",
    "PlanningError": "archimedes.planner.search",
}

__all__ = ["__version__", *_API]


def __getattr__(name):
    if name in _API:
        from importlib import import_module

        return getattr(import_module(_API[name]), name)
    raise AttributeError(f"module 'archimedes' has no attribute {name!r}")
