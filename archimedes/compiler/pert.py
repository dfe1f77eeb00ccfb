"""PERT and the critical path (paper §V: "PERT diagrams ... material requirement dates
and identification of critical paths").

Tasks are the plan's steps, with durations; ``edges`` say which must finish before which
starts. The forward pass gives each task's earliest start and finish, the backward pass
its latest, and the slack between them; the tasks with no slack form the critical path.
A part is needed by the latest start of the first step that moves it.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx


@dataclass(frozen=True)
class Schedule:
    durations: dict[int, float]
    earliest_start: dict[int, float]
    earliest_finish: dict[int, float]
    latest_start: dict[int, float]
    latest_finish: dict[int, float]
    makespan: float
    critical_path: list[int]

    def slack(self, task: int) -> float:
        return self.latest_start[task] - self.earliest_start[task]


def schedule(durations: dict[int, float], edges) -> Schedule:
    """The critical-path schedule of ``durations`` (task -> s) under ``edges`` (u before v)."""
    g = nx.DiGraph()
    g.add_nodes_from(durations)
    g.add_edges_from((int(u), int(v)) for u, v in edges)
    if not nx.is_directed_acyclic_graph(g):
        raise ValueError("the step order has a cycle")
    order = list(nx.lexicographical_topological_sort(g))
    es, ef = {}, {}
    for t in order:
        es[t] = max((ef[p] for p in g.predecessors(t)), default=0.0)
        ef[t] = es[t] + durations[t]
    makespan = max(ef.values(), default=0.0)
    lf, ls = {}, {}
    for t in reversed(order):
        lf[t] = min((ls[s] for s in g.successors(t)), default=makespan)
        ls[t] = lf[t] - durations[t]
    eps = 1e-9
    critical = [t for t in order if abs(ls[t] - es[t]) < eps]
    # the critical path: follow zero-slack tasks that meet end to start
    path, t = [], next((t for t in order if abs(es[t]) < eps and t in critical), None)
    while t is not None:
        path.append(t)
        t = next((s for s in sorted(g.successors(t)) if s in critical and abs(es[s] - ef[t]) < eps), None)
    return Schedule(dict(durations), es, ef, ls, lf, makespan, path)


def one_robot(order: list[int], durations: dict[int, float], tools: dict[int, str], ups: dict[int, tuple],
              labels: dict[int, tuple[str, str]], change_s: float, invert_s: float,
              turn_s: dict[int, float] | None = None) -> list[dict]:
    """What one robot does, in the plan's order: each step after the one before it, with
    a tool change between steps that use different tools and a turn of the work where
    the orientation changes (``turn_s``: a step's own turn, the plan's ``reorient``;
    else ``invert_s``). Rows as :func:`~archimedes.viz.charts.gantt_svg` reads them;
    the last row's ``earliest_finish`` is the robot's time."""
    rows, t, tool, up = [], 0.0, None, ups[order[0]] if order else None

    def task(step, operator, parts, seconds, setup=False):
        nonlocal t
        rows.append({"step": step, "operator": operator, "parts": parts, "duration_s": seconds,
                     "earliest_start": round(t, 6), "earliest_finish": round(t + seconds, 6),
                     "slack": 0.0, "critical": False, "setup": setup})
        t += seconds

    for i in order:
        if ups[i] != up:
            task("", "turn", "the work, " + " ".join(f"{x:g}" for x in ups[i]) + " up",
                 (turn_s or {}).get(i, invert_s), True)
            up = ups[i]
        if tool is not None and tools[i] != tool:
            task("", "tool change", f"{tool} -> {tools[i]}", change_s, True)
        tool = tools[i]
        task(i, *labels[i], durations[i])
    return rows


def parts_needed_by(steps, sched: Schedule) -> dict[str, float]:
    """For each part, the latest time its step (a plan :class:`Step`) may start: when
    it must be at hand."""
    out: dict[str, float] = {}
    for s in steps:
        for p in s.moving:
            out.setdefault(p, sched.latest_start[s.index])
    return out
