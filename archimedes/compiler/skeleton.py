"""Skeleton expansion: the compiler's macro step (paper §V).

A target is a folder: ``target.yaml`` (its name, file extension, how a location name is
spelt, how long a name may be) and one skeleton per action, ``<action>.tmpl``; and,
where text templates cannot say it, ``hook.py`` with any of ``location(x, y, z, yaw,
tilt, azimuth)`` (fields a location's skeleton needs beyond ``name``, ``x``, ``y``,
``z``, ``yaw``, ``tilt`` and ``azimuth``, such as an angle convention), ``check(text)`` (the syntax check of what the skeletons
emit: ``(errors, locations)``) and ``write(plan, params, tools, out_dir)`` (a target of
files rather than a program, as ``pert``). A hook is Python, run as the target is used,
like a rule file. A skeleton is text with
``{{name}}`` fields and ``{{#list}} ... {{/list}}`` sections repeated for each item of a
list (an item's fields, then the enclosing ones, fill the fields inside), and
``{{^list}} ... {{/list}}`` for what stands when the list is empty. A folder may also keep
``reference.yaml``: each statement its skeletons emit in the manual's form, against which
the syntax check tests every line (:mod:`archimedes.compiler.reference`). The generator
yields the program's lines; a writer puts them in a file. Adding a target is adding a
folder; tuning one is editing its skeletons.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

from ..errors import InputError
from ..fileio import file_stem, read_once
from ..yamlio import Where, check_keys, read_yaml

SECTION = re.compile(r"{{#(\w+)}}(.*?){{/\1}}", re.S)
INVERTED = re.compile(r"{{\^(\w+)}}(.*?){{/\1}}", re.S)
FIELD = re.compile(r"{{(\w+)}}")


def render(template: str, ctx: dict, where: str = "skeleton") -> str:
    """Expand one skeleton with ``ctx``; a field it names but ``ctx`` lacks is an error."""
    def section(m):
        items = ctx.get(m.group(1))
        if items is None:
            raise InputError(f"the skeleton's section '{m.group(1)}' has no list to repeat over", where)
        return "".join(render(m.group(2), {**ctx, **item}, where) for item in items)

    text = SECTION.sub(section, template)

    def inverted(m):          # {{^list}} ... {{/list}}: once when the list is empty
        if m.group(1) not in ctx:
            raise InputError(f"the skeleton's section '{m.group(1)}' has no list to test", where)
        return render(m.group(2), ctx, where) if not ctx[m.group(1)] else ""

    text = INVERTED.sub(inverted, text)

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
        check_keys(data, {"name", "description", "extension", "location_name", "comment", "name_limit", "charset",
                          "robots"}, where.at(data), {"name", "extension"})
        self.name = str(data["name"])
        self.extension = str(data["extension"])
        self.description = str(data.get("description", ""))
        self.location_name = str(data.get("location_name", "{kind}_{part}"))
        self.comment = str(data.get("comment", "#"))
        self.name_limit = data.get("name_limit", 32)
        if not isinstance(self.name_limit, int) or isinstance(self.name_limit, bool) or self.name_limit < 8:
            raise where.at(data, "name_limit").error("name_limit must be a whole number of characters, 8 or more")
        self.charset = str(data.get("charset", "utf-8"))
        if self.charset not in ("utf-8", "ascii"):
            raise where.at(data, "charset").error("charset must be utf-8 or ascii")
        robots = data.get("robots")
        if robots is not None and not (isinstance(robots, list) and robots
                                       and all(r in ("scara", "six_axis") for r in robots)):
            raise where.at(data, "robots").error("robots must list the robot kinds the language drives "
                                                 "(scara, six_axis)")
        self.robots = tuple(robots) if robots else None     # None: a target for any robot (sim, pert)
        self._hook = None
        self._reference = None

    def serves(self, kind: str) -> bool:
        """Whether the target's language drives a robot of ``kind``."""
        return self.robots is None or kind in self.robots

    # --- the hook ---------------------------------------------------------------------
    @property
    def hook(self):
        """The folder's ``hook.py`` as a module, or ``None``."""
        if self._hook is None:
            path = self.folder / "hook.py"
            self._hook = read_once(path, lambda: _load_hook(self.name, path)) if path.is_file() else False
        return self._hook or None

    def location(self, x: float, y: float, z: float, yaw: float, tilt: float = 0.0, azimuth: float = 0.0,
                 joints=None) -> dict:
        """The fields a location's skeleton needs beyond the numbers, from the hook; a
        leant tool (a six-axis arm's side insertion) needs a hook that takes its tilt.
        A hook whose ``location`` takes ``joints`` is also given the robot's joints there
        (degrees, ``None`` out of reach), for a language that names the arm's
        configuration (RAPID's robconf)."""
        fn = getattr(self.hook, "location", None)
        extra = {"joints": joints} if fn and _takes(fn, "joints") else {}
        if not tilt:
            return fn(x, y, z, yaw, **extra) if fn else {}
        try:
            return fn(x, y, z, yaw, tilt, azimuth, **extra) if fn else {}
        except TypeError:
            raise InputError(f"target '{self.name}' cannot write a tool leant {tilt:g} deg from straight down "
                             "(its hook.py location() takes no tilt)", str(self.folder)) from None

    @property
    def writes_files(self) -> bool:
        return hasattr(self.hook, "write")

    def write(self, plan, params: dict, tools: dict, out_dir: Path) -> list[str]:
        return self.hook.write(plan, params, tools, out_dir)

    @property
    def reference(self):
        """The reference forms of the target's statements (``reference.yaml``), or ``None``."""
        if self._reference is None:
            from .reference import load

            path = self.folder / "reference.yaml"
            self._reference = (read_once(path, lambda: load(self.folder)) if path.is_file() else None) or False
        return self._reference or None

    def check(self, text: str) -> tuple[list[str], dict]:
        """The target's syntax check of a program, ``(errors, locations)``: the hook's own
        check, then every statement against the reference forms, where the target keeps
        them."""
        fn = getattr(self.hook, "check", None)
        if fn is None:
            raise InputError(f"target '{self.name}' has no syntax check (hook.py: check)", str(self.folder))
        errors, locations = fn(text)
        ref = self.reference
        if ref is not None:
            manual = []
            for no, raw in enumerate(text.splitlines(), 1):
                line = raw.strip()
                if line and not line.startswith(self.comment) and ref.statement_of(line) is None:
                    manual.append(f"{no}: takes none of the {ref.language} reference forms "
                                  f"(reference.yaml): {line}")
            # by line, the manual's word first on a line both find wrong
            errors = sorted(manual + errors, key=lambda e: int(e.split(":", 1)[0]) if e[:1].isdigit() else 1 << 30)
        return errors, locations

    def file_name(self, assembly: str) -> str:
        """The program's file name for the assembly ``assembly``."""
        return f"{file_stem(assembly)}.{self.extension}"

    def skeleton(self, action: str) -> str:
        path = self.folder / f"{action}.tmpl"
        if not path.is_file():
            raise InputError(f"target '{self.name}' has no skeleton for '{action}' ({path.name})", str(self.folder))
        return path.read_text(encoding="utf-8")

    def generate(self, actions: list[dict]):
        """Yield the program's lines: each action's skeleton, expanded (each skeleton
        read once a program)."""
        skeletons: dict[str, str | None] = {}
        for action in actions:
            kind = action["action"]
            if kind not in skeletons:
                skeletons[kind] = None if kind in OPTIONAL and not (self.folder / f"{kind}.tmpl").is_file() \
                    else self.skeleton(kind)
            if skeletons[kind] is None:
                continue
            text = render(skeletons[kind], action, f"{self.folder.name}/{kind}.tmpl")
            if self.charset == "ascii":      # a controller that reads ASCII: names in comments escaped
                text = text.encode("ascii", "backslashreplace").decode("ascii")
            for line in text.splitlines():
                yield line.rstrip()


@lru_cache(maxsize=None)
def _takes(fn, name: str) -> bool:
    """Whether the function ``fn`` has a parameter ``name``."""
    import inspect

    return name in inspect.signature(fn).parameters


def _load_hook(target: str, path: Path):
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"archimedes_target_{target}", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as exc:      # a target folder is user data: its failure is named
        raise InputError(f"the target's hook failed to load: {type(exc).__name__}: {exc}", str(path)) from None
    return module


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
