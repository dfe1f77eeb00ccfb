"""Part colours for pictures: the part's own colour, else one for its material."""

from __future__ import annotations

MATERIAL_COLORS = {
    "steel": (0.62, 0.64, 0.68),
    "stainless": (0.78, 0.80, 0.83),
    "brass": (0.85, 0.68, 0.30),
    "bronze": (0.72, 0.47, 0.22),
    "aluminium": (0.70, 0.74, 0.80),
    "nylon": (0.93, 0.92, 0.86),
    "abs": (0.25, 0.45, 0.75),
}
# steel parts of different categories are told apart by a tint
CATEGORY_TINT = {"pin": 0.80, "shaft": 0.88, "washer": 1.08, "bearing": 0.95}


def part_color(part) -> tuple[float, float, float]:
    if part.color:
        return tuple(part.color)
    base = MATERIAL_COLORS.get(part.material, (0.6, 0.6, 0.6))
    k = CATEGORY_TINT.get(part.category, 1.0)
    return tuple(min(1.0, c * k) for c in base)
