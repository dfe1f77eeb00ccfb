# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # The pattern wheel, from solid model to simulated assembly
#
# This notebook walks the paper's 13-part example through every stage of Archimedes:
# the model, the relations deduced from its geometry, the exploded view, the rules
# firing on a candidate sequence, the generic plan, the compiled V+ program, the PERT
# chart and the simulated cell. Everything it shows is computed as it runs.

# %%
from pathlib import Path

from IPython.display import SVG, Image, display

from archimedes.model import load_assembly
from archimedes.modeler import ManifoldModeler

work = Path("out") / "walkthrough"        # under the folder the notebook runs in
work.mkdir(parents=True, exist_ok=True)
asm = load_assembly("pattern_wheel")
modeler = ManifoldModeler(asm)
for name, part in asm.parts.items():
    props = modeler.properties(name)
    print(f"{name:<10} {part.category:<7} {part.material:<10} {props.mass:7.3f} g")

# %% [markdown]
# ## Relations: contacts, blocking, precedence and its kernel
#
# From the geometry alone: which parts touch, which block which along each candidate
# direction, the precedence order and its transitive reduction (the kernel).

# %%
from archimedes.relations import analyze, direction_name

rel = analyze(asm, modeler)
print("directions:", " ".join(direction_name(d) for d in rel.directions))
print(f"{rel.contacts.number_of_edges()} touching pairs, {rel.precedence.number_of_edges()} precedence "
      f"constraints, kernel of {rel.kernel.number_of_edges()} edges:")
for u, v in sorted(rel.kernel.edges()):
    print(f"  {u} before {v}")
assert rel.unidirectional and not rel.groups

# %% [markdown]
# ## The automatic exploded view
#
# Each part moves out along its removal direction by its level in the kernel.

# %%
from archimedes.relations.exploded import exploded_offsets
from archimedes.viz import Body, write_view
from archimedes.viz.colors import part_color

offsets = exploded_offsets(asm, rel)
bodies = [Body(p.name, p.design_vertices + offsets[p.name], p.faces, part_color(p), p.name)
          for p in asm.parts.values()]
png = write_view(bodies, work / "exploded.png", "pattern wheel: exploded view", "levels of the kernel", {},
                 elevation_deg=16)
display(Image(filename=str(png), width=420))

# %% [markdown]
# ## The rules on one candidate sequence
#
# The experta rule base judges each step: operators chosen, infeasibilities found,
# reorderings suggested. Here the weld is left to the end, and the weld-access rule
# objects: the cogs and the wheel would shade the seam from the laser.

# %%
from archimedes.expert import Evaluator

pins = ["pin_1", "pin_2", "pin_3", "pin_4"]
cogs = ["cog_1", "cog_2", "cog_3", "cog_4"]
weld_last = ["base_disk", "top_disk", *pins, "arbor", *cogs, "wheel", "washer", "weld:disk_weld"]
ev = Evaluator(asm, rel, modeler).evaluate(weld_last)
print("feasible:", ev.feasible)
print(ev.failure.infeasible[0]["reason"])
print("\n".join(ev.explain()[-6:]))

# %% [markdown]
# ## The generic plan
#
# The backtracking controller searches the order, tries the reorderings the rules
# suggest, designs the fixtures it needs (here a nest plate for the pins) and costs the
# result.

# %%
import archimedes

plan = archimedes.plan_assembly(asm)
plan = plan.to_file(work / "plan.yaml")            # and the nest plate's STL beside it
print(plan.text())

# %% [markdown]
# ## Compiled: Adept V+, and the PERT chart
#
# Each operator's skeleton is expanded for each target, with the workspace manager's
# layout, the grasp planner's grasps and the vision fits.

# %%
program = archimedes.compile_plan(plan, asm, out=work)   # every target; the files into work/
vplus = program.texts["vplus"].splitlines()
print("\n".join(vplus[:40]))
print(f"... {len(vplus)} lines in all")

# %%
display(SVG(filename=str(work / "pert" / "gantt.svg")))     # the precedence schedule
display(SVG(filename=str(work / "pert" / "robot.svg")))     # what one robot does

# %% [markdown]
# ## The simulated cell
#
# The `sim` program runs in pybullet with gravity and contacts; every part is then
# checked against its design pose. The frames are the cell at the end of some steps.

# %%
result = archimedes.simulate_program(program, out=work / "sim")
print(result.verdict)
for s in result.steps:
    print(f"  step {s['step']}: {s['operator']} {s['items']}: {s['status']}")
assert result.ok
frames = sorted((work / "sim").glob("step_*.png"))
for f in frames[:: max(1, len(frames) // 3)]:
    display(Image(filename=str(f), width=360))
