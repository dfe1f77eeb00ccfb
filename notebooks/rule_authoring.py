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
# # Writing a rule, for domain engineers
#
# Rules are Python files of experta rules, one engineering concern a file. The bundled
# ones live in `rules/`; yours can live in any folder given with `--rules DIR` (or the
# `rules:` list of a `--config` file). Here we add one rule from shop practice and watch
# the plan of the pattern wheel change.
#
# First, the plan as the bundled rules make it: the cogs go on before the disks are
# welded.

# %%
import textwrap
from pathlib import Path

import archimedes

asm = archimedes.load_assembly("pattern_wheel")
before = archimedes.plan_assembly(asm)
print(before.text())


def order(plan):
    return [s.weld.name if s.weld else "+".join(s.moving) for s in plan.steps]


print(order(before))

# %% [markdown]
# ## The rule
#
# *Weld spatter must not reach gear teeth: make every weld before a cog goes on.*
# A rule matches facts the planner declares for each step (`State`: the item coming
# in and what is placed; `Part`: its category; `WeldSeam`: the welds of the assembly)
# and records an `Infeasible` with a reason in plain words. Its docstring says where it
# comes from; its name starts with its module's name, so that no two rules collide.

# %%
rules = Path("out") / "my-rules"          # under the folder the notebook runs in
rules.mkdir(parents=True, exist_ok=True)
(rules / "shop.py").write_text(textwrap.dedent('''
    """Shop practice of our welding cell."""

    from archimedes.expert import RuleSet
    from archimedes.experta_compat import MATCH, TEST, Rule
    from archimedes.knowledge_base.facts import Infeasible, Part, State, WeldSeam


    class Shop(RuleSet):
        @Rule(State(step=MATCH.s, new=MATCH.p, placed=MATCH.placed),
              Part(name=MATCH.p, category="cog"),
              WeldSeam(weld=MATCH.w),
              TEST(lambda w, placed: f"weld:{w}" not in placed), salience=20)
        def shop_cogs_after_welds(self, s, p, w, placed):
            """A cog goes on only after every weld is made: spatter would reach its teeth
            (our cell's practice)."""
            self.record(Infeasible(step=s, kind="shop_practice", part=p, reason=(
                f"{p} is a cog and weld {w} is not made yet")))
'''))
print((rules / "shop.py").read_text())

# %% [markdown]
# ## The new plan
#
# The controller meets the infeasibility, backtracks, and finds the order that welds
# first. The explanation names the rule.

# %%
after = archimedes.plan_assembly(asm, rule_dirs=[str(rules)])
print(after.text())
print(order(after))
cogs = "cog_1+cog_2+cog_3+cog_4"
assert order(before).index(cogs) < order(before).index("disk_weld")
assert order(after).index("disk_weld") < order(after).index(cogs)

# %% [markdown]
# The same from the command line:
#
#     archimedes rules --rules my-rules            # the new rule is listed with its salience
#     archimedes plan pattern_wheel --rules my-rules --explain
#
# To switch a rule off without deleting it, name it under `disabled_rules:` in a config
# file and pass `--config`.

# %%
from archimedes.expert.engine import all_rules

print([name for module, name, _ in all_rules([str(rules)]) if module == "shop"])
