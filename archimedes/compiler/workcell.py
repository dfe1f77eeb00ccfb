"""The workcell: the robot, its tools and the rest of the cell (``knowledge_base/workcell.yaml``).

The default robot is an Adept Two-like SCARA: two revolute links in the horizontal
plane, a prismatic quill and a wrist rotation. :meth:`Scara.inverse` gives the joint
angles for a tool position and yaw, or says why it cannot reach it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..yamlio import Where, check_keys, read_yaml
from ..resources import data_dir


@dataclass(frozen=True)
class Scara:
    """A four-axis SCARA. Lengths mm, angles degrees; joint limits as (low, high)."""

    base: tuple[float, float, float]
    link_1: float
    link_2: float
    flange_height: float
    limits: dict[str, tuple[float, float]]

    def forward(self, j1: float, j2: float, j3: float, j4: float, tcp: float = 0.0) -> np.ndarray:
        """Tool-centre position (x, y, z) and yaw (degrees) for joint values."""
        a1, a12 = math.radians(j1), math.radians(j1 + j2)
        x = self.base[0] + self.link_1 * math.cos(a1) + self.link_2 * math.cos(a12)
        y = self.base[1] + self.link_1 * math.sin(a1) + self.link_2 * math.sin(a12)
        z = self.base[2] + self.flange_height - j3 - tcp
        return np.array([x, y, z, j1 + j2 + j4])

    def inverse(self, x: float, y: float, z: float, yaw: float = 0.0, tcp: float = 0.0,
                lefty: bool = False) -> tuple[float, float, float, float]:
        """Joint values (j1, j2, j3, j4) that put the tool centre at (x, y, z) with ``yaw``.

        Raises ``ValueError`` naming the joint or the reach that is exceeded.
        """
        j1, j2 = self._planar(x, y, lefty)
        j3 = self.base[2] + self.flange_height - tcp - z
        j4 = yaw - j1 - j2
        j4 = (j4 + 180.0) % 360.0 - 180.0
        joints = {"j1": j1, "j2": j2, "j3": j3, "j4": j4}
        for name, value in joints.items():
            lo, hi = self.limits[name]
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise ValueError(f"joint {name} would be at {value:.2f}, outside its limits [{lo:g}, {hi:g}]")
        return j1, j2, j3, j4

    def _planar(self, x: float, y: float, lefty: bool) -> tuple[float, float]:
        """The two arm angles that put the quill over (x, y)."""
        dx, dy = x - self.base[0], y - self.base[1]
        r2 = dx * dx + dy * dy
        c2 = (r2 - self.link_1 ** 2 - self.link_2 ** 2) / (2 * self.link_1 * self.link_2)
        if c2 > 1 + 1e-12 or c2 < -1 - 1e-12:
            raise ValueError(f"({x:.1f}, {y:.1f}) is {math.sqrt(r2):.1f} mm from the base: outside "
                             f"the reach {abs(self.link_1 - self.link_2):.0f} to {self.link_1 + self.link_2:.0f} mm")
        c2 = max(-1.0, min(1.0, c2))
        s2 = math.sqrt(1 - c2 * c2) * (1 if lefty else -1)
        j1 = math.degrees(math.atan2(dy, dx) - math.atan2(self.link_2 * s2, self.link_1 + self.link_2 * c2))
        return j1, math.degrees(math.atan2(s2, c2))

    def reaches(self, x, y, z, yaw=0.0, tcp=0.0) -> bool:
        """Whether the tool centre can be put there, in either arm configuration."""
        for lefty in (False, True):
            try:
                self.inverse(x, y, z, yaw, tcp, lefty)
                return True
            except ValueError:
                continue
        return False

    def dexterity(self, x, y) -> float:
        """Yoshikawa's manipulability of the planar arm at (x, y): |sin j2| l1 l2
        (0 at the edge of reach and on the axis, largest with the elbow square)."""
        try:
            _, j2 = self._planar(x, y, False)
        except ValueError:
            return 0.0
        return abs(math.sin(math.radians(j2))) * self.link_1 * self.link_2


@dataclass(frozen=True)
class Workcell:
    name: str
    robot: Scara
    tools: dict
    data: dict

    @property
    def station(self) -> np.ndarray:
        return np.array(self.data["assembly_station"], float)

    def tcp(self, tool: str) -> float:
        return float(self.tools[tool]["tcp"][2])

    @property
    def insertion(self) -> dict:
        """The ``insertion`` section: ``approach_margin_mm`` and ``speed_by_clearance``
        (absent: a 5 mm margin, and the force sensor's search speed for every fit)."""
        return self.data.get("insertion") or {"approach_margin_mm": 5.0, "speed_by_clearance": []}

    @property
    def approach_cone_deg(self) -> float:
        """How far from straight down (degrees) the robot can move a part along."""
        return float(self.data["robot"].get("approach_cone_deg", 0.0))

    @property
    def can_turn(self) -> bool:
        """Whether the cell has a flipper to turn the work between steps."""
        return self.data.get("flipper") is not None

    @property
    def press(self) -> tuple[int, float] | None:
        """``(input, newtons)``: the force sensor's press threshold and the input it sets;
        ``None`` when the cell cannot press a fit."""
        fs = self.data["force_sensor"]
        return (int(fs["press_di"]), float(fs["press_threshold_n"])) if "press_di" in fs else None

    def insertion_speed(self, clearance: float | None) -> float:
        """The guarded-move speed (mm/s) for a fit of ``clearance`` mm per side: the first
        row of ``speed_by_clearance`` whose clearance is at least it (the last row beyond
        them all); the search speed when the clearance is unknown or there is no table."""
        table = self.insertion["speed_by_clearance"]
        if clearance is None or not table:
            return float(self.data["force_sensor"]["search_speed_mm_s"])
        for limit, speed in table:
            if clearance <= limit:
                return float(speed)
        return float(table[-1][1])


def _check_numbers(section, where: Where, ranges: dict, required=()) -> None:
    """Each key of ``section`` is one of ``ranges`` (``key: (lowest, highest)``), a number
    in its range; the ``required`` ones are there."""
    check_keys(section, set(ranges), where, set(required))
    for key, (lo, hi) in ranges.items():
        v = section.get(key, lo)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise where.error(f"{key} must be a number from {lo:g} to {hi:g}")


def _check_force_sensor(section, where: Where) -> None:
    _check_numbers(section, where, {"guard_threshold_n": (0.1, 1000.0), "search_speed_mm_s": (0.1, 500.0),
                                    "press_threshold_n": (0.1, 100000.0), "press_di": (1002, 1512)},
                   {"guard_threshold_n", "search_speed_mm_s"})
    if ("press_threshold_n" in section) != ("press_di" in section):
        raise where.error("press_threshold_n and press_di go together: the threshold and the input it sets")
    if not isinstance(section.get("press_di", 1002), int):
        raise where.error("press_di must be a sensor input from 1002 to 1512 (1001 is the guard's)")


def _check_flipper(section, where: Where) -> None:
    check_keys(section, {"position", "io", "done_io", "program_io", "program_bits"}, where,
               {"position", "io", "done_io", "program_io", "program_bits"})
    pos = section["position"]
    if not (isinstance(pos, list) and len(pos) == 3
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in pos)):
        raise where.at(section, "position").error("position must be [x, y, z] in mm")
    for key, lo, hi in (("io", 1, 512), ("done_io", 1001, 1512), ("program_io", 1, 512), ("program_bits", 1, 8)):
        v = section[key]
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise where.at(section, key).error(f"{key} must be a whole number from {lo} to {hi}")
    if section["program_io"] <= section["io"] < section["program_io"] + section["program_bits"]:
        raise where.at(section, "io").error("the flipper's start output is one of its program outputs")


def _check_insertion(section, where: Where) -> None:
    check_keys(section, {"approach_margin_mm", "speed_by_clearance"}, where,
               {"approach_margin_mm", "speed_by_clearance"})
    margin = section["approach_margin_mm"]
    if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not 0 <= margin <= 200:
        raise where.error("approach_margin_mm must be a number of mm from 0 to 200")
    rows = section["speed_by_clearance"]
    if not isinstance(rows, list) or not rows:
        raise where.error("speed_by_clearance must be a list of [clearance mm, speed mm/s] rows")
    last = -1.0
    for row in rows:
        ok = (isinstance(row, list) and len(row) == 2
              and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in row))
        if not ok or not (row[0] > last and 0 < row[1] <= 500):
            raise where.error("each speed_by_clearance row is [clearance mm, speed mm/s], "
                              f"clearances rising and speeds from 0 to 500 (got {row!r})")
        last = row[0]


def load_workcell(path: str | Path | None = None) -> Workcell:
    """Read a workcell description (default: the bundled Adept Two-like cell)."""
    path = Path(path) if path else data_dir("knowledge_base") / "workcell.yaml"
    top = read_yaml(path)
    where = Where(path)
    check_keys(top, {"workcell"}, where.at(top), {"workcell"})
    cell = top["workcell"]
    check_keys(cell, {"name", "robot", "tools", "tool_changer", "compliance", "force_sensor", "insertion",
                      "assembly_station", "tray", "camera", "flipper", "simulation"}, where.at(cell), {"robot", "tools", "assembly_station", "tray"})
    if "insertion" in cell:
        _check_insertion(cell["insertion"], where.at(cell, "insertion"))
    if "flipper" in cell:
        _check_flipper(cell["flipper"], where.at(cell, "flipper"))
    robot = cell["robot"]
    check_keys(robot, {"kind", "base", "link_1", "link_2", "flange_height", "joints", "max_speed_mm_s",
                       "payload_g", "approach_cone_deg"}, where.at(robot), {"link_1", "link_2", "flange_height", "joints"})
    if robot.get("kind", "scara") != "scara":
        raise where.at(robot, "kind").error(f"unsupported robot kind '{robot['kind']}' (only scara)")
    if robot.get("approach_cone_deg", 0.0) != 0:
        raise where.at(robot, "approach_cone_deg").error("a SCARA moves parts only straight down: approach_cone_deg is 0")
    joints = robot["joints"]
    check_keys(joints, {"j1", "j2", "j3", "j4"}, where.at(joints), {"j1", "j2", "j3", "j4"})
    limits = {}
    for k, v in joints.items():
        if not (isinstance(v, list) and len(v) == 2 and v[0] < v[1]):
            raise where.at(joints, k).error(f"joint {k} limits must be [low, high]")
        limits[k] = (float(v[0]), float(v[1]))
    scara = Scara(tuple(float(x) for x in robot.get("base", [0, 0, 0])), float(robot["link_1"]),
                  float(robot["link_2"]), float(robot["flange_height"]), limits)
    for name, tool in cell["tools"].items():
        if "tcp" not in tool:
            raise where.at(cell["tools"], name).error(f"tool '{name}' needs a tcp offset")
    if "force_sensor" not in cell:
        raise where.at(cell).error("the workcell needs a force_sensor (guard_threshold_n, search_speed_mm_s)")
    _check_force_sensor(cell["force_sensor"], where.at(cell, "force_sensor"))
    if "simulation" in cell:
        _check_numbers(cell["simulation"], where.at(cell, "simulation"),
                       {"tolerance_mm": (0.001, 100.0), "tolerance_deg": (0.001, 90.0)})
    tcp = max(float(t["tcp"][2]) for t in cell["tools"].values())
    if not scara.reaches(*cell["assembly_station"][:2], float(cell["assembly_station"][2]), 0.0, tcp):
        raise InputError("the robot cannot reach the assembly station with its longest tool", str(path))
    return Workcell(str(cell.get("name", path.stem)), scara, dict(cell["tools"]), dict(cell))
