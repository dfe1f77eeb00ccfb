"""The versions a bug report needs: archimedes and the packages its answers depend on.

Read from the installed distributions' metadata, so nothing heavy is imported to tell.
"""

from __future__ import annotations

import platform
from importlib import metadata

from . import __version__

# the packages whose releases change what archimedes computes
KEY_PACKAGES = ("manifold3d", "trimesh", "experta", "pybullet", "numpy")


def versions() -> dict[str, str]:
    """``{package: version}`` for archimedes, the key packages and Python."""
    out = {"archimedes": __version__}
    for name in KEY_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["python"] = platform.python_version()
    return out


def version_text() -> str:
    """``archimedes --version``: one ``package version`` line each."""
    return "\n".join(f"{k} {v}" for k, v in versions().items())


def version_line() -> str:
    """The versions on one line, for the end of an internal error."""
    return ", ".join(f"{k} {v}" for k, v in versions().items())
