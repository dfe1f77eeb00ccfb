"""Imports of heavy or optional packages, done only when a command needs them."""

from __future__ import annotations

import os
import sys

from .errors import MissingExtraError


def pybullet():
    """Import pybullet without the build banner its C code prints on stdout."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            try:
                import pybullet as module
            except ImportError:
                raise MissingExtraError("pybullet", "sim", "rendering and simulation") from None
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return module
