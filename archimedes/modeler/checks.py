"""``archimedes check``: a validated assembly's summary and the warnings a designer wants."""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from ..constants import model_tolerances
from ..model.assembly import Assembly
from ..boxes import overlapping_pairs
from .protocol import Modeler


def _distance_to(solid: mf.Manifold, point, search: float) -> float:
    probe = mf.Manifold.sphere(1e-4, 8).translate(tuple(float(x) for x in point))
    return float(probe.min_gap(solid, search))


def check_assembly(asm: Assembly, modeler: Modeler) -> dict:
    """Per-part measures, the subassemblies and welds, and warnings; plain data."""
    names = asm.names
    parts = []
    for name in names:
        p = asm.parts[name]
        prop = modeler.properties(name)
        parts.append({
            "name": name,
            "category": p.category,
            "category_inferred": p.category_inferred,
            "material": p.material,
            "material_inferred": p.material_inferred,
            "source": p.source,
            "volume_mm3": round(prop.volume, 3),
            "mass_g": round(prop.mass, 3),
            "center_of_mass": [round(x, 3) for x in prop.center_of_mass],
            "bbox_min": [round(x, 3) for x in prop.bbox_min],
            "bbox_max": [round(x, 3) for x in prop.bbox_max],
            "bounding_sphere_radius": round(prop.sphere_radius, 3),
        })
    warnings = list(asm.warnings)
    # a part touching nothing (nothing within the gap tolerance) would float
    gap = model_tolerances().gap
    boxes = np.array([asm.parts[n].bounds for n in names])
    touching = set()
    for i, j in overlapping_pairs(boxes, margin=gap):
        a, b = asm.parts[names[i]], asm.parts[names[j]]
        if a.solid.min_gap(b.solid, 2 * gap) <= gap:
            touching.update((a.name, b.name))
    if len(names) > 1:
        for n in names:
            if n not in touching:
                warnings.append(f"part '{n}' touches no other part (it would float)")
    for w in asm.welds:
        for pt in w.points:
            for pname in w.parts:
                d = _distance_to(asm.parts[pname].solid, pt, 1.0)
                if d > 0.05:
                    warnings.append(f"weld '{w.name}': point {list(pt)} is {d:.3g} mm from part "
                                    f"'{pname}' (a weld point should lie on both parts)")
    for p in parts:
        if p["category_inferred"]:
            warnings.append(f"part '{p['name']}': category '{p['category']}' inferred from its geometry")
    lo, hi = asm.bounds
    return {
        "assembly": asm.name,
        "source": asm.source,
        "input_units": asm.input_units,
        "parts": parts,
        "subassemblies": [s.to_data() for s in asm.subassemblies],
        "welds": [w.to_data() for w in asm.welds],
        "bbox_min": [round(float(x), 3) for x in lo],
        "bbox_max": [round(float(x), 3) for x in hi],
        "total_mass_g": round(sum(p["mass_g"] for p in parts), 3),
        "warnings": warnings,
    }


def format_check(report: dict) -> str:
    """The check report as a plain-text table."""
    rows = [("part", "category", "material", "volume mm3", "mass g", "size x*y*z mm")]
    for p in report["parts"]:
        size = "x".join(f"{b - a:.2f}" for a, b in zip(p["bbox_min"], p["bbox_max"]))
        rows.append((p["name"], p["category"] + ("*" if p["category_inferred"] else ""),
                     p["material"] + ("*" if p["material_inferred"] else ""),
                     f"{p['volume_mm3']:.2f}", f"{p['mass_g']:.3f}", size))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = [f"{report['assembly']}: {len(report['parts'])} parts, {report['total_mass_g']:.2f} g "
             f"(input units: {report['input_units']}; lengths below in mm)"]
    for k, r in enumerate(rows):
        lines.append("  " + "  ".join(c.ljust(w) if i < 3 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))))
        if k == 0:
            lines.append("  " + "  ".join("-" * w for w in widths))
    if any(p["category_inferred"] or p["material_inferred"] for p in report["parts"]):
        lines.append("  * inferred (category from the geometry, material from the category)")
    for s in report["subassemblies"]:
        lines.append(f"subassembly {s['name']}: {', '.join(s['parts'])}")
    for w in report["welds"]:
        lines.append(f"weld {w['name']}: {' + '.join(w['parts'])}, {len(w['points'])} spot(s), "
                     f"approach {[round(a, 3) for a in w['approach']]}")
    for w in report["warnings"]:
        lines.append(f"warning: {w}")
    return "\n".join(lines)
