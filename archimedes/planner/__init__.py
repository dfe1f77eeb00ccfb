"""Stage 4: the planner (paper §IV) and its generic plan.

``plan_assembly(assembly, ...)`` returns the plan data (schema ``archimedes.plan/2``)
and the fixtures it designed.
"""

from .plan import SCHEMA_ID, schema, validate
from .planning import plan_assembly
from .search import Controller, PlanningError

__all__ = ["Controller", "PlanningError", "SCHEMA_ID", "plan_assembly", "schema", "validate"]
