"""The workspace manager (paper §V): where each part waits for the robot.

Parts get tray slots from their bounding spheres and order of use. The tray is filled in
rows from the side nearest the assembly station, in the order the plan uses the parts,
so early parts are close (less arm motion) and each row is packed tight (less
fragmentation); identical parts used together share a row. When every part of a
subassembly has been used, its slots are freed, and a later subassembly is built in the
largest freed area that holds its bounding sphere. Every part's orientation (its
presentation up axis and yaw) is kept.

When the tray cannot hold one slot a part (a stack of hundreds of pins), identical
parts are presented by a feeder instead: one slot a part model, where the feeder puts
the next part as the robot takes the last. The simulation needs a slot a part, and says
so when given a layout with feeders.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field, replace

import numpy as np


@dataclass
class Slot:
    part: str
    center: tuple[float, float, float]      # cell frame, mm (z: the tray top)
    radius: float
    up: tuple[float, float, float]           # design-frame axis presented upwards
    yaw_deg: float = 0.0
    feeder: str | None = None                # the feeder presenting it, if it shares one

    def to_data(self) -> dict:
        out = {"part": self.part, "center": [round(c, 4) for c in self.center],
               "radius": round(self.radius, 4), "up": list(self.up), "yaw_deg": round(self.yaw_deg, 4)}
        if self.feeder:
            out["feeder"] = self.feeder
        return out


@dataclass
class Layout:
    slots: dict[str, Slot]
    stations: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    freed: list[dict] = field(default_factory=list)

    def to_data(self) -> dict:
        return {"slots": [s.to_data() for s in self.slots.values()],
                "stations": {k: [round(c, 4) for c in v] for k, v in self.stations.items()},
                "reclaimed": self.freed}


class TrayFull(ValueError):
    """The tray cannot hold the parts, even with feeders for identical ones."""


def plan_layout(order_of_use: list[str], radius: dict[str, float], up: dict[str, tuple],
                tray: dict, station, groups: list[list[str]] | None = None,
                signature: dict[str, str] | None = None) -> Layout:
    """Tray slots for the parts, in their order of use (see the module docstring).

    ``groups`` lists the parts of each subassembly built in turn; the second and later
    are built at a station reclaimed from the slots the earlier ones freed. Raises
    :class:`TrayFull` when even feeders leave too little room.
    """
    sig = signature or {}
    try:
        slots = _fill(order_of_use, radius, up, tray, station, sig, {})
    except TrayFull:
        # a feeder for each part model used more than once (in the same presentation)
        kind = {p: (sig[p], tuple(up[p])) for p in order_of_use if p in sig}
        uses = Counter(kind.values())
        names: dict[tuple, str] = {}
        for p, k in kind.items():
            names.setdefault(k, f"feeder_{len(names) + 1}")
        feeder = {p: names[k] for p, k in kind.items() if uses[k] > 1}
        slots = _fill(order_of_use, radius, up, tray, station, sig, feeder)
    layout = Layout(slots, {"main": tuple(float(c) for c in station)})
    for i, group in enumerate((groups or [])[1:], start=1):
        done = [p for g in groups[:i] for p in g if p in slots]
        layout.stations[f"sub_{i}"] = _reclaim(layout, done, group, radius)
    return layout


def _fill(order_of_use, radius, up, tray, station, sig: dict[str, str], feeder: dict[str, str]) -> dict[str, Slot]:
    """Slots in rows from the tray edge nearest the station, in order of use; the parts
    of a feeder (``feeder[part]``) share its first part's slot."""
    corner = np.array(tray["corner"], float)
    size = np.array(tray["size"], float)
    gap = float(tray.get("spacing", 5.0))
    station = np.array(station, float)
    # fill along the tray edge nearest the station first
    near_x = corner[0] if abs(station[0] - corner[0]) <= abs(station[0] - corner[0] - size[0]) else corner[0] + size[0]
    step_x = 1.0 if near_x == corner[0] else -1.0
    first: dict[str, str] = {}                   # feeder -> the part whose slot it is
    laid = [p for p in order_of_use if p not in feeder or first.setdefault(feeder[p], p) == p]
    slots: dict[str, Slot] = {}
    row_x, row_width, y = near_x, 0.0, corner[1]
    top = corner[1] + size[1]
    # runs of identical parts used one after the other
    runs: list[list[str]] = []
    for p in laid:
        if runs and sig.get(p) is not None and sig.get(p) == sig.get(runs[-1][-1]):
            runs[-1].append(p)
        else:
            runs.append([p])
    for run in runs:
        length = sum(2 * (radius[p] + gap / 2) for p in run)
        if y > corner[1] and y + length > top + 1e-9 and length <= size[1] + 1e-9:
            row_x += step_x * row_width           # a run that fits a row whole gets one
            row_width, y = 0.0, corner[1]
        for p in run:
            r = radius[p] + gap / 2
            if y + 2 * r > top + 1e-9:
                row_x += step_x * row_width
                row_width, y = 0.0, corner[1]
            if abs(row_x + step_x * 2 * r - near_x) > size[0] + 1e-9:
                raise TrayFull(f"the tray ({size[0]:g} x {size[1]:g} mm) is too small for the parts "
                               f"({len(laid)} slots{', with feeders' if feeder else ''}); '{p}' does not fit")
            cx = row_x + step_x * r
            slots[p] = Slot(p, (float(cx), float(y + r), float(corner[2])), float(radius[p]), tuple(up[p]),
                            feeder=feeder.get(p))
            y += 2 * r
            row_width = max(row_width, 2 * r)
    return {p: slots[p] if p in slots else replace(slots[first[feeder[p]]], part=p)
            for p in order_of_use}


def _reclaim(layout: Layout, freed_parts: list[str], group: list[str], radius: dict[str, float]):
    """A station for a subassembly in the area its predecessors' parts freed: the freed
    slots' centroid, if the subassembly's bounding circle fits among them."""
    if not freed_parts:
        return layout.stations["main"]
    pts = np.array([layout.slots[p].center for p in freed_parts])
    rad = np.array([layout.slots[p].radius for p in freed_parts])
    centre = pts.mean(axis=0)
    reach = float(np.max(np.linalg.norm(pts[:, :2] - centre[:2], axis=1) + rad))
    need = float(max(radius[p] for p in group))
    layout.freed.append({"for": group, "from": freed_parts, "center": centre.round(4).tolist(),
                         "free_radius": round(reach, 4), "needed_radius": round(need, 4)})
    return tuple(float(c) for c in centre)


def layout_svg(layout: Layout, names: dict[str, str], reach: float, base, title: str) -> str:
    """A top view of the cell: the robot's reach, the station(s) and the tray slots; a
    feeder's parts, which share one slot, are drawn once with their count."""
    from ..viz.charts import layout_svg as draw

    shown: dict[tuple, list[Slot]] = {}
    for s in layout.slots.values():
        shown.setdefault((s.center, s.radius), []).append(s)
    slots = [{"center": center, "radius": radius, "beside": len(here) > 1,
              "label": names.get(here[0].part, here[0].part) if len(here) == 1
              else f"{here[0].feeder}: {len(here)} parts"} for (center, radius), here in shown.items()]
    return draw(slots, layout.stations, base, reach, title)
