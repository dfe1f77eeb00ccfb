"""Archimedes: from the solid model of a finished assembly to an executable assembly plan.

The package follows the pipeline, one subpackage a stage::

    archimedes.model     the assembly input (YAML, CSG, meshes, DXF, scenes)
    archimedes.modeler   the geometric queries the planner asks (manifold3d)
    archimedes.viz       pictures and viewers of models

Lengths are millimetres throughout; see :mod:`archimedes.constants`.
"""

__version__ = "0.2.0"
