"""Wall time per pipeline stage, for batch records and the benchmark; and how often
Python's cycle collector runs while the stages do."""

from __future__ import annotations

import gc
import time
from contextlib import contextmanager

# objects allocated (less those freed) between two collections of the youngest
# generation; Python's default is 700 (2000 from 3.13)
YOUNG_THRESHOLD = 20_000


class StageClock:
    """Times named stages; :attr:`current` is the stage running (for error records).

    >>> clock = StageClock()
    >>> with clock("load"):
    ...     pass
    >>> list(clock.seconds)
    ['load']
    """

    def __init__(self, on_start=None, on_end=None):
        self.seconds: dict[str, float] = {}
        self.current: str | None = None
        self._on_start = on_start
        self._on_end = on_end

    @contextmanager
    def __call__(self, stage: str):
        self.current = stage
        if self._on_start is not None:
            self._on_start(stage)
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[stage] = self.seconds.get(stage, 0.0) + time.perf_counter() - start
            if self._on_end is not None:
                self._on_end(stage, self.seconds[stage])
        self.current = None      # left set when the stage raised: the record names it


@contextmanager
def _untimed(stage: str):
    yield


def stage_of(clock: StageClock | None):
    """``clock`` itself, or a context that times nothing."""
    return clock if clock is not None else _untimed


@contextmanager
def fewer_collections(young: int = YOUNG_THRESHOLD):
    """Run the pipeline with the cycle collector run less often (the entry points: a
    command, a benchmark case, a batch job's process).

    The planner's rule engines allocate and free millions of small objects (tokens,
    facts, contexts), few of them in reference cycles, while the modules, rule sets and
    knowledge read before the stages stay for the process. With Python's default
    threshold the collector ran about 1 200 times on the 1000-part stack, nine of them
    over the whole heap: 1.0 s of its 8.7 s. Here the objects that exist on entry are
    frozen (:func:`gc.freeze`: never examined again, as they are never garbage) and the
    youngest generation is collected every ``young`` allocations: about 0.3 s, at 3 %
    more peak memory. On exit the threshold is restored and the frozen objects unfrozen
    (unless some were frozen before), so a process that goes on (a test calling the
    command line) is as it was."""
    before, frozen = gc.get_threshold(), gc.get_freeze_count()
    gc.freeze()
    gc.set_threshold(max(young, before[0]), *before[1:])
    try:
        yield
    finally:
        gc.set_threshold(*before)
        if not frozen:
            gc.unfreeze()
