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
# # Batch runs: many models, in parallel, resumable
#
# `archimedes batch` plans (and optionally compiles) every model it is given, each in
# its own process under its own timeout; a broken model gives a record, never a stopped
# batch. Here: a few generated models, two of them broken on purpose, and a library
# entry.

# %%
import csv
from pathlib import Path

import yaml

from archimedes.batch import run_batch
from archimedes.model.generate import FAMILIES

work = Path("out") / "batch"              # under the folder the notebook runs in
models = work / "models"
models.mkdir(parents=True, exist_ok=True)
for n in (3, 5, 7):
    (models / f"stack_{n}.yaml").write_text(yaml.safe_dump(FAMILIES["stack"](n)))
(models / "broken.yaml").write_text("units: mm\nparts: [\n")
(models / "overlap.yaml").write_text(yaml.safe_dump({"units": "mm", "parts": [
    {"name": "a", "shape": {"box": [10, 10, 10]}},
    {"name": "b", "shape": {"box": [10, 10, 10]}, "pose": {"translate": [4, 0, 0]}}]}))

summary = run_batch([str(models), "tall_stack"], work / "out", jobs=2, timeout=300)
print(summary["counts"])

# %% [markdown]
# ## The summary
#
# `summary.csv` (and `summary.json`) has one row a model: its status, the stage it
# stopped in and why, its plan's cost and the seconds of each stage.

# %%
with open(work / "out" / "summary.csv") as fh:
    for row in csv.DictReader(fh):
        print(f"{row['model']:<12} {row['status']:<10} {row['parts']:>3} parts  cost {row['cost'] or '-':>5}  "
              f"{row['total_s']:>6} s  {row['error'][:70]}")

# %% [markdown]
# ## Resuming
#
# A second run reuses every result whose inputs, rules and settings are unchanged.

# %%
again = run_batch([str(models), "tall_stack"], work / "out", jobs=2, timeout=300)
print(f"reused {again['reused']}, ran {again['ran']}")
assert again["ran"] == 0

# %% [markdown]
# ## On a Dask cluster
#
# With `--scheduler tcp://HOST:8786` (here a local cluster) the same jobs go to the
# cluster's workers through `Client.map`; the results are the same files.

# %%
from distributed import LocalCluster

with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                  local_directory=str(work / "dask")) as cluster:
    on_dask = run_batch([str(models)], work / "dask", scheduler=cluster.scheduler_address)
print(on_dask["counts"])
same = all((work / "out" / m / "plan.yaml").read_bytes() == (work / "dask" / m / "plan.yaml").read_bytes()
           for m in ("stack_3", "stack_5", "stack_7"))
print("the same plans as the local pool:", same)
assert same
