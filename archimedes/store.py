"""The user's cache folder: what depends only on the geometry, kept by a digest of it.

Each kind of entry has a folder of its own (``relations/``, ``interference/``,
``fixtures/``, ``vhacd/``) under ``$ARCHIMEDES_CACHE_DIR``, else ``$XDG_CACHE_HOME/archimedes``, else
``~/.cache/archimedes``, and a size limit: past it the least recently used entries go.
``--no-cache`` (any command), or ``ARCHIMEDES_NO_CACHE=1``, neither reads nor writes it.
An entry that cannot be read is a miss and is written anew: the cache is never a reason
for a run to fail, and a folder that cannot be written only makes the next run slower.
"""

from __future__ import annotations

import hashlib
import json
import os
from contextvars import ContextVar
from functools import lru_cache
from pathlib import Path

import numpy as np

from .errors import ArchimedesError
from .fileio import atomic_write

ENABLED = ContextVar("cache", default=True)       # --no-cache sets it off
LIMIT_BYTES = 256 * 2**20                          # per kind of entry


def root() -> Path:
    return Path(os.environ.get("ARCHIMEDES_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "archimedes"))


def enabled() -> bool:
    return ENABLED.get() and os.environ.get("ARCHIMEDES_NO_CACHE", "") in ("", "0")


@lru_cache(maxsize=None)
def code_digest(*paths: str) -> str:
    """The source of the package's files and folders ``paths`` (relative to it): a
    change to the code that computes an entry is a miss."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for rel in paths:
        target = here / rel
        for p in sorted(target.glob("*.py")) if target.is_dir() else [target]:
            h.update(str(p.relative_to(here)).encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def geometry_digest(asm) -> str:
    """The assembly's parts as the geometry sees them: each name, material, category
    and design-frame mesh."""
    h = hashlib.sha256()
    for name in asm.names:
        p = asm.parts[name]
        h.update(json.dumps([name, p.material, p.category]).encode())
        h.update(np.ascontiguousarray(p.design_vertices, np.float64).tobytes())
        h.update(np.ascontiguousarray(p.faces, np.int64).tobytes())
    return h.hexdigest()


def digest(*parts) -> str:
    """A digest of plain data (JSON-able, with anything else by its ``str``)."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def read(kind: str, key: str):
    """The entry's data, or ``None``: a miss, an entry that cannot be read, or the cache
    is off."""
    if not enabled():
        return None
    path = root() / kind / f"{key}.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        os.utime(path)                       # recently used
        return data
    except (OSError, ValueError):
        return None


def write(kind: str, key: str, data, limit: int | None = None) -> None:
    """Store the entry, then trim the kind's folder to ``limit`` bytes (default
    :data:`LIMIT_BYTES`), oldest use first."""
    if not enabled():
        return
    folder = root() / kind
    limit = LIMIT_BYTES if limit is None else limit
    try:
        atomic_write(folder / f"{key}.json", json.dumps(data, separators=(",", ":")))
        entries = sorted(folder.glob("*.json"), key=lambda p: p.stat().st_mtime)
        total = sum(p.stat().st_size for p in entries)
        for p in entries:
            if total <= limit:
                break
            total -= p.stat().st_size
            p.unlink(missing_ok=True)
    except (OSError, ArchimedesError):
        pass


def kept(kind: str, key, compute, to_data=lambda x: x, from_data=lambda x: x):
    """``compute()``, or what it gave before for the same key: ``key()`` gives the plain
    data it depends on (called only when the cache is on, as it may hash meshes);
    ``to_data`` and ``from_data`` turn the value into plain data and back. An entry that
    ``from_data`` cannot read is a miss."""
    if not enabled():
        return compute()
    name = digest(kind, *key())
    data = read(kind, name)
    if data is not None:
        try:
            return from_data(data)
        except (KeyError, TypeError, ValueError, AttributeError):
            pass
    value = compute()
    write(kind, name, to_data(value))
    return value

