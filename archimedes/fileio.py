"""Atomic output: a file is either absent or complete, never half-written; file names
made from the model's names, which never leave the folder they are written in; and
code and forms read from files once a process while the files are unchanged."""

from __future__ import annotations

import os
import re
import stat
import tempfile
from pathlib import Path

from .errors import InputError


_READ: dict[tuple, object] = {}


def read_once(path: Path, load):
    """``load()``, kept while the file at ``path`` holds the same bytes: a rule file, a
    target's hook module and its reference forms are read once a process, not once a
    plan or a compilation (a batch plans hundreds of models in one, and a notebook
    re-plans after each rule edit: the edited file is read again, however soon)."""
    import hashlib

    key = (str(path.resolve()), hashlib.sha256(path.read_bytes()).hexdigest())
    if key not in _READ:
        _READ[key] = load()
    return _READ[key]


def file_stem(name: str) -> str:
    """``name`` as a file name of its own: every character but ASCII letters, digits,
    ``.``, ``-`` and ``_`` an underscore, and no leading dot (so no ``..``, no path)."""
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", name)
    return "_" + stem if stem.startswith(".") or not stem else stem


MB = 1 << 20
# the largest input of each kind read whole (a YAML or JSON file: an assembly, plan,
# config, workcell or manifest; a program; a mesh or CAD file)
READ_LIMITS = {"text": 64 * MB, "mesh": 512 * MB}


def _admit(st: os.stat_result, path: Path, kind: str, what: str) -> int:
    """The kind's limit, once ``st`` is a regular file within it."""
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"the {what} is not a regular file (a directory, device or pipe)", str(path))
    limit = READ_LIMITS[kind]
    if st.st_size > limit:
        raise InputError(f"the {what} is {st.st_size / MB:.0f} MB; the limit is {limit // MB} MB", str(path))
    return limit


def check_input(path: str | Path, kind: str = "mesh", what: str = "file") -> None:
    """Refuse an input that a library will read by its path unless it is a regular file
    within the kind's limit (:func:`read_input`'s test, without reading it)."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{what} not found", str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot read the {what}: {exc.strerror or exc}", str(path)) from None
    _admit(st, path, kind, what)


def read_input(path: str | Path, kind: str = "text", what: str = "file") -> bytes:
    """The bytes of an input file, refused unless it is a regular file no larger than
    the kind's limit (a device, a FIFO or ``/dev/zero`` would read for ever)."""
    path = Path(path)
    try:
        # opened without blocking: a FIFO with no writer would wait here for ever
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            limit = _admit(os.fstat(fh.fileno()), path, kind, what)
            data = fh.read(limit + 1)
    except FileNotFoundError:
        raise InputError(f"{what} not found", str(path)) from None
    except IsADirectoryError:
        raise InputError(f"the {what} is not a regular file (a directory, device or pipe)", str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot read the {what}: {exc.strerror or exc}", str(path)) from None
    if len(data) > limit:
        raise InputError(f"the {what} grew past the limit of {limit // MB} MB as it was read", str(path))
    return data


def read_text_input(path: str | Path, what: str = "file") -> str:
    """An input text file (UTF-8), bounded as :func:`read_input`."""
    try:
        return read_input(path, "text", what).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"the {what} is not UTF-8 text (byte {exc.start})", str(path)) from None


def atomic_write(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same directory. What
    stands at ``path`` must be a regular file, or nothing: a FIFO, a device or a
    directory is refused, never replaced."""
    path = Path(path)
    try:
        mode = path.lstat().st_mode             # what stands there, a link itself
    except OSError:
        mode = None
    if mode is not None:
        if path.is_dir():
            raise InputError("output path is a directory", str(path))
        if not stat.S_ISREG(mode):
            raise InputError("output path exists and is not a regular file (a device, pipe, socket or link); "
                             "not replaced", str(path))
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
