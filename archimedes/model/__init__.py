"""Stage 1: the assembly input. ``load_assembly`` returns an :class:`Assembly`."""

from .assembly import Assembly, Part, Subassembly, Weld
from .loader import library_names, load_assembly, resolve

__all__ = ["Assembly", "Part", "Subassembly", "Weld", "library_names", "load_assembly", "resolve"]
