"""The production-planning target (paper §V: "PERT diagrams ... material requirement
dates and identification of critical paths"): it writes files rather than a program."""

from __future__ import annotations

import json
from pathlib import Path

from archimedes.compiler.pert import one_robot, parts_needed_by, schedule
from archimedes.fileio import atomic_write
from archimedes.viz.charts import gantt_svg, network_svg


def write(plan, params: dict, tools: dict[int, str], out_dir: Path) -> list[str]:
    """The production-planning target: the precedence schedule with its critical path
    (as many robots as the precedence allows, no tool changes), the one-robot schedule
    (the plan's order with its tool changes and turns, ``tools``: step -> tool), and when
    each part is needed."""
    import csv
    import io

    durations = {s.index: s.duration_s for s in plan.steps}
    sched = schedule(durations, plan.precedence)
    needed = parts_needed_by(plan.steps, sched)
    rows = []
    for s in plan.steps:
        i = s.index
        rows.append({"step": i, "operator": s.operator, "parts": " ".join(s.items),
                     "duration_s": durations[i], "earliest_start": sched.earliest_start[i],
                     "earliest_finish": sched.earliest_finish[i], "latest_start": sched.latest_start[i],
                     "latest_finish": sched.latest_finish[i], "slack": round(sched.slack(i), 6),
                     "critical": i in sched.critical_path})
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["step"], lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    d = params["durations"]
    robot = one_robot([s.index for s in plan.steps], durations, tools, {s.index: s.orientation.up for s in plan.steps},
                      {r["step"]: (r["operator"], r["parts"]) for r in rows}, d["tool_change"], d["invert"],
                      {s.index: s.reorient.duration_s for s in plan.steps if s.reorient})
    robot_s = robot[-1]["earliest_finish"] if robot else 0.0
    files = {"schedule.csv": buf.getvalue(),
             "schedule.json": json.dumps({"makespan_s": sched.makespan, "critical_path": sched.critical_path,
                                          "steps": rows, "parts_needed_by_s": needed,
                                          "one_robot": {"makespan_s": robot_s, "tasks": robot}},
                                         indent=2, sort_keys=True) + "\n"}
    mermaid = ["gantt", f"    title {plan.assembly}: assembly schedule", "    dateFormat X", "    axisFormat %s"]
    for r in rows:
        tag = "crit, " if r["critical"] else ""
        mermaid.append(f"    step {r['step']} {r['operator']} : {tag}s{r['step']}, {r['earliest_start']:g}, {r['duration_s']:g}s")
    files["gantt.mmd"] = "\n".join(mermaid) + "\n"
    out = []
    for name, text in files.items():
        atomic_write(out_dir / name, text)
        out.append(str(out_dir / name))
    # the critical path's length: steps run at the same time where the precedence
    # allows, and tool changes are not counted; one robot takes robot_s
    span = f"critical path {sched.makespan:g} s"
    atomic_write(out_dir / "gantt.svg", gantt_svg(rows, f"{plan.assembly}: precedence schedule, {span} "
                                                        f"(one robot: {robot_s:g} s, robot.svg)"))
    atomic_write(out_dir / "robot.svg", gantt_svg(robot, f"{plan.assembly}: one robot, {robot_s:g} s",
                                                  "time (s); grey: tool changes and turns of the work"))
    atomic_write(out_dir / "pert.svg", network_svg(rows, plan.precedence, sched.critical_path,
                                                   f"{plan.assembly}: PERT network, {span} (red)"))
    return out + [str(out_dir / f) for f in ("gantt.svg", "robot.svg", "pert.svg")]
