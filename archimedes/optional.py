"""Imports of heavy or optional packages, done only when a command needs them."""

from __future__ import annotations

import contextlib
import os
import sys

from .errors import MissingExtraError


@contextlib.contextmanager
def quiet_stdout():
    """Send what C code prints meanwhile (pybullet's build banner goes to stderr, some
    of its messages to stdout) to /dev/null. Use it only around the import and connect."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(os.devnull, "w") as null:
            for fd in saved:
                os.dup2(null.fileno(), fd)
            try:
                yield
            finally:
                _flush_c_stdout()   # C's stdio buffers must empty while they point there
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)


def _flush_c_stdout() -> None:
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


def pybullet():
    """Import pybullet, quietly."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with quiet_stdout():
        try:
            import pybullet as module
        except ImportError:
            raise MissingExtraError("pybullet", None, "rendering and simulation") from None
    return module
