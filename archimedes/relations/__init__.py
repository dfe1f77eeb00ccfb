"""Stage 2: part relationships deduced from the geometry (paper section III).

``analyze(assembly, modeler)`` returns :class:`Relations`; ``exploded_view`` lays the
parts out as the paper's Figure 2.
"""

from .analysis import Group, Relations, analyze, direction_name, linear_extensions

__all__ = ["Group", "Relations", "analyze", "direction_name", "linear_extensions"]
