"""Loop perforation at C speed: a loop knob turns an iterable into the iterations that run.

Skipping happens inside itertools (``compress`` over a precomputed keep pattern, ``islice``),
so a skipped iteration costs no bytecode. Statistics come from arithmetic on ``len()`` where the
iterable is sized and is consumed completely, and from C-level counters otherwise.
"""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Callable, Iterable, Iterator
from functools import lru_cache
from operator import itemgetter
from typing import Any

import numpy as np

from approxkit.knobs import Exact, Knob, Modulo, Random, RateKnob, Truncate, rate_fraction

_FIRST = itemgetter(0)
_RANDOM_CHUNK = 1024


@lru_cache(maxsize=256)
def _fraction(rate: float) -> tuple[int, int]:
    frac = rate_fraction(rate)
    return frac.numerator, frac.denominator


@lru_cache(maxsize=256)
def modulo_pattern(rate: float) -> bytes:
    """One period of Modulo's keep pattern: iteration i runs iff floor((i+1)r) == floor(i r).

    Every prefix of m iterations then skips exactly floor(m r), spread evenly, and iteration 0
    always runs. With r = p/q in lowest terms the pattern repeats every q iterations.
    """
    p, q = _fraction(rate)
    return bytes(1 if ((i + 1) * p) // q == (i * p) // q else 0 for i in range(q))


def skipped_of(m: int, rate: float) -> int:
    """floor(m * rate), exactly."""
    p, q = _fraction(rate)
    return (m * p) // q


class _Tally:
    """A C-speed counter of the items that pass through `wrap`."""

    __slots__ = ("_counter", "_reads")

    def __init__(self) -> None:
        self._counter = itertools.count()
        self._reads = 0

    def wrap(self, iterable: Iterable[Any]) -> Iterator[Any]:
        # zip pulls the item first, so the counter advances only for items that exist.
        return map(_FIRST, zip(iterable, self._counter, strict=False))

    @property
    def value(self) -> int:
        value = next(self._counter) - self._reads
        self._reads += 1
        return value


class LoopPerforation:
    """One loop site's knob within one run: applies it to each loop entry and counts.

    ``executed`` counts iterations that ran, ``skipped`` the iterations the knob dropped.
    A loop that may leave early (``permit=True``) or an unsized iterable is counted exactly
    by C-level tallies; a sized one by arithmetic on its length.
    """

    def __init__(self, site_id: str, knob: Knob) -> None:
        self.knob = knob
        self._rate = knob.rate if isinstance(knob, RateKnob) else 0.0
        self.entries = 0
        self._executed = 0
        self._skipped = 0
        self._seen = _Tally()
        self._kept = _Tally()
        self._global_seen = 0
        self._shared: Iterator[int] | None = None
        # the common case (modulo, loop scope, a sized iterable) has a fast path in `apply`
        self._fast: tuple[int, int, bytes] | None = None
        if isinstance(knob, Modulo):
            self._pattern = modulo_pattern(knob.rate)
            if knob.scope == "global":
                self._shared = itertools.cycle(self._pattern)
            elif not knob.is_exact:
                self._fast = (*_fraction(knob.rate), self._pattern)
        if isinstance(knob, Random):
            self._rng = np.random.default_rng([knob.seed, zlib.crc32(site_id.encode())])
            self._shared = itertools.chain.from_iterable(self._random_chunks())

    # -- statistics ---------------------------------------------------------------------------
    @property
    def executed(self) -> int:
        if self._global:
            seen = self._global_seen + self._seen.value
            return seen - skipped_of(seen, self._rate)
        return self._executed + self._kept.value

    @property
    def skipped(self) -> int:
        if self._global:
            seen = self._global_seen + self._seen.value
            return skipped_of(seen, self._rate)
        return self._skipped + self._seen.value - self._kept.value

    @property
    def _global(self) -> bool:
        # an exact global modulo (rate 0) is applied and counted like any exact knob
        return isinstance(self.knob, Modulo) and self.knob.scope == "global" and not self.knob.is_exact

    # -- application --------------------------------------------------------------------------
    def apply(self, iterable: Iterable[Any], permit: bool = False) -> Iterable[Any]:
        """The iterations of ``iterable`` that run under this site's knob."""
        fast = self._fast
        size = getattr(iterable, "__len__", None)
        if fast is not None and not permit and size is not None:
            m: int = size()
            p, q, pattern = fast
            skipped = (m * p) // q
            self.entries += 1
            self._executed += m - skipped
            self._skipped += skipped
            return itertools.compress(iterable, itertools.cycle(pattern))
        return self._apply(iterable, permit, None if permit else size)

    def _apply(self, iterable: Iterable[Any], permit: bool,
               size: Callable[[], int] | None) -> Iterable[Any]:
        """`apply` off the fast path; ``size`` is the iterable's ``__len__`` when it is counted
        by its length (sized and not permitted to leave early)."""
        self.entries += 1
        knob = self.knob
        if isinstance(knob, Truncate):
            return self._truncate(iterable, knob, permit)
        if isinstance(knob, Exact) or knob.is_exact:
            if size is not None:
                self._executed += size()
                return iterable
            return self._kept.wrap(self._seen.wrap(iterable))
        selectors: Iterator[int] | None
        if isinstance(knob, Modulo):
            selectors = self._shared if self._shared is not None else itertools.cycle(self._pattern)
            if size is not None:
                m = size()
                if self._global:
                    self._global_seen += m
                else:
                    skipped = skipped_of(m, knob.rate)
                    self._executed += m - skipped
                    self._skipped += skipped
                return itertools.compress(iterable, selectors)
            if self._global:
                return itertools.compress(self._seen.wrap(iterable), selectors)
        elif isinstance(knob, Random) and size is not None:
            m = size()
            mask = (self._rng.random(m) >= knob.rate).tobytes()
            kept = mask.count(1)
            self._executed += kept
            self._skipped += m - kept
            assert self._shared is not None
            # the shared stream continues the selection if a list grows while it is iterated
            return itertools.compress(iterable, itertools.chain(mask, self._shared))
        else:
            selectors = self._shared  # Random over an unsized iterable
        assert selectors is not None
        return self._kept.wrap(itertools.compress(self._seen.wrap(iterable), selectors))

    def _truncate(self, iterable: Iterable[Any], knob: Truncate, permit: bool) -> Iterable[Any]:
        items: Any = (
            iterable if hasattr(iterable, "__len__") and hasattr(iterable, "__getitem__") else list(iterable)
        )
        m = len(items)
        skipped = skipped_of(m, knob.rate)
        self._skipped += skipped
        kept = itertools.islice(items, m - skipped) if knob.keep == "start" else itertools.islice(items, skipped, None)
        if permit:  # counted as it runs; `skipped` is what the knob dropped, seen - kept is 0
            return self._kept.wrap(self._seen.wrap(kept))
        self._executed += m - skipped
        return kept

    def _random_chunks(self) -> Iterator[bytes]:
        rate = self._rate
        while True:
            yield (self._rng.random(_RANDOM_CHUNK) >= rate).tobytes()
