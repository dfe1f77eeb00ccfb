"""``archimedes bench``: stage times and memory over growing assemblies, against targets.

Each case (a family, a size, the real pipeline or the naive baseline) runs in its own
process (:mod:`.worker`), so imports are not timed, memory is the case's own, and a case
over the time limit is stopped with the stages it finished kept. Larger sizes of a case
that hit the limit are not tried.
"""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import time

import numpy as np

from ..fileio import atomic_write

STAGES = ("load", "relations", "plan", "compile", "simulate", "mobility")
TARGETS = {"wheel_pipeline_s": 0.3, "wheel_cached_s": 0.2, "parts_200_s": 3.0, "parts_1000_s": 30.0, "exponent": 1.2,
           "speedup_200": 10.0, "real_pair_plan_s": 1.0, "real_pair_mobility_s": 2.0, "multi_1000_plan_s": 60.0}
# real CAD exports from parts_library/ (AutoMate plug/socket pairs, 1.5k to 27k triangles)
REAL_MESH = ("automate_00014", "automate_00437", "automate_00077", "automate_00255")


def run_case(case: dict, limit: float) -> dict:
    """Run one case in a child process; the stages it finished within ``limit`` seconds."""
    proc = subprocess.Popen([sys.executable, "-P", "-m", "archimedes.bench.worker", json.dumps(case)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout] + [lines.put(None)], daemon=True).start()
    result = dict(case, stages={}, outcome=None, parts=None)
    deadline = time.monotonic() + limit
    while True:
        try:
            line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            proc.kill()
            result["outcome"] = f"over the {limit:g} s limit"
            break
        if line is None:
            break
        data = json.loads(line)
        if "stage" in data:
            result["stages"][data.pop("stage")] = data
        else:
            result["stages"].pop(data.pop("failed_stage", None), None)      # timed, but it failed
            result.update(data)
    proc.wait()
    if result["outcome"] is None:
        err = proc.stderr.read().strip().splitlines()
        result["outcome"] = f"failed: {err[-1] if err else proc.returncode}"
    timed = [s for s in ("relations", "plan", "compile") if s in result["stages"]]
    result["pipeline_s"] = round(sum(result["stages"][s]["seconds"] for s in ["load", *timed]
                                     if s in result["stages"]), 4)
    result["peak_mb"] = max((s["peak_mb"] for s in result["stages"].values()), default=None)
    return result


def growth_exponent(points: list[tuple[int, float]]) -> float | None:
    """The least-squares slope of log(time) on log(parts), over cases above 10 ms."""
    pts = [(n, t) for n, t in points if n and t and t > 0.01]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return round(float(np.polyfit(x, y, 1)[0]), 2)


def run_bench(sizes=(13, 50, 200, 1000), families=("stack", "multi"), naive: bool = True,
              simulate: bool = False, limit: float = 120.0, out=None, echo=print, real_mesh: bool = True,
              progress=None, naive_models: bool = True) -> dict:
    """Every case in its own process, a row each as it ends (``echo``); ``progress`` is
    told of each case as it starts, so that a long one is never silence. With ``naive``,
    the baseline runs on every family size, and with ``naive_models`` also on the wheel
    and the largest real pair (the wheel's takes about 100 s)."""
    import tempfile

    cache_dir = tempfile.mkdtemp(prefix="archimedes-bench-cache-")
    # the wheel cold; then re-planned twice with the relations cache (the first run fills
    # it, the second is the one a domain engineer waits for after a rule edit)
    cases = [{"family": "pattern_wheel", "size": 13, "mode": "pipeline", "simulate": simulate},
             {"family": "pattern_wheel", "size": 13, "mode": "cached", "cache_dir": cache_dir, "warm_up": True},
             {"family": "pattern_wheel", "size": 13, "mode": "cached", "cache_dir": cache_dir}]
    if naive and naive_models:        # the baseline beside the wheel's targets
        cases.append({"family": "pattern_wheel", "size": 13, "mode": "naive"})
    if real_mesh:
        cases += [{"family": "real_mesh", "size": 2, "mode": "pipeline", "model": m} for m in REAL_MESH]
        cases += [{"family": "real_mesh", "size": 2, "mode": "mobility", "model": m} for m in REAL_MESH]
        if naive and naive_models:    # and beside the largest pair's
            cases.append({"family": "real_mesh", "size": 2, "mode": "naive", "model": REAL_MESH[-1]})
    for family in families:
        for mode in ("pipeline", "naive") if naive else ("pipeline",):
            cases += [{"family": family, "size": n, "mode": mode} for n in sizes]
    results, hit_limit = [], set()
    for case in cases:
        key = (case["family"], case["mode"])
        if key in hit_limit:
            results.append(dict(case, stages={}, parts=None, outcome="not run: a smaller size hit the limit",
                                pipeline_s=None, peak_mb=None))
            continue
        if progress:
            what = case.get("model") or f"{case['size']} parts"
            progress(f"  running {case['family']} {case['mode']} ({what}; at most {limit:g} s) ...")
        r = dict(run_case(case, limit), limit_s=limit)
        if r["outcome"].startswith("over"):
            hit_limit.add(key)
        results.append(r)
        echo(_row(r))
    import shutil

    shutil.rmtree(cache_dir, ignore_errors=True)
    report = {"schema": "archimedes.bench/1", "limit_s": limit, "cases": results,
              "exponents": _exponents(results), "targets": _targets(results)}
    if out:
        atomic_write(out, json.dumps(report, indent=2, sort_keys=True) + "\n")
    return report


def _exponents(results) -> dict:
    out = {}
    for family in sorted({r["family"] for r in results if r["family"] not in ("pattern_wheel", "real_mesh")}):
        for mode in ("pipeline", "naive"):
            for stage in ("relations", "plan"):
                pts = [(r["parts"], r["stages"][stage]["seconds"]) for r in results
                       if r["family"] == family and r["mode"] == mode and stage in r["stages"]]
                e = growth_exponent(pts)
                if e is not None:
                    out[f"{family}/{mode}/{stage}"] = e
    return out


def _find(results, family, mode, near):
    rs = [r for r in results if r["family"] == family and r["mode"] == mode and r["size"] == near]
    return rs[0] if rs else None


def _reasoning_s(r) -> float | None:
    """Relations and planning (s): the stages the naive baseline does its own way."""
    return sum(r["stages"][s]["seconds"] for s in ("relations", "plan")) \
        if r and all(s in r["stages"] for s in ("relations", "plan")) else None


def _naive_ratio(results, r) -> tuple[float | None, str | None]:
    """How many times longer the naive baseline took than case ``r`` on the same model,
    and over what: relations and planning when the baseline planned it too, else the
    relations alone (its planner designs no fixtures, so it fails where ours plans).
    ``(None, None)``: the baseline was not run on that model, or did not finish."""
    if r is None:
        return None, None
    slow = next((x for x in results if x["mode"] == "naive" and x["family"] == r["family"]
                 and x["size"] == r["size"] and x.get("model") == r.get("model")), None)
    if slow is None:
        return None, None
    if str(slow.get("outcome", "")).startswith("over") and _reasoning_s(r):
        # stopped at its limit: at least the limit less its load, over ours
        spent = slow["limit_s"] - slow["stages"].get("load", {}).get("seconds", 0.0)
        return round(spent / _reasoning_s(r), 1), "relations and planning, at least: the baseline ran over its limit"
    if str(slow.get("outcome", "")).startswith("planned"):
        a, b, over = _reasoning_s(r), _reasoning_s(slow), "relations and planning"
    else:
        (a, b), over = [x["stages"].get("relations", {}).get("seconds") for x in (r, slow)], "relations"
    return (round(b / a, 1), over) if a and b else (None, None)


def _targets(results) -> list[dict]:
    """Each target with what was measured, whether it is met (None: not measured), and
    the naive baseline's time over ours on the same model (``naive_ratio``)."""
    rows = []

    def row(name, goal, measured, met, case=None):
        ratio, over = _naive_ratio(results, case)
        rows.append({"name": name, "target": name, "goal": goal, "measured": measured, "met": met,
                     "naive_ratio": ratio, "naive_over": over})

    def add(name, goal, value, better="lower", case=None):
        row(name, goal, value, None if value is None else (value <= goal if better == "lower" else value >= goal),
            case)

    wheel = _find(results, "pattern_wheel", "pipeline", 13)
    add("pattern wheel pipeline, model to every target (s)", TARGETS["wheel_pipeline_s"],
        wheel["pipeline_s"] if wheel and "compile" in wheel["stages"] else None, case=wheel)
    limit = max((r.get("limit_s") or 0) for r in results) or None
    for n, key in ((200, "parts_200_s"), (1000, "parts_1000_s")):
        r = _find(results, "stack", "pipeline", n)
        if r and "compile" in r["stages"]:
            add(f"stack of {n} parts, pipeline (s)", TARGETS[key], r["pipeline_s"], case=r)
        elif r and r["outcome"].startswith("over") and limit and limit >= TARGETS[key]:
            row(f"stack of {n} parts, pipeline (s)", TARGETS[key], f"> {limit:g}", False)   # stopped past the goal
        else:
            add(f"stack of {n} parts, pipeline (s)", TARGETS[key], None)
    # the multi family (blocks pinned from three sides): planned at every size, and the
    # largest quickly; its rows outgrow the cell's reach past 50 parts, so planning is timed
    multi = [r for r in results if r["family"] == "multi" and r["mode"] == "pipeline"]
    if multi:
        planned = sum(r["outcome"].startswith("planned") for r in multi)
        row("multi family, sizes planned", len(multi), planned, planned == len(multi))
    r = _find(results, "multi", "pipeline", 1000)
    add("multi family of 1000 parts, load to plan (s)", TARGETS["multi_1000_plan_s"],
        round(sum(r["stages"][s]["seconds"] for s in ("load", "relations", "plan")), 4)
        if r and r["outcome"].startswith("planned") else None)
    exps = _exponents(results)
    worst = max((v for k, v in exps.items() if "/pipeline/" in k), default=None)
    add("growth of relations and planning (exponent)", TARGETS["exponent"], worst)
    smart = _find(results, "stack", "pipeline", 200)
    add("speed-up over the naive baseline at 200 parts (x)", TARGETS["speedup_200"],
        _naive_ratio(results, smart)[0], better="higher", case=smart)
    warm = [r for r in results if r["mode"] == "cached" and not r.get("warm_up")]
    add("pattern wheel re-planned, relations cached (s)", TARGETS["wheel_cached_s"],
        warm[0]["pipeline_s"] if warm and "compile" in warm[0]["stages"] else None,
        case=dict(warm[0], family="pattern_wheel") if warm else None)
    for last, what, key in (("plan", "plan", "real_pair_plan_s"), ("mobility", "mobility (analyze --mobility)",
                                                                   "real_pair_mobility_s")):
        real = [r for r in results if r["family"] == "real_mesh" and last in r["stages"]]
        largest = max(real, key=lambda r: r.get("triangles") or 0, default=None)
        add(f"real-mesh pair ({largest['model']}, {largest['triangles']} triangles), load to {what} (s)"
            if largest else f"real-mesh pair, load to {what} (s)", TARGETS[key],
            round(sum(largest["stages"][s]["seconds"] for s in ("load", "relations", last)), 4) if largest else None,
            case=largest if last == "plan" else None)
    return rows


def _row(r) -> str:
    cells = [f"{r['family']:<13} {r['mode']:<8} {str(r['parts'] or '-'):>5}"]
    for s in STAGES:
        v = r["stages"].get(s, {}).get("seconds")
        cells.append(f"{v:>9.3f}" if v is not None else f"{'-':>9}")
    peak = r.get("peak_mb")
    cells.append(f"{peak:>8.0f}" if peak else f"{'-':>8}")
    what = f" ({r['model']}, {r['triangles']} triangles)" if r.get("model") and r.get("triangles") else ""
    return " ".join(cells) + f"  {r['outcome']}{what}"


def header() -> str:
    return (f"{'family':<13} {'mode':<8} {'parts':>5} " + " ".join(f"{s + ' s':>9}" for s in STAGES)
            + f" {'peak MB':>8}  outcome")


def format_targets(report: dict) -> list[str]:
    lines = ["targets:"]
    for t in report["targets"]:
        state = {True: "met", False: "MISSED", None: "not measured"}[t["met"]]
        ratio = t.get("naive_ratio")
        beside = f"  naive {ratio:g}x as long ({t['naive_over']})" if ratio is not None and "naive" not in t["name"] \
            else ""
        lines.append(f"  {t['target']:<52} goal {t['goal']:>6g}  measured "
                     f"{'-' if t['measured'] is None else t['measured']:>8}  {state:<12}{beside}")
    if report["exponents"]:
        lines.append("growth exponents (time ~ parts^k): " + ", ".join(
            f"{k} {v:g}" for k, v in sorted(report["exponents"].items())))
    return lines
