"""Stage 4: the planner (paper §IV) and its generic plan.

``plan_assembly(assembly, ...)`` returns a :class:`Plan` (schema ``archimedes.plan/2``)
with the fixtures it designed.

The plan types (:mod:`.plan`) import nothing of the search, so that the compiler and the
simulator can take a plan without loading the rule engine: the rest of this package is
imported when first named.
"""

from .plan import SCHEMA_ID, Fixture, Orientation, Plan, Step, Weld, schema, validate

_LAZY = {"plan_assembly": ".planning", "Controller": ".search", "PlanningError": ".search"}


def __getattr__(name):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Controller", "Fixture", "Orientation", "Plan", "PlanningError", "SCHEMA_ID", "Step", "Weld",
           "plan_assembly", "schema", "validate"]
