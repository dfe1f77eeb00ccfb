"""One benchmark case in its own process: ``python -m archimedes.bench.worker CASE_JSON``.

It prints one JSON line a stage as the stage ends (``{"stage", "seconds", "peak_mb",
"grew_mb"}``) and a last line with what was made, so the runner keeps the stages done
even when it stops a case at its limit. Memory is the process's resident set:
``peak_mb`` is its high-water mark during the stage (the kernel's, see
:class:`RssSampler`), and ``grew_mb`` how far that stands above where the stage began.
"""

from __future__ import annotations

import json
import sys
import tempfile
import threading
import time


class RssSampler:
    """The resident set size of this process and its high-water mark since ``reset``.

    Linux keeps the mark itself (``VmHWM``, reset by writing 5 to ``clear_refs``), so
    nothing runs beside the stage being timed. Where that cannot be reset, a thread
    samples the resident set every 5 ms instead (it takes the interpreter's lock that
    often, which slows the stage a little)."""

    def __init__(self, interval: float = 0.005):
        import os

        self._page = os.sysconf("SC_PAGE_SIZE") / 2**20
        self.interval = interval
        self.kernel = self._clear()
        self.start_mb = self._peak = self.now()
        if not self.kernel:
            threading.Thread(target=self._run, daemon=True).start()

    @staticmethod
    def _clear() -> bool:
        try:
            with open("/proc/self/clear_refs", "w") as fh:
                fh.write("5")
            return True
        except OSError:
            return False

    def now(self) -> float:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * self._page

    @property
    def peak_mb(self) -> float:
        if self.kernel:
            with open("/proc/self/status") as fh:
                for line in fh:
                    if line.startswith("VmHWM:"):
                        return max(self._peak, int(line.split()[1]) / 1024.0)
        return max(self._peak, self.now())

    def _run(self) -> None:
        while True:
            self._peak = max(self._peak, self.now())
            time.sleep(self.interval)

    def reset(self) -> None:
        if self.kernel:
            self._clear()
        self.start_mb = self._peak = self.now()


def _emit(data: dict) -> None:
    print(json.dumps(data), flush=True)


def run_case(case: dict) -> None:
    from ..model.generate import FAMILIES
    from ..model.loader import assembly_from_spec
    from ..relations.cache import ENABLED
    from ..timing import StageClock

    # the stages are measured cold; a "cached" case reads (and fills) the bench's own cache
    ENABLED.set(case["mode"] == "cached")
    if case["mode"] == "cached":
        import os

        os.environ["ARCHIMEDES_CACHE_DIR"] = case["cache_dir"]
    rss = RssSampler()

    def ended(stage, seconds):
        peak = rss.peak_mb
        _emit({"stage": stage, "seconds": round(seconds, 4), "peak_mb": round(peak, 1),
               "grew_mb": round(peak - rss.start_mb, 1)})

    _import_all(case)
    clock = StageClock(on_start=lambda _: rss.reset(), on_end=ended)
    with clock("load"):
        if case["family"] in ("pattern_wheel", "real_mesh"):
            from ..model import load_assembly

            asm = load_assembly(case.get("model", "pattern_wheel"))
        else:
            asm = assembly_from_spec(FAMILIES[case["family"]](case["size"]), f"{case['family']}_{case['size']}")
    _emit({"parts": len(asm.parts), "triangles": int(sum(len(p.faces) for p in asm.parts.values()))})
    if case["mode"] == "naive":
        _naive(asm, clock)
    elif case["mode"] == "mobility":
        _mobility(asm, clock)
    else:
        _pipeline(asm, clock, case.get("simulate", False))


def _import_all(case: dict) -> None:
    """Import, before any clock starts, what the stages import on first use (the
    benchmark times the work, not the imports), and read the knowledge they read once a
    process: the rule files, and the targets' hooks and reference forms, as the
    parameters and the workcell are read before the stages."""
    import importlib

    import jsonschema  # noqa: F401  (plans are checked against their schema)
    import trimesh  # noqa: F401  (the compiler reads the fixtures' STL files back)

    from ..expert.engine import load_rule_sets

    # every module of the stages that the pipeline imports on first use
    for name in ("compiler.compile", "compiler.pert", "compiler.reference", "compiler.syntax", "expert.sequences",
                 "model.meshes", "modeler.press", "modeler.seat", "planner.build", "planner.cost",
                 "planner.fixtures", "planner.planning", "planner.search", "relations.cache", "viz.charts",
                 "viz.export", "viz.figures", "viz.render", "pipeline"):
        importlib.import_module(f"archimedes.{name}")
    load_rule_sets()
    from ..compiler.skeleton import registry

    for target in registry().values():
        _ = (target.hook, target.reference)     # each kept for the process
    if case.get("simulate"):
        from ..sim import simulate  # noqa: F401
        from ..pipeline import simulate_program  # noqa: F401
        from ..viz.figures import pyplot

        pyplot()                              # the key frames' labels


def _pipeline(asm, clock, simulate: bool) -> None:
    from ..compiler.workcell import load_workcell
    from ..errors import ArchimedesError
    from ..expert import load_params
    from ..pipeline import cell_targets, plan_and_compile
    from ..planner.search import PlanningError

    params, cell = load_params(), load_workcell()
    with tempfile.TemporaryDirectory() as out:
        try:
            plan, program = plan_and_compile(asm, out, params, targets=cell_targets(cell), cell=cell,
                                             clock=clock)
        except PlanningError as exc:
            _emit({"outcome": "no plan", "reason": exc.message[:200]})
            return
        except ArchimedesError as exc:
            if clock.current != "compile":
                raise
            # a plan the cell cannot build (the multi family's row of blocks outgrows the
            # robot's reach): planned, and the compile stage is not counted
            _emit({"failed_stage": "compile", "outcome": f"planned; not compiled: {exc}"[:240]})
            return
        if simulate:
            from ..pipeline import simulate_program

            with clock("simulate"):
                simulate_program(program, "sim", frames=False, out=f"{out}/sim")
    _emit({"outcome": "planned", "steps": len(plan.steps), "cost": plan.cost["total"]})


def _mobility(asm, clock) -> None:
    """``archimedes analyze --mobility``: the relations, then every part's exact free
    distance along every candidate direction."""
    from ..modeler import ManifoldModeler
    from ..relations import analyze

    with clock("relations"):
        rel = analyze(asm, ManifoldModeler(asm))
    with clock("mobility"):
        mob = rel.mobility()
    _emit({"outcome": "measured", "free_distances": sum(len(m) for m in mob.values())})


def _naive(asm, clock) -> None:
    from ..expert import load_params
    from ..modeler import ManifoldModeler
    from ..relations import analyze
    from .naive import NaiveBlockingOracle, naive_plan

    params = load_params()
    modeler = ManifoldModeler(asm)
    with clock("relations"):
        rel = analyze(asm, modeler, oracle_type=NaiveBlockingOracle)
    with clock("plan"):
        seq, steps = naive_plan(asm, rel, modeler, params)
    _emit({"outcome": "planned" if seq else "no plan", "steps_judged": steps})


if __name__ == "__main__":
    from ..timing import fewer_collections

    with fewer_collections():
        run_case(json.loads(sys.argv[1]))
