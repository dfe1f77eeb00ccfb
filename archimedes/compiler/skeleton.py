"""Skeleton expansion: the compiler's macro step (paper §V).

A target is a folder: ``target.yaml`` (its name, file extension, how a location name is
spelt) and one skeleton per action, ``<action>.tmpl``. A skeleton is text with
``{{name}}`` fields and ``{{#list}} ... {{/list}}`` sections repeated for each item of a
list (an item's fields, then the enclosing ones, fill the fields inside). The generator
yields the program's lines; a writer puts them in a file. Adding a target is adding a
folder; tuning one is editing its skeletons.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import InputError
from ..model.yamlio import Where, check_keys, read_yaml

SECTION = re.compile(r"{{#(\w+)}}(.*?){{/\1}}", re.S)
FIELD = re.compile(r"{{(\w+)}}")


def render(template: str, ctx: dict, where: str = "skeleton") -> str:
    """Expand one skeleton with ``ctx``; a field it names but ``ctx`` lacks is an error."""
    def section(m):
        items = ctx.get(m.group(1))
        if items is None:
            raise InputError(f"the skeleton's section '{m.group(1)}' has no list to repeat over", where)
        return "".join(render(m.group(2), {**ctx, **item}, where) for item in items)

    text = SECTION.sub(section, template)

    def field(m):
        if m.group(1) not in ctx:
            raise InputError(f"the skeleton uses '{{{{{m.group(1)}}}}}', which this action does not give", where)
        return str(ctx[m.group(1)])

    return FIELD.sub(field, text)


OPTIONAL = {"step"}      # actions a target may leave out (a step boundary marks no motion)


class Target:
    """A target folder: its settings and its skeletons."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        data = read_yaml(self.folder / "target.yaml")
        where = Where(self.folder / "target.yaml")
        check_keys(data, {"name", "description", "extension", "generator", "location_name", "comment"},
                   where.at(data), {"name", "extension"})
        self.name = str(data["name"])
        self.extension = str(data["extension"])
        self.generator = str(data.get("generator", "skeleton"))
        self.description = str(data.get("description", ""))
        self.location_name = str(data.get("location_name", "{kind}_{part}"))
        self.comment = str(data.get("comment", "#"))

    def skeleton(self, action: str) -> str:
        path = self.folder / f"{action}.tmpl"
        if not path.is_file():
            raise InputError(f"target '{self.name}' has no skeleton for '{action}' ({path.name})", str(self.folder))
        return path.read_text(encoding="utf-8")

    def generate(self, actions: list[dict]):
        """Yield the program's lines: each action's skeleton, expanded."""
        for action in actions:
            if action["action"] in OPTIONAL and not (self.folder / f"{action['action']}.tmpl").is_file():
                continue
            text = render(self.skeleton(action["action"]), action, f"{self.folder.name}/{action['action']}.tmpl")
            for line in text.splitlines():
                yield line.rstrip()


def targets_dir() -> Path:
    return Path(__file__).parent / "targets"


def registry(extra_dirs=()) -> dict[str, Target]:
    """Every target by name: the bundled folders, then those under ``extra_dirs``."""
    out = {}
    for root in [targets_dir(), *map(Path, extra_dirs)]:
        if not root.is_dir():
            raise InputError("targets directory not found", str(root))
        for folder in sorted(p for p in root.iterdir() if (p / "target.yaml").is_file()):
            t = Target(folder)
            out[t.name] = t
    return out
