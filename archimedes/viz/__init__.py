"""Pictures and viewers (PNG, GLB, HTML) of assemblies and their views."""

from .export import FORMATS, write_view
from .render import Body

__all__ = ["Body", "FORMATS", "write_view"]
