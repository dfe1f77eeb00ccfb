"""The benchmark: growth exponents are fitted right, a case reports its stages and memory,
a case over its limit is stopped with what it finished, and targets say met or missed."""

import pytest

from archimedes.bench.run import growth_exponent, run_bench, run_case
from archimedes.model.generate import FAMILIES
from archimedes.model.loader import assembly_from_spec


def test_the_growth_exponent_is_the_log_log_slope():
    assert growth_exponent([(10, 0.5), (100, 0.5 * 10**1.3), (1000, 0.5 * 100**1.3)]) == pytest.approx(1.3)
    assert growth_exponent([(10, 0.001), (100, 0.002)]) is None          # too fast to fit
    assert growth_exponent([(10, 1.0)]) is None


@pytest.mark.parametrize("family,n", [("stack", 13), ("stack", 50), ("stack", 250), ("multi", 12), ("multi", 48)])
def test_families_have_the_size_asked(family, n):
    asm = assembly_from_spec(FAMILIES[family](n), f"{family}_{n}")
    assert abs(len(asm.parts) - n) <= 1


def test_a_big_stack_stands_in_towers_the_robot_reaches():
    from archimedes.model.generate import TOWER

    asm = assembly_from_spec(FAMILIES["stack"](1000), "towers")
    assert len(asm.parts) == 1000
    towers = {n.split("_")[0] for n in asm.names if n != "plate"}
    assert len(towers) == 7
    assert max(p.bounds[1][2] for p in asm.parts.values()) <= TOWER + 1.0     # mm: no higher than one tower


def test_a_small_bench_reports_stages_memory_and_targets(tmp_path):
    report = run_bench(sizes=(3, 5), families=("stack",), limit=120, out=tmp_path / "b.json", echo=lambda _: None,
                       naive_models=False)
    cases = {(c["family"], c["mode"], c["size"]): c for c in report["cases"]}
    wheel = cases[("pattern_wheel", "pipeline", 13)]
    assert wheel["outcome"] == "planned" and wheel["parts"] == 13
    assert set(wheel["stages"]) == {"load", "relations", "plan", "compile"}
    assert all(s["seconds"] > 0 and s["peak_mb"] > 20 for s in wheel["stages"].values())
    assert cases[("stack", "naive", 5)]["outcome"] == "planned"
    # the wheel re-planned with the relations cache: a warm-up fills it, the next run is measured
    cached = [c for c in report["cases"] if c["mode"] == "cached"]
    assert len(cached) == 2 and cached[0].get("warm_up") and all(c["outcome"] == "planned" for c in cached)
    row = next(t for t in report["targets"] if t["target"] == "pattern wheel re-planned, relations cached (s)")
    assert row["goal"] == 0.2 and row["measured"] == cached[1]["pipeline_s"]
    assert [t["met"] for t in report["targets"]][1:3] == [None, None]    # 200 and 1000 parts not run
    real = [c for c in report["cases"] if c["family"] == "real_mesh" and c["mode"] == "pipeline"]
    assert len(real) == 4 and all(c["outcome"] == "planned" and c["parts"] == 2 for c in real)
    mobility = [c for c in report["cases"] if c["family"] == "real_mesh" and c["mode"] == "mobility"]
    assert len(mobility) == 4 and all(c["outcome"] == "measured" and "mobility" in c["stages"] for c in mobility)
    assert [t["target"] for t in report["targets"][-2:]] == [
        "real-mesh pair (automate_00255, 27648 triangles), load to plan (s)",
        "real-mesh pair (automate_00255, 27648 triangles), load to mobility (analyze --mobility) (s)"]
    assert (tmp_path / "b.json").read_text().startswith("{")
    assert all(set(t) >= {"name", "goal", "measured", "met", "naive_ratio"} for t in report["targets"])
    assert not any(c["mode"] == "naive" and c["family"] != "stack" for c in report["cases"])


def test_the_naive_ratio_is_read_beside_each_target():
    from archimedes.bench.run import _targets, format_targets

    def case(family, mode, relations, plan, outcome="planned", size=13, model=None):
        return {"family": family, "mode": mode, "size": size, "model": model, "parts": size, "outcome": outcome,
                "pipeline_s": relations + plan + 0.2,
                "stages": {s: {"seconds": v} for s, v in (("load", 0.1), ("relations", relations), ("plan", plan),
                                                          ("compile", 0.1)) if mode != "naive" or s != "compile"}}

    results = [case("pattern_wheel", "pipeline", 1.0, 2.0), case("pattern_wheel", "naive", 12.0, 90.0, "no plan"),
               case("stack", "pipeline", 1.0, 1.0, size=200), case("stack", "naive", 10.0, 30.0, size=200)]
    rows = {t["name"]: t for t in _targets(results)}
    wheel = rows["pattern wheel pipeline, model to every target (s)"]
    assert (wheel["naive_ratio"], wheel["naive_over"]) == (12.0, "relations")        # the baseline found no plan
    stack = rows["stack of 200 parts, pipeline (s)"]
    assert (stack["naive_ratio"], stack["naive_over"]) == (20.0, "relations and planning")
    assert rows["speed-up over the naive baseline at 200 parts (x)"]["measured"] == 20.0
    assert rows["stack of 1000 parts, pipeline (s)"]["naive_ratio"] is None
    text = "\n".join(format_targets({"targets": list(rows.values()), "exponents": {}}))
    assert "naive 20x as long (relations and planning)" in text
    over = dict(case("stack", "naive", 0.0, 0.0, "over the 120 s limit", size=200), limit_s=120.0)
    over["stages"] = {"load": {"seconds": 0.5}}
    rows = {t["name"]: t for t in _targets(results[:3] + [over])}
    speedup = rows["speed-up over the naive baseline at 200 parts (x)"]        # a lower bound
    assert speedup["measured"] == 59.8 and speedup["met"] and "at least" in speedup["naive_over"]


def test_a_case_over_its_limit_keeps_the_stages_it_finished():
    # the limit leaves a slow machine time for the imports and the load (a 3 s limit did
    # not, under the parallel tests), and the naive relations of 1000 parts take minutes
    # (those of 200 parts, and their planning, now finish in 12 to 25 s: the modeler and
    # the planner got faster, and a case of 200 parts once ended its planning in time)
    r = run_case({"family": "stack", "size": 1000, "mode": "naive"}, limit=15.0)
    assert r["outcome"] == "over the 15 s limit" and "load" in r["stages"] and "relations" not in r["stages"]


def test_the_multi_family_plans_past_the_cells_reach():
    """200 parts pinned from three sides: planned (the fixture-free orders are given up
    after ``escalate_nodes`` steps, not proved impossible, which took exponential time),
    and said to be out of the cell's reach, its compile stage not counted."""
    r = run_case({"family": "multi", "size": 200, "mode": "pipeline"}, limit=60.0)
    assert r["parts"] == 200
    assert r["outcome"].startswith("planned; not compiled: workcell 'adept_two_cell': no tool can grasp")
    assert set(r["stages"]) == {"load", "relations", "plan"}
