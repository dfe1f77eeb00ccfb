"""Units and tolerances, kept in one place.

Every length inside archimedes is in millimetres, every angle in radians unless a name
says ``_deg``. Input units are converted at the edge (the loader); outputs say their unit.

The tolerance model (also in the README):

* Two surfaces closer than ``tol.contact`` (0.01 mm) are in contact.
* Two parts *interpenetrate* when the volume of their intersection exceeds
  ``tol.interference`` (0.001 mm^3). Smaller overlaps are tessellation noise.
* A motion along ``d`` *grazes* a face, and so is not blocked by it, when
  ``|d . n| < tol.parallel``; a face met head-on blocks the motion at once.
* Blocking along a direction is computed exactly on the triangle meshes (vertex-face
  and edge-edge contacts of the translated polyhedra); nothing is sampled.
"""

from dataclasses import dataclass

UNITS_TO_MM = {
    "mm": 1.0,
    "millimeter": 1.0,
    "millimetre": 1.0,
    "cm": 10.0,
    "m": 1000.0,
    "meter": 1000.0,
    "metre": 1000.0,
    "in": 25.4,
    "inch": 25.4,
    "um": 0.001,
}


@dataclass(frozen=True)
class Tolerances:
    contact: float = 1e-2          # mm: surfaces this close touch
    interference: float = 1e-3     # mm^3: larger overlaps are interpenetration
    parallel: float = 1e-6         # |cos| below which a motion grazes a face
    fit_clearance: float = 0.1     # mm: largest radial gap still called a fit
    linear: float = 1e-6           # mm: numerical zero for lengths
    circular_segments: int = 48    # facets on a full circle of a CSG cylinder


tol = Tolerances()
