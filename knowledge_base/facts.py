"""The typed facts of the knowledge base.

Geometry is computed in numpy and manifold3d and only its *relations* are declared here,
as small hashable values (names, tuples, numbers), never arrays. Most facts carry the
``step`` of the candidate sequence they describe; directions are unit vectors in the
design frame, rounded to 1e-9.

Rule files import these with ``from archimedes.knowledge_base.facts import *``.
"""

from archimedes.experta_compat import Fact, Field
from archimedes.transforms import direction_name as _dir

# a list of more names than this (the parts placed at step 900) is written as its first
# ones and a count, in the sentences and in the facts as declared: a firing's words would
# be a page long, and a plan's size grow with the square of its parts
LONG_LIST = 20


def _and(names) -> str:
    names = [str(n) for n in names]
    if len(names) > LONG_LIST:
        names = names[:LONG_LIST - 1] + [f"{len(names) - LONG_LIST + 1} others"]
    names = ["the table" if n == "table" else n for n in names]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1] if names else "nothing"


def sentence(fact) -> str:
    """The fact in plain words (``--explain``); a fact type without its own sentence
    is written as ``Name(key=value, ...)``."""
    say = getattr(fact, "sentence", None)
    if say is not None:
        return say()
    items = ", ".join(f"{k}={v!r}" for k, v in fact.as_dict().items() if not str(k).startswith("__"))
    return f"{type(fact).__name__}({items})"


__all__ = [
    "Part", "Fit", "Entry", "AlignedHoles", "WeldSeam", "WeldVisibility", "Welded",
    "Supported", "Column", "BelowSupport", "State", "Orientation", "Operator", "Infeasible",
    "Reorder", "Placed", "Param", "Chosen",
]


class Chosen(Fact):
    """An operator has been chosen for ``step`` (it may later be grouped into a multi-
    operator, so rules test this rather than the Operator fact)."""

    step = Field(int, mandatory=True)

    def sentence(self) -> str:
        return f"an operator is chosen for step {self['step']}"



class Param(Fact):
    """A domain parameter from ``knowledge_base/*.yaml``: ``section.key = value``."""

    section = Field(str, mandatory=True)
    key = Field(str, mandatory=True)
    value = Field(object, mandatory=True)

    def sentence(self) -> str:
        return f"the parameter {self['section']}.{self['key']} is {self['value']!r}"



class Part(Fact):
    """A part of the assembly: its category, material and shape signature (identical
    parts share a signature)."""

    name = Field(str, mandatory=True)
    category = Field(str, mandatory=True)
    material = Field(str, default="")
    signature = Field(str, default="")

    def sentence(self) -> str:
        return f"{self['name']} is a {self['category']}" + (f" of {self['material']}" if self.get('material') else "")





class Fit(Fact):
    """At ``step`` the new part has cylindrical fits with the placed parts ``others``;
    ``role`` is peg (the new part goes into their holes) or hole (it goes onto their
    pegs); ``vertical`` says the fits' axes are along a way the robot can insert: within
    25 deg of the current up direction, or within the workcell's approach cone (a
    six-axis arm's side insertion)."""

    step = Field(int, mandatory=True)
    part = Field(str, mandatory=True)
    others = Field(tuple, mandatory=True)
    role = Field(str, mandatory=True)
    vertical = Field(bool, default=False)

    def sentence(self) -> str:
        return (f"{self['part']} goes as a peg into the holes of {_and(self['others'])}" if self['role'] == "peg" else f"{self['part']} goes with its hole onto {_and(self['others'])}") + (", along the vertical" if self.get('vertical') else ", across the vertical")




class Entry(Fact):
    """At ``step`` the new part can come into place along ``direction`` (its approach);
    ``from_above`` says the approach points down in the world, within the workcell's
    ``robot.approach_cone_deg`` of straight down: the robot can do it (a SCARA, only
    straight down)."""

    step = Field(int, mandatory=True)
    part = Field(str, mandatory=True)
    direction = Field(tuple, mandatory=True)
    from_above = Field(bool, mandatory=True)

    def sentence(self) -> str:
        return f"{self['part']} comes in along {_dir(self['direction'])}" + (", from above" if self['from_above'] else ", not from above")



class AlignedHoles(Fact):
    """Parts ``parts`` (two disks to be welded) have holes that must stay aligned; the
    ``pins`` pass through the holes of both."""

    parts = Field(tuple, mandatory=True)
    pins = Field(tuple, mandatory=True)
    weld = Field(str, default="")

    def sentence(self) -> str:
        return f"the holes of {_and(self['parts'])} must stay aligned for {_and(self['pins'])}"



class WeldSeam(Fact):
    """A weld specification: the parts it joins and its spot points."""

    weld = Field(str, mandatory=True)
    parts = Field(tuple, mandatory=True)
    points = Field(tuple, mandatory=True)

    def sentence(self) -> str:
        return f"weld {self['weld']} joins {_and(self['parts'])} at {len(self['points'])} spots"



class WeldVisibility(Fact):
    """At ``step`` the weld's spots can (or cannot) be seen by the laser from inside its
    approach cone; ``blockers`` are the parts and fixtures in the way."""

    step = Field(int, mandatory=True)
    weld = Field(str, mandatory=True)
    visible = Field(bool, mandatory=True)
    blockers = Field(tuple, default=())

    def sentence(self) -> str:
        seen = "can" if self["visible"] else "cannot"
        blockers = f" ({_and(self['blockers'])} in the way)" if self.get("blockers") else ""
        return f"the laser {seen} see every spot of weld {self['weld']}{blockers}"



class Welded(Fact):
    """The weld has been made (its parts are now rigidly joined)."""

    weld = Field(str, mandatory=True)

    def sentence(self) -> str:
        return f"weld {self['weld']} is made"




class Supported(Fact):
    """At ``step`` the new part rests on ``on`` (placed parts, or the table) and is or is
    not held sideways (``held``: in a vertical fit, or blocked in every horizontal
    direction)."""

    step = Field(int, mandatory=True)
    part = Field(str, mandatory=True)
    on = Field(tuple, mandatory=True)
    held = Field(bool, mandatory=True)

    def sentence(self) -> str:
        return f"{self['part']} rests on {_and(self['on'])}" + (" and is held sideways" if self['held'] else " and is not held sideways")



class Column(Fact):
    """At ``step`` the parts ``parts`` (the new part on top) stand as one free column: not
    held sideways. ``height`` and ``diameter`` (of its footprint) in mm; ``margin`` the
    distance of the centre of mass's projection inside the support polygon (mm) and
    ``tip_angle_deg`` the tilt that would topple it; ``on_table`` says its bottom part
    stands on the table (or the fixture), not on other parts."""

    step = Field(int, mandatory=True)
    top = Field(str, mandatory=True)
    parts = Field(tuple, mandatory=True)
    height = Field(float, mandatory=True)
    diameter = Field(float, mandatory=True)
    margin = Field(float, mandatory=True)
    tip_angle_deg = Field(float, mandatory=True)
    on_table = Field(bool, default=True)

    def sentence(self) -> str:
        return f"{_and(self['parts'])} stand as a free column {self['height']:.3g} mm high on a {self['diameter']:.3g} mm footprint, toppling past {self['tip_angle_deg']:.3g} deg"



class SidePush(Fact):
    """At ``step`` the new part goes into its fit along ``direction``, more than 25 deg
    off straight down (a six-axis arm's side insertion), so the guarded move pushes the
    work sideways; ``held`` says whether ``base``, the part the work stands on, is held
    against that by a fixture (a cradle or a nest's pocket) rather than by its friction
    on the table alone."""

    step = Field(int, mandatory=True)
    part = Field(str, mandatory=True)
    base = Field(str, mandatory=True)
    direction = Field(tuple, mandatory=True)
    held = Field(bool, mandatory=True)

    def sentence(self) -> str:
        held = "held by a fixture" if self['held'] else "held by its friction on the table alone"
        return f"{self['part']} is pushed in sideways, and {self['base']}, which the work stands on, is {held}"


class BelowSupport(Fact):
    """At ``step`` the new part would reach ``depth`` mm below the support surface."""

    step = Field(int, mandatory=True)
    part = Field(str, mandatory=True)
    depth = Field(float, mandatory=True)

    def sentence(self) -> str:
        return f"{self['part']} would reach {self['depth']:.3g} mm below the support surface"



class State(Fact):
    """The partial assembly at ``step``: what is placed, the item being added (a part,
    or ``weld:<name>``), its kind (part or weld) and the orientation."""

    step = Field(int, mandatory=True)
    placed = Field(tuple, mandatory=True)
    new = Field(str, mandatory=True)
    kind = Field(str, mandatory=True)
    orientation = Field(str, mandatory=True)
    loose = Field(tuple, default=())

    def sentence(self) -> str:
        return f"at step {self['step']} {self['new']} comes in, {self['orientation']}, onto " + (_and(self['placed']) if self['placed'] else "an empty station")



class Orientation(Fact):
    """The assembly's orientation: ``upright`` (design +z up) or ``inverted``."""

    value = Field(str, mandatory=True)

    def sentence(self) -> str:
        return f"the assembly stands {self['value']}"




class Placed(Fact):
    """A part, or a made weld, went into the partial assembly at ``step``, right
    ``after`` the step before it (``step - 1``; -1 for the first): rules join
    consecutive steps on ``after`` instead of testing ``s2 == s1 + 1`` over every pair."""

    item = Field(str, mandatory=True)
    step = Field(int, mandatory=True)
    after = Field(int, mandatory=True)

    def sentence(self) -> str:
        return f"{self['item']} went in at step {self['step']}"



class Operator(Fact):
    """The operation chosen for a step (or a run of steps, for a multi- operator).

    ``kind``: place, insert, multi-insert, onsert, multi-onsert or weld; ``parts`` the
    moving parts, ``base`` the parts they join, ``direction`` the approach (design
    frame), ``weld`` and ``surfaces`` for a weld."""

    first_step = Field(int, mandatory=True)
    last_step = Field(int, mandatory=True)
    kind = Field(str, mandatory=True)
    parts = Field(tuple, mandatory=True)
    base = Field(tuple, default=())
    direction = Field(tuple, default=())
    signature = Field(str, default="")
    weld = Field(str, default="")
    surfaces = Field(tuple, default=())

    def sentence(self) -> str:
        return f"{self['kind']} {_and(self['parts'])}" + (f" along {_dir(self['direction'])}" if self.get('direction') else "")



class Infeasible(Fact):
    """The step cannot be done as the sequence stands: ``kind`` names the concern
    (toppling, unsupported, shift, weld_before_pins, weld_access, support_surface,
    no_entry, ...), ``part`` the item at fault, ``reason`` says why in plain words."""

    step = Field(int, mandatory=True)
    kind = Field(str, mandatory=True)
    part = Field(str, mandatory=True)
    reason = Field(str, mandatory=True)

    def sentence(self) -> str:
        return f"{self['part']} is infeasible at step {self['step']} ({self['kind']}): {self['reason']}"



class Reorder(Fact):
    """A way to derive a new candidate from an infeasible one: ``invert`` the sequence,
    move ``target`` as ``earliest`` or ``latest`` as the precedence allows, or ``turn``
    the partial assembly so that the design axis ``up`` points up before ``target``
    comes in."""

    step = Field(int, mandatory=True)
    kind = Field(str, mandatory=True)
    target = Field(str, default="")
    cause = Field(str, default="")
    up = Field(tuple, default=())

    def sentence(self) -> str:
        if self['kind'] == "turn":
            return f"suggests to turn the work {_dir(self['up'])} up for {self['target']}"
        return f"suggests to {self['kind']}" + (f" {self['target']}" if self.get('target') else "")
