"""Identifiers a target accepts, derived from the names in the model.

A part, weld or assembly may be named anything printable (``00007``, ``M8 bolt``,
``plaque-été``), but a robot language takes identifiers: a letter first, then letters,
digits and ``_``, up to the target's ``name_limit``. Each program gets one
:class:`Names`, which spells every name so and keeps the spelling one to one: two names
never share an identifier, and the program's header lists every name it respelt.
"""

from __future__ import annotations

import re
import unicodedata
import zlib

_NOT_IDENT = re.compile(r"[^A-Za-z0-9_]")


def shorten(ident: str, limit: int) -> str:
    """``ident`` cut to ``limit`` characters, kept apart by a checksum (stable across runs)."""
    if len(ident) <= limit:
        return ident
    return ident[: limit - 3] + format(zlib.crc32(ident.encode()) % 997, "03d")


def spell(name: str) -> str:
    """``name`` as an identifier: accents dropped, every other character outside
    ``[A-Za-z0-9_]`` an underscore, and a leading ``n`` before a digit or underscore."""
    plain = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode("ascii")
    ident = _NOT_IDENT.sub("_", plain)
    return ident if ident[:1].isalpha() else "n" + ident


class Names:
    """The identifiers of one program: ``names(name)`` spells ``name`` (and
    ``names.location(kind, part)`` a location of a part, in the target's
    ``location_name`` form), the same name the same way every time, and no two names
    alike."""

    def __init__(self, limit: int, location_form: str = "{kind}_{part}"):
        self.limit, self.location_form = limit, location_form
        self.ident_of: dict[str, str] = {}
        self.name_of: dict[str, str] = {}

    def __call__(self, name: str) -> str:
        return self._register(name, spell(name))

    def location(self, kind: str, part: str) -> str:
        key = f"{kind}\0{part}"
        if key in self.ident_of:
            return self.ident_of[key]
        return self._register(key, self.location_form.format(kind=kind, part=spell(part)))

    def _register(self, name: str, ident: str) -> str:
        if name in self.ident_of:
            return self.ident_of[name]
        ident = shorten(ident, self.limit)
        n = 1
        while ident in self.name_of:             # taken by another name: a suffix of its own
            n += 1
            ident = shorten(f"{ident[: self.limit - 4]}_{n}", self.limit)
        self.ident_of[name], self.name_of[ident] = ident, name
        return ident

    def respelt(self) -> list[dict]:
        """``{"ident", "name"}`` for each name (not location) the program spells otherwise."""
        return [{"ident": i, "name": n} for n, i in sorted(self.ident_of.items(), key=lambda kv: kv[1])
                if "\0" not in n and i != n]
