"""Errors a user can act on.

Every problem with the user's input is an :class:`InputError`. The command line prints
``archimedes: <where>: <message>`` on one line and exits with status 2; it never prints
a traceback for these.
"""


class ArchimedesError(Exception):
    """Base class of every error archimedes raises on purpose."""

    exit_code = 1

    def __init__(self, message: str, where: str | None = None):
        super().__init__(message)
        self.message = message
        self.where = where

    def __str__(self) -> str:
        return f"{self.where}: {self.message}" if self.where else self.message


class InputError(ArchimedesError):
    """The input (a file, a part, an option) is wrong; the message says how."""

    exit_code = 2


class MissingExtraError(ArchimedesError):
    """A package this input or output needs is not installed: an optional one (of the
    extra ``extra`` in pyproject.toml), or with ``extra=None`` a required one that the
    environment lost."""

    exit_code = 2

    def __init__(self, package: str, extra: str | None, purpose: str):
        if extra is None:
            super().__init__(f"{purpose} needs the package '{package}', which archimedes requires "
                             f"but this environment lacks: pip install {package}")
        else:
            super().__init__(f"{purpose} needs the optional package '{package}': "
                             f"pip install 'archimedes[{extra}]'")
