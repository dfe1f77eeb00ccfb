"""The main job's first half, shared by ``run``, ``batch`` and ``bench``: plan the
assembly, write the plan and its fixtures, and compile the plan for targets.

It stands above the stages (as the command line does), so that none of them reaches
back up the pipeline to call another.
"""

from __future__ import annotations

from pathlib import Path

from .timing import StageClock, stage_of


def plan_and_compile(asm, out, params: dict, rule_dirs=(), disabled=(), budget: int | None = None,
                     targets=(), cell=None, extra_target_dirs=(), clock: StageClock | None = None):
    """Plan ``asm`` into ``out/plan.yaml`` and compile it for ``targets`` into ``out``.

    Returns ``(plan, compiled, modeler)``: the plan data, the compiler's summary (``None``
    without targets) and the assembly's modeler, for what comes next (the simulation).
    ``clock`` times the stages "relations", "plan" and "compile".
    """
    from .compiler.compile import compile_plan
    from .compiler.workcell import load_workcell
    from .modeler import ManifoldModeler
    from .planner import plan_assembly
    from .planner.plan import write_plan

    modelers = {}

    def open_modeler(a):
        modelers[a.name] = ManifoldModeler(a)
        return modelers[a.name]

    plan = write_plan(plan_assembly(asm, params, rule_dirs, disabled, budget, open_modeler=open_modeler,
                                    clock=clock), Path(out) / "plan.yaml")
    compiled = None
    if targets:
        with stage_of(clock)("compile"):
            compiled = compile_plan(plan, asm, modelers[asm.name], cell or load_workcell(), params, targets,
                                    out, extra_target_dirs)
    return plan, compiled, modelers[asm.name]
