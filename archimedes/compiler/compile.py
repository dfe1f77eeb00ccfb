"""Compiling a generic plan for a workcell (paper §V).

The compiler places the assembly at the station, gives every part a tray slot
(workspace manager) and a grasp (grasp planner), precomputes the vision fits, and then
expands each step into actions, adding the ones the plan leaves implicit: tool changes,
vision calls, approach and depart moves, guarded moves, inversions. Each target turns
the actions into its program through its skeletons.
"""

from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fileio import atomic_write
from ..model.categories import known_categories
from ..model.grasping import top_point
from ..planner.plan import Plan
from ..transforms import apply
from .grasp import plan_grasp
from .names import Names, spell
from .robots import backed_off, lean, tilt_of
from .skeleton import registry
from .vision import precompute, presented_features
from .workcell import Workcell
from .workspace import TrayFull, layout_svg, plan_layout

CLEAR = 30.0          # mm above a pick or place for approach and depart
SEARCH_FROM = 3.0     # mm above a seat where a guarded move starts searching at low speed
FLIP_S = 30            # s the program waits for the flipper to report a turn done


PRESS_MARGIN = 1.25   # a press fit's estimated force times this must stay under the press threshold


def _clearance_words(s) -> str:
    if s.clearance_mm is None:
        return "not measured"
    if s.force_n is not None:
        return f"{s.clearance_mm:g} mm: a press fit, about {s.force_n:g} N"
    return f"{s.clearance_mm:g} mm"


def _tenth_up(mm: float) -> float:
    """``mm`` rounded up to a tenth: a clearance or a start of search is never short."""
    return float(np.ceil(round(mm * 10.0, 6)) / 10.0)


class Compilation:
    """Everything the targets share: the cell layout, the grasps, the world poses."""

    def __init__(self, plan: Plan, asm, modeler, cell: Workcell, params: dict):
        missing = sorted({p for s in plan.steps for p in s.moving + s.base} - set(asm.names))
        if missing:
            raise InputError(f"the plan names part '{missing[0]}', which the assembly does not have", "plan")
        self.plan, self.asm, self.modeler, self.cell, self.params = plan, asm, modeler, cell, params
        for s in plan.steps:
            self._guard(s)                 # a press the cell cannot do fails before any output
            self._check_direction(s)
        self.robot = cell.robot
        self.tcp = {t: cell.tcp(t) for t in cell.tools}
        self.station = cell.station
        order, up_of = [], {}
        for s in plan.steps:
            for p in s.moving:
                order.append(p)
                if s.operator != "join":             # a join moves parts already built
                    up_of[p] = s.orientation.up
        for p in asm.names:
            if p not in up_of:                       # the base part, never moved onto anything
                up_of[p] = plan.orientation.up
                order.insert(0, p)
        self.order = list(dict.fromkeys(order))
        self.up = up_of
        # the way each part comes in, in the cell: the tool points along it at the place
        # (straight down but for an arm that leans its tool), and the part lies in the
        # tray turned so that the way points down there, for a grasp from above
        self.tilt: dict[str, tuple[float, float]] = {}
        for s in plan.steps:
            if s.operator in ("weld", "join") or not s.direction:
                continue
            way = np.asarray(s.orientation.rotation, float) @ np.asarray(s.direction, float)
            for p in s.moving:
                self.tilt[p] = tilt_of(way)
        self._frames, self._boxes = {}, {}
        self._placed, self._clear = {}, {}      # each part's place and approach height, for every target
        self.presented_up = {p: up_of[p] if self._lean(p) is None else
                             tuple(float(x) + 0.0 for x in np.round(
                                 self.frame(up_of[p])[:3, :3].T @ self._lean(p) @ [0.0, 0.0, 1.0], 12))
                             for p in self.order}
        radius = {p: modeler.properties(p).sphere_radius for p in asm.names}

        groups = [c["parts"] for c in plan.subassemblies["children"]] if "split" in plan.search else None
        try:
            self.layout = plan_layout(self.order, radius, self.presented_up, cell.data["tray"], self.station, groups,
                                      {p: asm.parts[p].signature for p in asm.names})
        except TrayFull as exc:
            raise InputError(str(exc), f"workcell '{cell.name}'") from None
        # each subassembly is built at its own station: the first at the main one, later
        # ones where the workspace manager reclaimed room
        self.station_of: dict[str, np.ndarray] = {}
        subs = list(dict.fromkeys(s.subassembly for s in plan.steps if s.operator != "join"))
        for i, name in enumerate(subs):
            key = "main" if i == 0 else f"sub_{i}"
            self.station_of[name] = np.array(self.layout.stations.get(key, self.station), float)
        self.part_sub = {p: s.subassembly for s in plan.steps if s.operator != "join" for p in s.moving}
        self.grasps, self.fits, self.locations, self.location_tools = {}, {}, {}, {}
        self.names: dict[str, Names] = {}          # target -> the identifiers of its program
        tools = self.params["tools"]
        # the tool the plan's cost model chose for each part is the grasp planner's first choice
        prefer = {p: s.tool for s in plan.steps if s.operator not in ("weld", "join") for p in s.moving}
        located = {c for c, d in known_categories().items() if d.get("vision")}   # categories.yaml
        for p in self.order:
            part = asm.parts[p]
            try:
                self.grasps[p] = plan_grasp(part, self.presented_up[p], modeler, self.robot, self.tcp,
                                            self._pick(p), self._place(p), tools, prefer=prefer.get(p),
                                            lean=self._lean(p), tilt=self.tilt.get(p, (0.0, 0.0)))
            except ValueError as exc:
                raise InputError(str(exc), f"workcell '{cell.name}'") from None
            if part.category in located:
                # the features as the part lies in the tray: turned as it is presented
                self.fits[p] = precompute(p, *presented_features(part, self.tray_frame(p)[:3, :3]))
        self._share_fits()

    def frame(self, up: tuple, station=None, parts: tuple | None = None) -> np.ndarray:
        """cell_from_design for the assembly (or just ``parts``, a subassembly built on a
        station of its own) standing with ``up`` up on ``station``."""
        station = self.station if station is None else np.asarray(station, float)
        key = (up, tuple(station), parts)
        if key not in self._frames:
            s = next((st for st in self.plan.steps if st.orientation.up == up), None)
            rot = np.array((s.orientation if s else self.plan.orientation).rotation, float)
            verts = np.concatenate([self.asm.parts[p].design_vertices for p in (parts or self.asm.names)]) @ rot.T
            lift = 0.0 if parts else sum(f.lift_mm for f in self.plan.fixtures if f.up == up)
            centre = np.array([(verts[:, 0].min() + verts[:, 0].max()) / 2,
                               (verts[:, 1].min() + verts[:, 1].max()) / 2, verts[:, 2].min() - lift])
            m = np.eye(4)
            m[:3, :3] = rot
            m[:3, 3] = station - centre
            self._frames[key] = m
        return self._frames[key]

    def part_frame(self, p: str) -> np.ndarray:
        """cell_from_design where part ``p`` is placed: on its subassembly's station."""
        sub = self.part_sub.get(p)
        station = self.station_of.get(sub, self.station)
        if sub is None or all(abs(a - b) <= 1e-8 + 1e-5 * abs(b) for a, b in zip(station, self.station)):
            return self.frame(self.up[p], station)
        return self.frame(self.up[p], station, tuple(q for q in self.asm.names if self.part_sub.get(q) == sub))

    def _lean(self, p) -> np.ndarray | None:
        """The 3x3 that leans straight down onto the way part ``p`` comes in (``None``:
        it comes straight down)."""
        tilt = self.tilt.get(p, (0.0, 0.0))
        return lean(*tilt) if tilt[0] else None

    def leant_frame(self, p, frame: np.ndarray | None = None) -> np.ndarray:
        """``frame`` (default ``part_frame(p)``) turned so that the way ``p`` comes in
        points down: the frame in which its approach, its grip and what stands in its
        way are vertical."""
        frame, a = self.part_frame(p) if frame is None else frame, self._lean(p)
        if a is None:
            return frame
        m = np.eye(4)
        m[:3, :3] = a.T
        return m @ frame

    def tray_frame(self, p) -> np.ndarray:
        """cell_from_design of part ``p`` in its tray slot: as it is placed, turned so
        that its way in points down, with its top over the slot's centre."""
        m = self.leant_frame(p).copy()
        m[:3, 3] += self._pick(p) - self._place(p)
        return m

    def _top(self, p, frame) -> np.ndarray:
        return top_point(apply(frame, self.asm.parts[p].design_vertices))

    def _place(self, p) -> np.ndarray:
        """The part's top where it is placed, in its leant frame (the cell's for a part
        that comes straight down)."""
        if p not in self._placed:
            self._placed[p] = self._top(p, self.leant_frame(p))
            self._placed[p].flags.writeable = False
        return self._placed[p]

    def grip_at(self, p, depth: float) -> np.ndarray:
        """Where the tool centre is when it sets part ``p`` down, held ``depth`` below
        its top: in the leant frame, then leant back into the cell."""
        at, a = self._place(p) - [0, 0, depth], self._lean(p)
        return at if a is None else a @ at

    def _pick(self, p) -> np.ndarray:
        slot = self.layout.slots[p]
        u = np.array(self.presented_up[p])
        height = float(np.ptp(self.asm.parts[p].design_vertices @ u))
        return np.array([slot.center[0], slot.center[1], slot.center[2] + height])

    # --- actions ----------------------------------------------------------------------
    def actions(self, target) -> list[dict]:
        plan = self.plan
        locs: dict[str, tuple] = {}

        ident = self.names[target.name] = Names(target.name_limit, target.location_name)
        self._requests = 0                  # vision requests so far: each is numbered
        self._last_joints = tuple(getattr(self.robot, "home", ()))   # where the program's joint moves start

        def loc(kind, part, xyz, yaw=0.0, tool=None, tilt=(0.0, 0.0)):
            name = ident.location(kind, part)
            locs[name] = tuple(round(float(c), 3) + 0.0 for c in (*xyz[:3], yaw, *tilt))
            tool_of[name] = tool
            return name

        tool_of: dict[str, str | None] = {}

        w = self.cell.data
        tools = self.cell.tools
        out = [{"action": "header", "program": ident(self.asm.name),
                "assembly": self.asm.name, "plan_version": plan.schema, "source": Path(plan.source).name,
                "steps": len(plan.steps), "speed": 50, "fixtures": ", ".join(f.name for f in plan.fixtures) or "none",
                "tools": [{"tool_name": t, "tcp": f"{self.tcp[t]:g}", "half": f"{self.tcp[t] / 2:g}"} for t in tools],
                "flipper_programs": self.flipper_programs(), "robot_words": self.robot.words,
                "confirms": self._confirms(),
                # the cell's origin in the robot's base frame, m (the base is the cell's axes at robot.base)
                **{f"cell_{a}": f"{-c / 1000.0 + 0.0:.6f}" for a, c in zip("xyz", self.robot.base)}}]
        body, tool, orientation = [], None, plan.steps[0].orientation.up if plan.steps else (0, 0, 1)
        rack = np.array(w["tool_changer"]["rack"], float)
        names = list(tools)
        for s in plan.steps:
            body.append({"action": "step", "index": s.index + 1, "operator": s.operator, "items": " ".join(s.items),
                         "items_id": " ".join(ident(p) for p in s.items)})
            up = s.orientation.up
            if up != orientation:
                body.append(self._turn(s, loc))
                orientation = up
            need = self.tool_of_step(s)
            if need != tool:
                def slot(t):
                    return loc("rack", t, rack + [names.index(t) * w["tool_changer"]["spacing"], 0, 60])

                locked = w["tool_changer"].get("locked_di")
                body.append({"action": "tool_change", "index": s.index + 1, "from_tool": tool or "none", "to_tool": need,
                             "drop": [{"slot": slot(tool)}] if tool else [], "rack": slot(need),
                             "lock_io": w["tool_changer"]["lock_io"], "tcp": f"{self.tcp[need]:g}",
                             "locked": [] if locked is None else [{"locked_di": locked, "confirm_s": self._confirm_s}]})
                tool = need
            if s.operator == "weld":
                frame = self.frame(up)
                spots = [{"spot": loc("ws", f"{s.weld.name}_{i + 1}", apply(frame, np.array([pt]))[0],
                                      tool="welder"),
                          "n": i + 1} for i, pt in enumerate(s.weld.surfaces)]
                body.append({"action": "weld", "index": s.index + 1, "weld": s.weld.name, "weld_id": ident(s.weld.name),
                             "parts": " + ".join(s.base), "spots": spots, "clear": CLEAR,
                             "fire_io": tools["welder"].get("io_fire", 5), "dwell": 0.4,
                             "tool": "t_welder"})
                continue
            if s.operator == "join":
                body.append(self._join(target, s, loc, ident))
                continue
            body += self._part_moves(target, s, loc, ident)
        # where the program starts and ends: the flange at the cell's home, tool down
        home = [{"home": loc("home", "cell", w["home"])}] if "home" in w else []
        out.append({"action": "locations", "locations": [
            {"name": n, "x": f"{x:.3f}", "y": f"{y:.3f}", "z": f"{z:.3f}", "yaw": f"{yaw:.3f}",
             "tilt": f"{tilt:.3f}", "azimuth": f"{az:.3f}"}
            for n, (x, y, z, yaw, tilt, az) in locs.items()]})
        for entry in out[-1]["locations"]:
            x, y, z, yaw, tilt, az = locs[entry["name"]]
            entry.update(target.location(x, y, z, yaw, tilt, az, joints=self._location_joints(
                locs[entry["name"]], tool_of[entry["name"]])))
        fits = [{"part": parts[0], "parts": _several(parts), "fit": ident(f"fit_{spell(parts[0])}"),
                 "n": 2 * len(f.nominal),
                 "cells": [{"r": r, "k": k, "v": f"{f.matrix[r, k]:.9g}"}
                           for r in range(4) for k in range(f.matrix.shape[1])],
                 "size": f.matrix.size, "flat": ",".join(f"{v:.9g}" for v in f.matrix.reshape(-1)),
                 "ox": f"{f.origin[0]:.4f}", "oy": f"{f.origin[1]:.4f}"}
                for parts, f in self.fit_groups]
        seen = sorted({a["seen"] for a in body if a["action"] == "vision"})
        out.append({"action": "begin", "fits": fits, "home": home, "seen_list": [{"seen": n} for n in seen]})
        out += body
        released = self._released()
        out.append({"action": "end", "program": out[0]["program"], "fits": fits, "home": home,
                    "release_all": ", ".join(released),
                    "release_do": [{"io": v.lstrip("-"), "value": 0 if v.startswith("-") else 1} for v in released]})
        out[0]["respelt"] = ident.respelt()         # the header's table: identifier -> name
        self.locations[target.name] = locs
        self.location_tools[target.name] = tool_of
        return out

    def _location_joints(self, pose, tool) -> tuple | None:
        """The joints in which the robot reaches a location (its tool's centre there), in
        the arm configuration nearest home; ``None`` if it cannot."""
        try:
            return tuple(self.robot.solve(pose, self.tcp[tool] if tool else 0.0, self.robot.home))
        except ValueError:
            return None

    @property
    def _confirm_s(self) -> str:
        return f"{float(self.cell.data.get('confirm_s', 2.0)):g}"

    def _confirms(self) -> list[dict]:
        """The inputs that confirm what the program waits for, for its header."""
        out = [{"confirm_what": f"the {t} holding a part", "confirm_di": d["di_holding"], "confirm_s": self._confirm_s}
               for t, d in self.cell.tools.items() if "di_holding" in d]
        if "locked_di" in self.cell.data["tool_changer"]:
            out.append({"confirm_what": "the tool changer locked", "confirm_s": self._confirm_s,
                        "confirm_di": self.cell.data["tool_changer"]["locked_di"]})
        return out

    def _holding(self, tool: str) -> list[dict]:
        """The input that confirms ``tool`` holds a part, for a skeleton's ``hold`` section
        (none when the cell has no such input)."""
        di = self.cell.tools[tool].get("di_holding")
        return [] if di is None else [{"holding_di": di, "confirm_s": self._confirm_s}]

    def _released(self) -> list[str]:
        """The outputs that leave every tool released: gripper open, vacuum off, laser off."""
        out = []
        for t in self.cell.tools.values():
            for on, off in (("io_close", "io_open"), ("io_on", "io_off"), ("io_fire", None)):
                if on in t:
                    out.append(f"-{t[on]}")
                    if off and off in t:
                        out.append(f"{t[off]}")
        return out

    @cached_property
    def turns(self) -> list[tuple[int, tuple]]:
        """The flipper's program: each turn of the work, in the plan's order, as (the step
        it comes before, the up axis it turns to); program k is the k-th of them."""
        out, now = [], self.plan.steps[0].orientation.up if self.plan.steps else None
        for s in self.plan.steps:
            if s.orientation.up != now:
                out.append((s.index, s.orientation.up))
                now = s.orientation.up
        return out

    def _turn(self, s, loc) -> dict:
        """The action that has the flipper turn the work before step ``s``."""
        flip = self.cell.data.get("flipper")
        if flip is None:
            raise InputError(f"step {s.index + 1} needs the work turned, and workcell '{self.cell.name}' "
                             "has no flipper", "workcell")
        program = [i for i, _ in self.turns].index(s.index) + 1
        if program >= 2 ** flip["program_bits"]:
            raise InputError(f"the plan turns the work {len(self.turns)} times; the flipper's "
                             f"{flip['program_bits']} program inputs select at most {2 ** flip['program_bits'] - 1}",
                             f"workcell '{self.cell.name}'")
        return {"action": "invert", "index": s.index + 1, "up": " ".join(f"{x:g}" for x in s.orientation.up),
                "program": program, "flip_io": flip["io"], "done_io": flip["done_io"],
                "program_io": flip["program_io"], "program_bits": flip["program_bits"],
                "bits": [{"bit_io": flip["program_io"] + k, "bit_on": "True" if program >> k & 1 else "False"}
                         for k in range(flip["program_bits"])],
                "done_in": flip["done_io"] % 1000,          # the done input as a plain input number
                "turn": _turn_words(s), "flipper": loc("flip", f"s{s.index}", flip["position"]),
                "flip_s": FLIP_S}

    def flipper_programs(self) -> list[dict]:
        """The flipper's recipe, for a program's header: program k, the turn, its step."""
        steps = {s.index: s for s in self.plan.steps}
        return [{"flip_program": k + 1, "flip_turn": _turn_words(steps[i]), "flip_step": i + 1}
                for k, (i, _) in enumerate(self.turns)]

    def model_name(self, target: str, ident: str) -> str:
        """The model's name that ``ident`` spells in ``target``'s program (itself if the
        program was compiled elsewhere or by hand)."""
        names = self.names.get(target)
        return names.name_of.get(ident, ident) if names else ident

    def tool_of_step(self, s) -> str:
        """The tool the program uses for a step: the welder for a weld, else the grasp's."""
        return "welder" if s.operator == "weld" else self.grasps[s.moving[0]].tool

    def _share_fits(self) -> None:
        """One fit per distinct matrix (identical parts share theirs), named after the
        first part that has it: ``fit_groups`` and each part's ``fit_owner``."""
        shared: dict[bytes, tuple[list[str], object]] = {}
        for p, f in self.fits.items():
            shared.setdefault(f.matrix.tobytes() + f.origin.tobytes(), ([], f))[0].append(p)
        self.fit_groups = list(shared.values())
        self.fit_owner = {p: parts[0] for parts, _ in self.fit_groups for p in parts}

    def _join(self, target, s, loc, ident) -> dict:
        """Bring the built subassembly from its station onto the base, along the join."""
        moving = s.moving
        lead = max(moving, key=lambda p: float(self.asm.parts[p].design_vertices[:, 2].max()))
        g = self.grasps[lead]
        pick = self._top(lead, self.part_frame(lead)) - [0, 0, g.grip_depth]
        place = self._top(lead, self.frame(s.orientation.up)) - [0, 0, g.grip_depth]
        t = self.cell.tools[g.tool]
        return {"action": "join", "index": s.index + 1, "moving": ", ".join(moving), "via": [], "lift": [],
                "base": ", ".join(s.base), "part": lead, "part_id": ident(lead),
                "pick": loc("pick", "sub_" + lead, pick, tool=g.tool),
                "pick_at": loc("pick", "sub_" + lead, pick, tool=g.tool),
                "place": loc("place", "sub_" + lead, place, tool=g.tool),
                "clear": _tenth_up(max(CLEAR, (s.engagement_mm or 0.0) + self.cell.insertion["approach_margin_mm"])),
                "grip_io": t.get("io_close", t.get("io_on", 1)), "release_io": t.get("io_open", t.get("io_off", 2)),
                **self._search(s), "tool": f"t_{g.tool}", "hold": self._holding(g.tool)}

    def _search(self, s) -> dict:
        """The guarded move of a fitted step: where it starts (its engagement above the
        seat, at least ``SEARCH_FROM``), its speed for the fit's clearance, and what
        stops it (:meth:`_guard`)."""
        return {"search_from": _tenth_up(max(SEARCH_FROM, s.engagement_mm or 0.0)),
                "search_speed": f"{self.cell.insertion_speed(s.clearance_mm):g}", **self._guard(s)}

    def _check_direction(self, s) -> None:
        """The step's direction, turned into the cell by its orientation, is one the robot
        can move parts along (within ``robot.approach_cone_deg`` of straight down). The
        place location leans the tool along it, and every target's approach, guarded move
        and depart go along the tool."""
        if not s.direction or not s.moving:
            return
        d = np.asarray(s.orientation.rotation, float) @ np.asarray(s.direction, float)
        d = d / np.linalg.norm(d)
        off = float(np.degrees(np.arccos(np.clip(-d[2], -1.0, 1.0))))
        cone = self.cell.approach_cone_deg
        if off > cone + 0.01:
            raise InputError(f"step {s.index + 1} ({s.operator} {', '.join(s.moving)}) goes along "
                             f"({d[0]:.3g}, {d[1]:.3g}, {d[2]:.3g}) in the cell, {off:.1f} deg from straight "
                             f"down; the {self.cell.name} moves parts only within {cone:g} deg of it "
                             "(robot.approach_cone_deg)", self.asm.source or "plan")

    def _guard(self, s) -> dict:
        """What stops the step's guarded move: the force sensor's guard threshold on input
        1001; for a press fit, its press threshold on its press input, which the fit's
        estimated force (times ``PRESS_MARGIN``) must stay under."""
        if s.force_n is None:
            return {"force": self.cell.data["force_sensor"]["guard_threshold_n"], "guard_di": 1001,
                    "guard_signal": "diForce"}
        press = self.cell.press
        if press is None or s.force_n * PRESS_MARGIN > press[1]:
            can = (f"presses until {press[1]:g} N (force_sensor.press_threshold_n), and a press fit needs "
                   f"{PRESS_MARGIN - 1:.0%} more than its estimate") if press else \
                "cannot press (no force_sensor.press_threshold_n)"
            raise InputError(f"step {s.index + 1} presses {', '.join(s.moving)} in with about {s.force_n:g} N "
                             f"(a press fit, {-s.clearance_mm:g} mm a side); the {self.cell.name} {can}: "
                             "use a press, or design the fit with clearance", self.asm.source or "plan")
        return {"force": press[1], "guard_di": press[0], "guard_signal": "diPress"}

    def _clearance(self, p, engagement: float | None = None) -> float:
        """:meth:`_approach_height`, worked out once a part (every target asks)."""
        if (p, engagement) not in self._clear:
            self._clear[p, engagement] = self._approach_height(p, engagement)
        return self._clear[p, engagement]

    def _approach_height(self, p, engagement: float | None = None) -> float:
        """How far above its seat a part's approach starts: ``CLEAR``; more when the part
        is guided for longer than that on its way in (its engagement, plus the cell's
        approach margin), so that it arrives above its mate rather than inside it; and
        more when a part already placed, or a fixture, under its footprint stands taller
        (a spacer onto a long rod must come in above the rod's top, or it sweeps the rod
        over; a part into its cradle must come in above the cradle's rim)."""
        lo, hi = self._extents(self.leant_frame(p))
        i = self.order.index(p)
        reach_lo, reach_hi = lo[i, :2] - 1.0, hi[i, :2] + 1.0
        under = np.all(lo[:i, :2] <= reach_hi, axis=1) & np.all(hi[:i, :2] >= reach_lo, axis=1)
        top = float(hi[:i, 2][under].max()) if under.any() else -np.inf
        # and the fixtures at the station (a cradle stands half as tall as its part)
        for fx in self.plan.fixtures:
            if fx.vertices is None:
                continue
            v = apply(self.leant_frame(p, self.frame(fx.up)), fx.vertices)
            near = np.all(v[:, :2] >= reach_lo, axis=1) & np.all(v[:, :2] <= reach_hi, axis=1)
            if near.any():
                top = max(top, float(v[near, 2].max()))
        guided = (engagement or 0.0) + self.cell.insertion["approach_margin_mm"]
        return _tenth_up(max(CLEAR, guided, top - float(lo[i, 2]) + 5.0))

    def _joints(self, poses, tcp: float, what: str) -> dict:
        """The joints (degrees, and radians for a program) in which the arm reaches
        ``poses[0]`` and goes on in straight moves through the rest (:meth:`path_solution`)."""
        try:
            q = self.robot.path_solution(poses, tcp, self._last_joints)
        except ValueError as exc:
            raise InputError(f"{what}: {exc}", f"workcell '{self.cell.name}'") from None
        self._last_joints = q           # the next joint move goes on from here: each joint the short way
        return {"joints": " ".join(f"{v + 0.0:.4f}" for v in q),
                "joints_rad": "[" + ", ".join(f"{np.radians(v) + 0.0:.6f}" for v in q) + "]"}

    def _via(self, p, place: np.ndarray, clear: float, high: float = 0.0) -> np.ndarray:
        """Where a part is carried first on its way to ``place``: over its approach point
        (``clear`` back along its way), 30 mm above everything at the station and any
        fixture there, and at least at the transfer height ``high``; a part that comes in
        leant so comes down beside the work, not through it."""
        a = self._lean(p)
        start = place + [0.0, 0.0, clear] if a is None else place - clear * (a @ [0.0, 0.0, -1.0])
        _, hi = self._extents(self.part_frame(p))
        top = float(hi[:, 2].max())
        for fx in self.plan.fixtures:
            if fx.vertices is not None:
                top = max(top, float(apply(self.frame(fx.up), fx.vertices)[:, 2].max()))
        return np.array([start[0], start[1], max(start[2], top + CLEAR, high)])

    def _extents(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each part's box in the cell under ``frame`` (rows in assembly order)."""
        key = frame.tobytes()
        if key not in self._boxes:
            boxes = [apply(frame, self.asm.parts[q].design_vertices) for q in self.order]
            self._boxes[key] = (np.array([v.min(axis=0) for v in boxes]), np.array([v.max(axis=0) for v in boxes]))
        return self._boxes[key]

    def _part_moves(self, target, s, loc, ident) -> list[dict]:
        """Pick and place (or insert, onsert) the moving parts of step ``s``. A fitted
        part's guarded move starts its engagement above the seat (at least
        ``SEARCH_FROM``), so that the whole guided travel is compliant and watched by the
        force guard, at the speed the cell gives for its clearance."""
        operator, index, parts, base = s.operator, s.index, list(s.moving), s.base
        out = []
        items = []
        for p in parts:
            g = self.grasps[p]
            pick = self._pick(p) - [0, 0, g.grip_depth]
            place = self.grip_at(p, g.grip_depth)
            # a feeder's parts share its pick, unless vision corrects the pick in place
            source = p if p in self.fits else self.layout.slots[p].feeder or p
            # a pick the vision corrects: a target that keeps its locations from run to run
            # (RAPID) corrects a copy of it, which the pick then uses
            seen = ident.location("seen", source) if p in self.fits else None
            if p in self.fits:
                self._requests += 1
                out.append({"action": "vision", "index": index + 1, "part": p, "part_id": ident(p), "seen": seen,
                            "request": self._requests,
                            "fit": ident(f"fit_{spell(self.fit_owner[p])}"),
                            "features": len(self.fits[p].nominal),
                            "pick": loc("pick", source, pick, tool=g.tool)})
            clear = self._clearance(p, s.engagement_mm)
            tilt = self.tilt.get(p, (0.0, 0.0))
            high = self.cell.transfer_height
            item = {"part": p, "part_id": ident(p), "pick": loc("pick", source, pick, tool=g.tool),
                    "pick_at": seen or loc("pick", source, pick, tool=g.tool),
                    "place": loc("place", p, place, tool=g.tool, tilt=tilt), "clear": clear, "lift": [], "via": []}
            if high is not None:
                # an arm whose joint moves can dip goes from one to the other at the transfer
                # height, over the pick and over the place's approach; each of those joint
                # moves ends in the joints from which the straight moves that follow keep
                # to one branch of the arm (given to the program, not left to its controller)
                t = self.tcp[g.tool]
                down, leant = (*pick, 0.0, 0.0, 0.0), (*place, 0.0, *tilt)
                lift = (pick[0], pick[1], max(high, pick[2] + clear))
                via = self._via(p, place, clear, high)
                item["lift"] = [{"lift": loc("lift", source, lift, tool=g.tool), **self._joints(
                    [(*lift, 0.0, 0.0, 0.0), backed_off(down, clear), down], t, f"{p}'s pick")}]
                item["via"] = [{"via": loc("via", p, via, tool=g.tool, tilt=tilt), **self._joints(
                    [(*via, 0.0, *tilt), backed_off(leant, clear), leant], t, f"{p}'s place")}]
            items.append(item)
        t = self.cell.tools[self.grasps[parts[0]].tool]
        grip = t.get("io_close", t.get("io_on", 1))
        via, lift = items[0]["via"], items[0]["lift"]
        release = t.get("io_open", t.get("io_off", 2))
        kind = operator if operator in ("place", "insert", "onsert", "multi-insert", "multi-onsert") else "place"
        step = {"action": kind, "index": index + 1, "parts": items, "part": parts[0], "part_id": ident(parts[0]),
                "pick": items[0]["pick"], "pick_at": items[0]["pick_at"], "place": items[0]["place"],
                "base": ", ".join(base) or "the table",
                "clear": items[0]["clear"], "via": via, "lift": lift, "grip_io": grip, "release_io": release, **self._search(s),
                "engagement": f"{s.engagement_mm:g} mm" if s.engagement_mm is not None else "not measured",
                "clearance": _clearance_words(s),
                "moving": ", ".join(parts), "tool": f"t_{self.grasps[parts[0]].tool}",
                "hold": self._holding(self.grasps[parts[0]].tool)}
        out.append(step)
        return out


def _turn_words(s) -> str:
    """How the work is turned before step ``s``: the plan's reorientation, or (a join's
    base turned over) the axis that comes up."""
    r = s.reorient
    if r is None:
        return f"to ({' '.join(f'{x:g}' for x in s.orientation.up)}) up"
    return f"from {r.start} to {r.to}" + (f", onto {r.fixture}" if r.fixture else "")


def _several(parts: list[str], shown: int = 4) -> str:
    """``a, b, c`` or ``a, b, c, d and 96 more``."""
    head = ", ".join(parts[:shown])
    return head if len(parts) <= shown else f"{head} and {len(parts) - shown} more"


def compile_plan(plan: Plan, asm, modeler, cell: Workcell, params: dict, target_names, out_dir,
                 extra_target_dirs=()) -> dict:
    """Compile ``plan`` for each named target into ``out_dir``; returns a summary."""
    plan.check(asm)                  # a plan is checked against its assembly before anything uses it
    reg = registry(extra_target_dirs)
    for name in target_names:
        if name not in reg:
            import difflib

            near = difflib.get_close_matches(name, sorted(reg), n=1)
            raise InputError(f"unknown target '{name}'" + (f" (did you mean '{near[0]}'?)" if near else
                             f" (targets: {', '.join(sorted(reg))})"), "--target")
    for name in target_names:
        if not reg[name].serves(cell.robot.kind):
            raise InputError(f"target '{name}' is the language of a {' or '.join(reg[name].robots)} robot; "
                             f"workcell '{cell.name}' has a {cell.robot.kind}", "--target")
    comp = Compilation(plan, asm, modeler, cell, params)
    out_dir = Path(out_dir)
    written = {}
    for name in target_names:
        target = reg[name]
        if target.writes_files:                 # a target of files, not a program (pert)
            written[name] = target.write(plan, params, {s.index: comp.tool_of_step(s) for s in plan.steps},
                                         out_dir / name)
            continue
        lines = list(target.generate(comp.actions(target)))
        text = "\n".join(lines) + "\n"
        if getattr(target.hook, "check", None):     # never write a program the controller would refuse
            errors, _ = target.check(text)
            if errors:
                more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
                raise InputError(f"the {name} program fails its syntax check: line {errors[0]}{more}; "
                                 "a skeleton emits what the language does not take", str(target.folder))
        path = out_dir / target.file_name(comp.asm.name)
        atomic_write(path, text)
        written[name] = [str(path)]
    layout = out_dir / "layout.json"
    atomic_write(layout, json.dumps({"layout": comp.layout.to_data(),
                                     "grasps": {p: g.to_data() for p, g in comp.grasps.items()},
                                     "vision": {p: f.to_data() for p, f in comp.fits.items()},
                                     "locations": {t: {n: list(v) for n, v in locs.items()}
                                                   for t, locs in comp.locations.items()}},
                                    indent=2, sort_keys=True) + "\n")
    names = {p: p for p in asm.names}
    atomic_write(out_dir / "layout.svg", layout_svg(comp.layout, names, comp.robot.reach,
                                                    comp.robot.base, f"{asm.name}: workspace layout"))
    return {"targets": written, "layout": [str(layout), str(out_dir / "layout.svg")], "compilation": comp}
