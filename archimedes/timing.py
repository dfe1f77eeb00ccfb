"""Wall time per pipeline stage, for batch records and the benchmark."""

from __future__ import annotations

import time
from contextlib import contextmanager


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
