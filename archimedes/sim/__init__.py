"""Stage 6 (in progress): executing compiled programs in a pybullet workcell.

So far: the reader of the ``sim`` target's programs (:mod:`.program`), and the SCARA's
URDF in ``knowledge_base/scara.urdf`` (checked against the kinematic model).
"""

from .program import Command, SimProgram, parse_program

__all__ = ["Command", "SimProgram", "parse_program"]
