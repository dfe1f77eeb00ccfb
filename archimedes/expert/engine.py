"""The rule engine: rule files from directories, composed into one experta engine.

A rule file is a Python module in ``rules/`` (or a directory given with ``--rules``)
that defines one or more subclasses of :class:`RuleSet`, each a mixin of experta rules.
The engine class is composed from every mixin found (experta collects rules with
``inspect.getmembers``, so mixins work). Rules are disabled by name in the config
(``knowledge_base/rules.yaml`` or ``--config``). Each firing is recorded with the facts
it matched, for the explanations.
"""

from __future__ import annotations

import importlib.util
import sys
import traceback
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path

from .. import experta_compat  # noqa: F401  (makes experta importable first)
from ..errors import ArchimedesError, InputError
from ..experta_compat import KnowledgeEngine, Rule
from ..fileio import read_once
from ..knowledge_base.facts import LONG_LIST, sentence
from ..resources import data_dir


class RuleSet:
    """Base of every rule mixin. Subclass it in a rule file; name rule methods
    ``<module>_<what>`` and give each a docstring that states its condition."""


@dataclass(eq=False)
class Firing:
    """One rule firing: the rule, its docstring's first line and the facts it matched
    (``matched``, in the order they were declared), and what it declared (``effects``,
    as :func:`describe` puts them; a rule may append a line of its own).

    The matched facts are put in words only when asked for (``facts``, ``because``): a
    search judges thousands of steps and explains a few. experta's facts never change
    once declared (a modify is a new fact), so the words are those of the firing."""

    rule: str
    summary: str
    module: str
    matched: tuple = ()
    effects: list[str] = field(default_factory=list)

    @cached_property
    def facts(self) -> list[str]:
        """The matched facts as ``Name(key=value, ...)``."""
        return [describe(f) for f in self.matched]

    @cached_property
    def because(self) -> list[str]:
        """The same facts in plain words."""
        return [sentence(f) for f in self.matched]

    def __eq__(self, other) -> bool:
        return isinstance(other, Firing) and self.to_data() == other.to_data()

    __hash__ = None        # mutable (its effects grow while it runs)

    def to_data(self) -> dict:
        return {"rule": self.rule, "module": self.module, "summary": self.summary,
                "facts": self.facts, "because": self.because, "effects": self.effects}

    def sentence(self) -> str:
        """``rule: summary Because fact; fact.``"""
        return f"{self.rule}: {self.summary} Because {'; '.join(self.because)}."


# A run of the rules (one step judged) that fires more often, or runs longer, than this
# has a rule that feeds itself (a fact declared per fact, a modify that re-matches): it
# is stopped, naming the rule that fired most. The library's steps fire at most a handful of
# rules each (the wheel 4, the gearbox 5).
MAX_FIRINGS = 100_000
MAX_SECONDS = 60.0


class BaseEngine(KnowledgeEngine):
    """The engine the rule mixins are composed onto: parameters, explanations, helpers."""

    disabled: frozenset = frozenset()

    def __init__(self, params: dict):
        self.params = params
        self.firings: list[Firing] = []
        self._current: Firing | None = None
        self.retracted: list | None = None      # while a list: (id, fact) of the facts retracted
        super().__init__()

    def retract(self, idx_or_declared_fact):
        if self.retracted is not None:
            fact = idx_or_declared_fact
            if isinstance(fact, int):
                self.retracted.append((fact, self.facts.get(fact)))
            else:
                self.retracted.append((fact.get("__factid__"), fact))
        return super().retract(idx_or_declared_fact)

    # experta builds its Rete network from get_rules(): disabled rules never enter it
    def get_rules(self):
        return [r for r in super().get_rules() if r._wrapped.__name__ not in self.disabled]

    def retract_all(self, ids) -> None:
        """Retract the facts ``ids``, in that order, and leave the matching to the next
        declaration or run: experta matches each retraction when it is made, and then
        asks every rule's conflict set for its changes (the whole network, once a
        fact), but while it runs it only records them, so the matcher takes them all in
        one pass, deletions first, as it would one by one."""
        running, self.running = self.running, True
        try:
            for fid in ids:
                self.retract(fid)
        finally:
            self.running = running

    def run(self, steps=float("inf")):
        """experta's run loop, recording each activation (rule and matched facts).

        Written here rather than hooked: experta's own loop formats every activation's
        facts into a log string even with logging off (a cost on every firing), and
        gives no place to name the rule file whose rule raised."""
        import time
        from collections import Counter

        self.running = True
        started, fired = time.monotonic(), Counter()
        while steps > 0 and self.running:
            added, removed = self.get_activations()
            self.strategy.update_agenda(self.agenda, added, removed)
            activation = self.agenda.get_next()
            if activation is None:
                break
            steps -= 1
            fn = activation.rule._wrapped
            fired[fn.__name__] += 1
            total = sum(fired.values())
            if total > MAX_FIRINGS or (total % 256 == 0 and time.monotonic() - started > MAX_SECONDS):
                rule, times = fired.most_common(1)[0]
                raise InputError(f"the rules ran away: {total:,} firings in {time.monotonic() - started:.0f} s "
                                 f"judging one step (limits {MAX_FIRINGS:,} firings, {MAX_SECONDS:g} s); rule "
                                 f"'{rule}' fired {times:,} times: it feeds itself", _where_defined(activation))
            # experta keeps the matched facts in a set: list them in declaration order
            facts = sorted(activation.facts, key=lambda f: f.get("__factid__", 0))
            self._current = Firing(fn.__name__, summary(fn), fn.__module__, tuple(facts))
            self.firings.append(self._current)
            try:
                activation.rule(self, **{k: v for k, v in activation.context.items() if not k.startswith("__")})
            except ArchimedesError:
                raise
            except Exception as exc:   # a rule file is user data: its failure is named, not a crash
                raise InputError(f"rule '{fn.__name__}' raised {type(exc).__name__}: {exc}",
                                 _where_raised(exc, fn)) from None
            self._current = None
        self.running = False

    # --- helpers for rule bodies ------------------------------------------------------
    def record(self, fact):
        """Declare a conclusion and note it on the running firing's explanation."""
        self.declare(fact)
        if self._current is not None:
            self._current.effects.append(describe(fact))
        return fact


def _where_defined(activation) -> str:
    """``file:line`` where the rule that would fire next is defined."""
    fn = activation.rule._wrapped
    return f"{fn.__code__.co_filename}:{fn.__code__.co_firstlineno}"


def _where_raised(exc: Exception, fn) -> str:
    """``file:line`` of the deepest frame of the rule's own file in the traceback."""
    source = fn.__code__.co_filename
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename == source]
    return f"{source}:{frames[-1].lineno}" if frames else source


@lru_cache(maxsize=None)
def summary(fn) -> str:
    """The first sentence of a rule's docstring, on one line."""
    text = " ".join((fn.__doc__ or "").split("\n\n")[0].split())
    end = text.find(". ")
    return text if end < 0 else text[: end + 1]


def describe(fact) -> str:
    """A fact as ``Name(key=value, ...)`` without experta's internal keys."""
    items = ", ".join(f"{k}={_short(v)}" for k, v in fact.as_dict().items() if not str(k).startswith("__"))
    return f"{type(fact).__name__}({items})"


def _short(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, tuple) and len(v) > LONG_LIST:           # as the sentences write it
        return "(" + ", ".join(_short(x) for x in v[:LONG_LIST - 1]) + f", ... {len(v) - LONG_LIST + 1} more)"
    if isinstance(v, tuple) and v and all(isinstance(x, float) for x in v):
        return "(" + ", ".join(f"{x:.3g}" for x in v) + ")"
    return repr(v)


# --- loading --------------------------------------------------------------------------

def bundled_rules_dir() -> Path:
    return data_dir("rules")


def rule_files(extra_dirs=()) -> list[Path]:
    """Rule files: the bundled ones, then those of each extra directory, each sorted."""
    out = []
    for d in [bundled_rules_dir(), *map(Path, extra_dirs)]:
        if not d.is_dir():
            raise InputError("rules directory not found", str(d))
        out += sorted(p for p in d.glob("*.py") if not p.name.startswith("_"))
    return out


def load_rule_sets(extra_dirs=()) -> list[type]:
    """Import every rule file and return its :class:`RuleSet` mixins, in file order
    (each file once a process while it is unchanged: an edited one is imported again)."""
    mixins, seen = [], {}
    for path in rule_files(extra_dirs):
        module = read_once(path, lambda: _import(path))
        found = [obj for obj in vars(module).values()
                 if isinstance(obj, type) and issubclass(obj, RuleSet) and obj is not RuleSet
                 and obj.__module__ == module.__name__]
        for cls in found:
            for name, member in vars(cls).items():
                if isinstance(member, Rule):
                    if name in seen:
                        raise InputError(f"rule '{name}' is defined twice (also in {seen[name]}); "
                                         "one would hide the other", str(path))
                    seen[name] = str(path)
        mixins += found
    return mixins


def _import(path: Path):
    name = f"archimedes_rules_{path.parent.name}_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:
        sys.modules.pop(name, None)
        raise InputError(f"syntax error in rule file: {exc.msg}", f"{path}:{exc.lineno}") from None
    except Exception as exc:  # a rule file that fails to import, for any reason
        sys.modules.pop(name, None)
        line = _line_in(path, exc)
        raise InputError(f"rule file failed to load: {type(exc).__name__}: {exc}", f"{path}:{line}") from None
    return module


def _line_in(path: Path, exc: BaseException) -> int:
    for frame in reversed(traceback.extract_tb(exc.__traceback__)):
        if Path(frame.filename) == path:
            return frame.lineno
    return 1


def build_engine(params: dict, extra_dirs=(), disabled=()) -> BaseEngine:
    """An engine with every rule of the bundled and extra directories, less ``disabled``."""
    mixins = load_rule_sets(extra_dirs)
    known = {name for cls in mixins for name, m in vars(cls).items() if isinstance(m, Rule)}
    unknown = sorted(set(disabled) - known)
    if unknown:
        import difflib

        near = difflib.get_close_matches(unknown[0], sorted(known), n=1)
        hint = f" (did you mean '{near[0]}'?)" if near else ""
        raise InputError(f"cannot disable unknown rule '{unknown[0]}'{hint}", "disabled_rules")
    cls = type("ArchimedesEngine", (*mixins, BaseEngine), {"disabled": frozenset(disabled)})
    return cls(params)


def all_rules(extra_dirs=()) -> list[tuple[str, str, object]]:
    """``(module file, rule name, function)`` for every rule, for the rules page."""
    out = []
    for cls in load_rule_sets(extra_dirs):
        path = sys.modules[cls.__module__].__file__
        for name, member in vars(cls).items():
            if isinstance(member, Rule):
                out.append((Path(path).name, name, member))
    return out
