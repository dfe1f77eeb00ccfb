"""Atomic output: a file is either absent or complete, never half-written; and file names
made from the model's names, which never leave the folder they are written in."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from .errors import InputError


def file_stem(name: str) -> str:
    """``name`` as a file name of its own: every character but ASCII letters, digits,
    ``.``, ``-`` and ``_`` an underscore, and no leading dot (so no ``..``, no path)."""
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", name)
    return "_" + stem if stem.startswith(".") or not stem else stem


def atomic_write(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same directory."""
    path = Path(path)
    if path.exists() and path.is_dir():
        raise InputError("output path is a directory", str(path))
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the output directory: {exc.strerror}", str(parent)) from None
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise InputError(f"cannot write here: {exc.strerror}", str(path)) from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)   # mkstemp makes 0600; outputs get the usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def dump_data(data: dict, path: str | Path) -> str:
    """Plans and reports as YAML or JSON (by the file's extension), deterministically."""
    if str(path).endswith((".yaml", ".yml")):
        import yaml

        dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)     # libyaml's emitter where built
        return yaml.dump(data, Dumper=dumper, sort_keys=True, default_flow_style=None, width=100)
    import json

    return json.dumps(data, indent=2, sort_keys=True) + "\n"
