"""Bundled data: templates here, and the user-editable top-level directories.

``parts_library/`` and ``knowledge_base/`` sit at the top of the repository and are
installed as ``archimedes.parts_library`` and ``archimedes.knowledge_base``; they are
found through :mod:`importlib.resources`, never through the working directory.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from pathlib import Path

from ..errors import InputError


def data_dir(package: str) -> Path:
    """Filesystem path of a bundled data package (``parts_library``, ``knowledge_base``)."""
    return Path(str(resources.files(f"archimedes.{package}")))


def template(name: str) -> str:
    return (resources.files("archimedes.resources") / "templates" / name).read_text(encoding="utf-8")


@lru_cache(maxsize=None)
def knowledge(name: str) -> dict:
    """A YAML file of ``knowledge_base/`` as plain data."""
    from ..yamlio import read_yaml

    path = data_dir("knowledge_base") / f"{name}.yaml"
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError("expected a mapping at the top", str(path))
    return data
