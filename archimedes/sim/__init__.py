"""Stage 6: executing compiled programs in a pybullet workcell.

:mod:`.simulate` runs a plan's ``sim`` or V+ program in the cell (:mod:`.cell`, with
collision pieces from :mod:`.shapes`), step by step through :mod:`.execute` or the V+
interpreter :mod:`.vplus`, judges every step against the design poses and draws it
(:mod:`.record`). The ``sim`` target's programs are read by :mod:`.program`.
"""

from .program import Command, SimProgram, parse_program

__all__ = ["Command", "SimProgram", "parse_program"]
