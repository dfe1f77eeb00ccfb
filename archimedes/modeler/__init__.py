"""The modeler: the one module that owns geometry (paper section III).

:class:`Modeler` is the interface; :class:`ManifoldModeler` answers it in-process with
manifold3d and numpy. :mod:`.geometry` holds the pure predicates.
"""

from .manifold_modeler import ManifoldModeler
from .protocol import Contact, Modeler, Properties, RestingPose

__all__ = ["Contact", "ManifoldModeler", "Modeler", "Properties", "RestingPose"]
