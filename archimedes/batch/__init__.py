"""Batch plan generation: many models in parallel, on this machine or a Dask cluster.

:func:`run_batch` finds the models (:mod:`.inputs`), makes a job of each (:mod:`.job`),
and runs them, resumably, writing one folder a model and a summary (:mod:`.run`).
"""

from .run import run_batch

__all__ = ["run_batch"]
