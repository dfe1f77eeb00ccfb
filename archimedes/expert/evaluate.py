"""Evaluating a candidate sequence against the rules, one step at a time (paper §IV):
the engine's driver. For each step the facts of the new state (:mod:`.state`) are
declared to the engine; the rules then fire and leave Operator, Infeasible and Reorder
facts. Evaluation goes on while the sequence stays feasible.

A sequence is a list of items: part names, and ``weld:<name>`` for each weld. The
orientation is the design-frame direction that points up in the world: ``+z``
(upright), ``-z`` (inverted), or another axis.
"""

from __future__ import annotations

import bisect
import copy
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError
from ..knowledge_base.facts import Infeasible, Operator, Orientation, Placed, Reorder, Welded
from ..model.assembly import Assembly
from ..relations.analysis import Relations
from ..resources import knowledge
from .engine import Firing, build_engine
from .state import ORIENTATIONS, StateFacts

PARAM_FILES = ("toppling", "welder", "tools", "durations", "planner")


def load_params(config: dict | None = None) -> dict:
    """The domain parameters of ``knowledge_base/``, with ``config`` overriding them."""
    params = {}
    for name in PARAM_FILES:
        params.update(copy.deepcopy(knowledge(name)))   # never touch the cached originals
    for section, values in (config or {}).items():
        if section in ("disabled_rules", "rules"):
            continue
        if not isinstance(values, dict):
            raise InputError(f"'{section}' must be a mapping of parameters", "config")
        params.setdefault(section, {}).update(values)
    return params


@dataclass
class StepResult:
    step: int
    item: str
    operator: dict | None
    infeasible: list[dict]
    reorders: list[dict]
    firings: list[Firing] = field(default_factory=list)
    # what the rules declared judging a feasible step: the step's layer, once it is taken
    concluded: tuple = field(default=(), compare=False, repr=False)
    # the rules retracted a fact of an earlier step judging it: its layer is not all of
    # what the step did (a search's plan with such a step is evaluated afresh)
    disturbs: bool = field(default=False, compare=False, repr=False)

    @property
    def feasible(self) -> bool:
        return not self.infeasible


@dataclass
class Evaluation:
    """The outcome of a candidate: its steps up to the first infeasible one."""

    sequence: list[str]
    orientation: str
    steps: list[StepResult]
    operators: list[dict]
    facts_declared: int = 0

    @property
    def feasible(self) -> bool:
        return len(self.steps) == len(self.sequence) and all(s.feasible for s in self.steps)

    @property
    def failure(self) -> StepResult | None:
        return next((s for s in self.steps if not s.feasible), None)

    def explain(self, facts: bool = False) -> list[str]:
        """The chain of rule firings, in plain words, step by step; with ``facts``, the
        matched facts as they were declared (``Name(key=value, ...)``)."""
        lines = []
        for s in self.steps:
            lines.append(f"step {s.step}: {s.item}")
            for f in s.firings:
                if f.effects:
                    lines.append(f"  {f.rule}: {f.summary}")
                    lines.append(f"    because {'; '.join(f.facts if facts else f.because)}")
            for inf in s.infeasible:
                lines.append(f"  INFEASIBLE ({inf['kind']}): {inf['reason']}")
            for r in s.reorders:
                lines.append(f"  suggests: {r['kind']} {r['target']}".rstrip())
        return lines


class Evaluator:
    """Runs the rules over candidate sequences of one assembly."""

    def __init__(self, assembly: Assembly, relations: Relations, modeler, params: dict | None = None,
                 rule_dirs=(), disabled=(), fixtures=(), approach_cone_deg: float = 0.0):
        self.asm, self.rel, self.modeler = assembly, relations, modeler
        self._engines: dict[tuple, _PrefixEngine] = {}
        self._spare: list = []          # built engines no search holds: reset and used again
        self.params = params or load_params()
        self.rule_dirs, self.disabled = tuple(rule_dirs), tuple(disabled)
        self.state = StateFacts(assembly, relations, modeler, self.params, fixtures, approach_cone_deg)

    @property
    def fixtures(self) -> tuple:
        return self.state.fixtures

    def with_fixtures(self, fixtures) -> "Evaluator":
        """The same evaluator with ``fixtures`` (from the planner) in the cell."""
        other = Evaluator.__new__(Evaluator)
        other.__dict__.update(self.__dict__)
        other.state = self.state.with_fixtures(fixtures)
        return other

    # --- evaluation -------------------------------------------------------------------
    def evaluate(self, sequence: list[str], orientation: str = "+z", stop_at_failure: bool = True,
                 turns: dict[int, str] | None = None) -> Evaluation:
        """Run the rules over ``sequence`` in ``orientation``; ``turns`` maps a step to the
        orientation the partial assembly is turned to before it."""
        turns = dict(turns or {})
        for o in (orientation, *turns.values()):
            self._check(sequence, o)
        orientation = turns.pop(0, orientation)      # a turn before the first step: placed that way
        up = np.array(ORIENTATIONS[orientation])
        engine = self._engine()
        static = list(self.state.static(orientation))
        for f in static:
            engine.declare(f)
        standing = next(f for f in static if isinstance(f, Orientation))
        placed: list[str] = []
        welded: set[str] = set()
        steps = []
        table, now = None, orientation
        for step, item in enumerate(sequence):
            if step in turns and placed:
                engine.retract(standing)
                standing = next(f for f in self.state.static(turns[step]) if isinstance(f, Orientation))
                engine.declare(standing)
                up = np.array(ORIENTATIONS[turns[step]])
                table = self.state.table(placed, up)
                now = turns[step]
            first = len(engine.firings)
            since = _next_id(engine)
            facts, table = self.state.step(step, item, placed, welded, up, now, table)
            engine.declare(*facts)
            engine.run()
            result = self._collect(engine, step, item, engine.firings[first:], since)
            # a step's own facts end with it, as in check_step; its conclusions stay
            for f in facts:
                engine.retract(f)
            steps.append(result)
            if not result.feasible:
                if stop_at_failure:
                    break
                continue
            placed.append(item)
            layer = [Placed(item=item, step=step, after=step - 1)]
            if item.startswith("weld:"):
                welded.add(item[5:])
                layer.insert(0, Welded(weld=item[5:]))
            engine.declare(*layer)
            engine.run()           # lets operators of consecutive steps group
        self._spare.append(engine)
        return _evaluation(engine, sequence, orientation, steps)

    def conclude(self, sequence: list[str], orientation: str, steps: list[StepResult]) -> Evaluation:
        """The evaluation of ``sequence`` from the search's own judgement of each of its
        steps in ``orientation`` (``steps``, in order, each :meth:`check_step`'s): the
        step engine takes each step's layer, as :meth:`evaluate` does, and the operators
        group. It says what :meth:`evaluate` would, without judging every step again
        (a sequence turned between steps is evaluated anew). A step whose rules
        retracted an earlier step's fact (``disturbs``) left more than its layer replays:
        then the sequence is evaluated anew too."""
        if any(s.disturbs for s in steps):
            self.retire()               # the evaluation takes a step-judging engine, reset
            return self.evaluate(sequence, orientation)
        prefixed = self._prefix_engine(orientation)
        engine = prefixed.set_prefix(sequence, [s.concluded for s in steps])
        return _evaluation(engine, sequence, orientation, [replace(s) for s in steps])

    def check_step(self, prefix: list[str], item: str, orientation: str = "+z",
                   concluded: list[tuple] | None = None) -> StepResult:
        """Judge adding ``item`` after ``prefix`` (taken as feasible), reusing one engine.

        The engine keeps the facts of the prefix it last judged, layer by layer, as
        :meth:`evaluate` leaves them: each item's conclusions from judging its step
        (``concluded``, one tuple an item, each a :class:`StepResult`'s; without them
        the prefix is taken as placed, with none), its Placed and Welded facts, and
        whatever the rules conclude from those. A search that extends its prefix by one item
        declares one layer, and backtracking retracts only the layers past the common
        prefix."""
        up = np.array(ORIENTATIONS[orientation])
        prefixed = self._prefix_engine(orientation)
        engine = prefixed.set_prefix(prefix, self._layers(prefix, concluded))
        welded = {x[5:] for x in self.state.weld_items.intersection(prefix)}
        # the support surface: the base of the first part, the one resting on the table
        table = self.state.table(prefix, up)
        step = len(prefix)
        facts, _ = self.state.step(step, item, list(prefix), welded, up, orientation, table)
        engine.declare(*facts)
        prefixed.run()
        result = self._collect(engine, step, item, list(engine.firings), since=prefixed.marks[-1])
        result.disturbs = prefixed.pending is not None
        if result.feasible:         # a step that can be taken: its layer
            result.concluded = _concluded(engine, prefixed.marks[-1], facts)
            prefixed.judged = (item, facts, result.concluded)
        return result

    def check_turn(self, prefix: list[str], orientation: str, concluded: list[tuple] | None = None) -> StepResult:
        """Judge turning the partial assembly ``prefix`` (taken as feasible) to
        ``orientation`` before its next step: the rules see each part's support, how far
        it reaches below the support surface and the free-standing columns again, on the
        base part's new underside. ``concluded`` as for :meth:`check_step`."""
        up = np.array(ORIENTATIONS[orientation])
        prefixed = self._prefix_engine(orientation)
        engine = prefixed.set_prefix(prefix, self._layers(prefix, concluded))
        step = len(prefix)
        engine.declare(*self.state.turn(step, list(prefix), up, orientation))
        prefixed.run()
        result = self._collect(engine, step, "turn", list(engine.firings), since=prefixed.marks[-1])
        result.disturbs = prefixed.pending is not None
        return result

    @staticmethod
    def _layers(prefix, concluded) -> list[tuple]:
        """Each prefix item's conclusions from judging its step: ``concluded``, or none
        (the prefix taken as placed)."""
        if concluded is None:
            return [()] * len(prefix)
        if len(concluded) != len(prefix):
            raise ValueError("one tuple of conclusions an item of the prefix")
        return list(concluded)

    def _prefix_engine(self, orientation: str) -> "_PrefixEngine":
        """The engine that judges steps in ``orientation`` under these fixtures (one per
        orientation the search has turned to, each keeping its last prefix)."""
        key = (orientation, tuple(f.name for f in self.fixtures))
        if key not in self._engines:
            self._engines[key] = _PrefixEngine(key, self._engine(), self.state.static(orientation))
        return self._engines[key]

    def _engine(self):
        """An engine with the rules and nothing declared: a spare one reset (experta's
        ``reset`` empties its facts, agenda and every node's memory, as CLIPS's does), or
        a new one (building the Rete network takes some 30 ms)."""
        engine = self._spare.pop() if self._spare else build_engine(self.params, self.rule_dirs, self.disabled)
        engine.firings = []
        engine.reset()
        return engine

    def retire(self) -> None:
        """Every step-judging engine goes back to the spares: a new search (another
        orientation or set of fixtures) starts from its static facts again."""
        for prefixed in self._engines.values():
            self._spare.append(prefixed.engine)
        self._engines.clear()

    def _check(self, sequence, orientation):
        if orientation not in ORIENTATIONS:
            raise InputError(f"unknown orientation '{orientation}' (use {', '.join(ORIENTATIONS)})", "orientation")
        items = set(self.asm.names) | {f"weld:{w}" for w in self.state.welds}
        for item in sequence:
            if item not in items:
                import difflib

                near = difflib.get_close_matches(item, sorted(items), n=1)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                raise InputError(f"unknown item '{item}' in the sequence{hint}", self.asm.name)
        if len(set(sequence)) != len(sequence):
            raise InputError("the sequence names an item twice", self.asm.name)

    def _collect(self, engine, step, item, firings, since: int = 0) -> StepResult:
        """The step's conclusions, among the facts declared from id ``since`` on."""
        infeasible, reorders, op = [], [], None
        for fid in reversed(engine.facts):          # ids ascend: newest first, down to since
            if fid < since:
                break
            f = engine.facts[fid]
            if isinstance(f, Infeasible) and f["step"] == step:
                infeasible.append(_plain(f))
            elif isinstance(f, Reorder) and f["step"] == step:
                reorders.append(_plain(f))
            elif isinstance(f, Operator) and f["first_step"] <= step <= f["last_step"] and op is None:
                op = _plain(f)                          # the newest
        infeasible.sort(key=lambda x: (x["kind"], x["part"]))
        reorders.sort(key=lambda x: (x["kind"], x["target"]))
        return StepResult(step, item, op, infeasible, reorders, list(firings))

class _PrefixEngine:
    """An engine holding the static facts and a prefix's facts, one layer an item.

    Backtracking retracts the layers past the prefix kept; going on down a path makes
    the step judged last a layer in place (its own facts go, its conclusions stay). A
    rule may retract (or modify) a fact of an earlier layer, as the operators' grouping
    does when the next identical part is placed: when the later layer goes, the facts it
    took from the last layer kept are declared again, as copies, at that layer's end,
    and the rules' activations on them are dropped, since every one of them fired when
    the fact was first declared (a layer's run empties the agenda). The engine then
    holds what declaring the kept prefix afresh would give, but for the ids of those
    copies. A fact taken from an earlier layer has that layer and the ones after it
    declared again; one taken from the static facts starts the engine again from them."""

    def __init__(self, key, engine, static_facts):
        self.key, self.engine = key, engine          # a reset engine (Evaluator._engine)
        self.static = tuple(static_facts)
        for f in self.static:
            engine.declare(f)
        self._start()

    def _start(self) -> None:
        """Run the rules on the static facts: no layer yet."""
        self.engine.run()
        self.items: list[str] = []       # the item of each layer
        self.layers: list[tuple] = []    # what judging each item's step concluded
        self.marks = [self._top()]       # marks[i]: the first fact id of layer i (marks[-1]: past the last)
        self.lost: list[list] = []       # per layer: (layer, id, fact) of each earlier layer's fact it retracted
        self.pending: list | None = None  # the same, for the step judged since the last set_prefix (None: none)
        self.judged: tuple | None = None  # (item, its facts, its conclusions) of a feasible step judged since

    def _top(self) -> int:
        return _next_id(self.engine)

    def run(self) -> None:
        """Run the rules on a step judged after the prefix (its facts go with the next
        :meth:`set_prefix`), noting the facts of earlier layers they retracted."""
        self.pending = self._watched_run() or None

    def _watched_run(self) -> list:
        """Run the rules; ``(layer, id, fact)`` of each fact they retracted that was
        declared before this run (layer -1: a static fact)."""
        engine, start = self.engine, self.marks[-1]
        engine.retracted = []
        try:
            engine.run()
        finally:
            gone, engine.retracted = engine.retracted, None
        return [(bisect.bisect_right(self.marks, fid) - 1, fid, fact) for fid, fact in gone
                if fid is not None and fid < start]

    def _restore(self, facts: list) -> None:
        """Declare copies of ``facts`` (retracted from the last layer kept, in the order
        of their ids: the copies are that layer's last facts) and drop the activations
        on them: each fired when the fact was first declared, before any later layer.
        (A copy the engine holds already, equal fact for fact, is not declared.)"""
        engine = self.engine
        copies = [engine.declare(f.copy()) for f in facts]      # each matched as declared
        ids = {c["__factid__"] for c in copies if c is not None}
        engine.agenda.activations = [a for a in engine.agenda.activations
                                     if not any(f.get("__factid__") in ids for f in a.facts)]

    def _retract_from(self, mark: int) -> None:
        newest = []
        for fid in reversed(self.engine.facts):          # ids ascend: newest first
            if fid < mark:
                break
            newest.append(fid)
        self.engine.retract_all(reversed(newest))      # matched with the next layer or step

    def set_prefix(self, prefix: list[str], concluded: list[tuple]):
        """Bring the engine to ``prefix``'s layers, with nothing else declared, and
        return it with its firings cleared. A layer is what judging the item's step
        concluded (``concluded``), then its Placed and Welded facts, and what the rules
        conclude from those, as :meth:`Evaluator.evaluate` leaves a step."""
        if self._takes_judged(prefix, concluded):
            return self._take_judged()
        self.judged = None
        keep = _common(prefix, self.items, concluded, self.layers)
        # what the runs that go (the step judged last, the layers past keep) took from
        # the last layer kept comes back to it; a fact taken from an earlier layer has
        # the layers after that one declared again (and comes back to it); one taken
        # from the static facts starts the engine again from them
        while True:
            taken = {fid: (owner, fact) for run in (self.pending or (), *self.lost[keep:])
                     for owner, fid, fact in run if owner < keep}
            earliest = min((owner for owner, _ in taken.values()), default=keep - 1)
            if earliest >= keep - 1:
                break
            keep = earliest + 1
        if any(owner < 0 for owner, _ in taken.values()):
            self.engine.reset()
            for f in self.static:
                self.engine.declare(f.copy())
            self._start()
            keep, taken = 0, {}
        self._retract_from(self.marks[keep])
        del self.items[keep:], self.layers[keep:], self.marks[keep + 1:], self.lost[keep:]
        self.pending = None
        engine = self.engine
        if taken:
            self._restore([fact for _, (_, fact) in sorted(taken.items())])
            self.marks[keep] = self._top()
        for step in range(keep, len(prefix)):
            self._add_layer(prefix[step], concluded[step], [f.copy() for f in concluded[step]])
        engine.firings = []
        return engine

    def _add_layer(self, item: str, layer: tuple, copies=()) -> None:
        """Declare ``item``'s layer after the last one: ``copies`` of what its step
        concluded (none when the conclusions are in the engine already), then its Placed
        and Welded facts, and run the rules on them."""
        step = len(self.items)
        facts = [*copies, Placed(item=item, step=step, after=step - 1)]
        if item.startswith("weld:"):
            facts.append(Welded(weld=item[5:]))
        self.engine.declare(*facts)
        self.lost.append(self._watched_run())
        self.items.append(item)
        self.layers.append(layer)
        self.marks.append(self._top())

    def _takes_judged(self, prefix: list[str], concluded: list[tuple]) -> bool:
        """Whether ``prefix`` is the prefix held with the step judged since as its next
        item, concluding what it concluded then (the search going on down its path),
        and that step's run took no fact of an earlier layer."""
        if self.judged is None or self.pending is not None or len(prefix) != len(self.items) + 1:
            return False
        item, _, layer = self.judged
        return (prefix[-1] == item and concluded[-1] is layer and prefix[:-1] == self.items
                and concluded[:-1] == self.layers)

    def _take_judged(self):
        """The judged step becomes the last layer, as :meth:`Evaluator.evaluate` takes a
        step: its own facts go, its conclusions stay where they are (declaring copies of
        them in their place gives the same facts, in the same order), and its Placed and
        Welded facts follow them."""
        item, facts, layer = self.judged
        self.judged = None
        engine = self.engine
        engine.retract_all([f["__factid__"] for f in facts if f.get("__factid__") in engine.facts])
        self._add_layer(item, layer)
        engine.firings = []
        return engine


def _common(items: list, mine: list, layers: list, my_layers: list) -> int:
    """How many layers two prefixes share from the start: the same items with the same
    conclusions. Compared a slice at a time (a list compares its elements by identity
    first, as the search's layers are), halving the span each time: a search's prefixes
    of 1000 items differ only near their ends."""
    lo, hi = 0, min(len(items), len(mine))
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if items[lo:mid] == mine[lo:mid] and layers[lo:mid] == my_layers[lo:mid]:
            lo = mid
        else:
            hi = mid - 1
    return lo


def _evaluation(engine, sequence, orientation: str, steps: list[StepResult]) -> Evaluation:
    """The evaluation of ``sequence`` whose ``steps`` left ``engine`` as it is: the
    Operator facts there, as the rules grouped them, give each step its operator."""
    ops = sorted((_plain(f) for f in engine.facts.values() if isinstance(f, Operator)), key=lambda o: o["first_step"])
    for s in steps:
        s.operator = next((o for o in ops if o["first_step"] <= s.step <= o["last_step"]), s.operator)
    declared = max(engine.facts.keys(), default=-1) + 1 if hasattr(engine.facts, "keys") else 0
    return Evaluation(list(sequence), orientation, steps, ops, declared)


def _concluded(engine, since: int, declared) -> tuple:
    """The facts in ``engine`` from id ``since`` on that are not the facts ``declared``
    for the step: what the rules concluded, for the step's layer (kept where they are
    when the search takes the step next; declared as copies when the layer is declared
    again, the engine having retracted these)."""
    mine = {id(f) for f in declared}
    out = []
    for fid in reversed(engine.facts):             # ids ascend: newest first, down to since
        if fid < since:
            break
        if id(engine.facts[fid]) not in mine:
            out.append(engine.facts[fid])
    return tuple(reversed(out))


def _next_id(engine) -> int:
    """The id the engine's next fact will take: every fact declared from now on has
    an id at least this (experta never reuses one)."""
    return engine.facts.last_index


def _plain(fact) -> dict:
    """A fact's fields as a dict, defaults filled in."""
    out = {k: f.default for k, f in getattr(type(fact), "__fields__", {}).items()
           if getattr(f, "default", None) is not None}
    out.update({k: v for k, v in fact.as_dict().items() if not str(k).startswith("__")})
    return out
