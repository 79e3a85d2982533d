"""Loop perforation at C speed: a loop knob turns an iterable into the iterations that run.

Skipping happens in C, so a skipped iteration costs no bytecode: Modulo over a list, tuple or
range takes the kept items by slicing (a cost per kept item only, see `_sliced`); everything
else goes through itertools (``compress`` over a precomputed keep pattern, ``islice``).
Statistics come from arithmetic on ``len()`` where the iterable is sized and is consumed
completely, and from C-level counters otherwise.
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


@lru_cache(maxsize=64)
def modulo_pattern(rate: float) -> bytes:
    """One period of Modulo's keep pattern: iteration i runs iff floor((i+1)r) == floor(i r).

    Every prefix of m iterations then skips exactly floor(m r), spread evenly, and iteration 0
    always runs. With r = p/q in lowest terms (q <= 10**6, see `rate_fraction`) the pattern
    repeats every q iterations.
    """
    p, q = _fraction(rate)
    i = np.arange(q, dtype=np.int64)
    return (((i + 1) * p) // q == (i * p) // q).astype(np.uint8).tobytes()


def skipped_of(m: int, rate: float) -> int:
    """floor(m * rate), exactly."""
    p, q = _fraction(rate)
    return (m * p) // q


#: Modulo over a list, tuple or range selects by slicing when a period keeps at most this many
#: iterations (one slice per kept offset, interleaved by extended-slice assignment); otherwise
#: by ``compress``, whose cost per skipped item matters less when most items run.
MAX_SLICES = 8

#: Per kept offset j of a period (of k): the slice of the result it fills and the slice of the
#: sequence that fills it, ``(slice(j, None, k), slice(offset_j, None, q))``.
Slices = tuple[tuple[slice, slice], ...]


@lru_cache(maxsize=256)
def _modulo_plan(rate: float) -> tuple[int, int, bytes, Slices | None]:
    """(p, q, keep pattern, its slices or None when a period keeps more than `MAX_SLICES`):
    what a Modulo loop needs, made once per rate."""
    p, q = _fraction(rate)
    pattern = modulo_pattern(rate)
    if q - p > MAX_SLICES:
        return p, q, pattern, None
    offsets = np.flatnonzero(np.frombuffer(pattern, dtype=np.uint8)).tolist()
    k = len(offsets)
    return p, q, pattern, tuple((slice(j, None, k), slice(o, None, q)) for j, o in enumerate(offsets))


def _sliced(seq: list[Any] | tuple[Any, ...] | range, kept_count: int, slices: Slices) -> Iterable[Any]:
    """The ``kept_count`` kept items of ``seq`` in C, at a cost per kept item only (a stepped
    range is not even materialised): one slice when a period keeps one iteration, else one
    slice per kept offset, interleaved by extended-slice assignment. The kept items are
    period-major, so offset j's slice (its last period included when that is partial) fills
    exactly the positions j, j + k, ... of the result."""
    if len(slices) == 1:
        return seq[slices[0][1]]
    kept: list[Any] = [None] * kept_count
    for into, source in slices:
        kept[into] = seq[source]
    return kept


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
    by C-level tallies (made on first need); a sized one by arithmetic on its length. Made
    once per site and run, so construction is kept cheap: what a knob needs is cached per rate.
    """

    __slots__ = ("knob", "entries", "_rate", "_executed", "_skipped", "_global_seen",
                 "_global", "_tallies", "_pattern", "_shared", "_fast", "_rng")

    def __init__(self, site_id: str, knob: Knob) -> None:
        self.knob = knob
        self._rate = knob.rate if isinstance(knob, RateKnob) else 0.0
        self.entries = self._executed = self._skipped = self._global_seen = 0
        self._global = False
        self._tallies: tuple[_Tally, _Tally] | None = None
        self._shared: Iterator[int] | None = None
        # the common case (modulo, loop scope, a sized iterable) has a fast path in `apply`
        self._fast: tuple[int, int, bytes, Slices | None] | None = None
        if isinstance(knob, Modulo):
            plan = _modulo_plan(knob.rate)
            self._pattern = plan[2]
            if knob.scope == "global" and knob.rate:
                # an exact global modulo (rate 0) is applied and counted like any exact knob
                self._global = True
                self._shared = itertools.cycle(self._pattern)
            elif knob.rate:
                self._fast = plan
        elif isinstance(knob, Random):
            self._rng = np.random.default_rng([knob.seed, zlib.crc32(site_id.encode())])
            self._shared = itertools.chain.from_iterable(self._random_chunks())

    # -- statistics ---------------------------------------------------------------------------
    def _tally(self) -> tuple[_Tally, _Tally]:
        """The (seen, kept) tallies of the loop entries counted as they run."""
        if self._tallies is None:
            self._tallies = (_Tally(), _Tally())
        return self._tallies

    @property
    def executed(self) -> int:
        if self._global:
            seen = self._global_seen + self._tally()[0].value
            return seen - skipped_of(seen, self._rate)
        return self._executed + (self._tallies[1].value if self._tallies else 0)

    @property
    def skipped(self) -> int:
        if self._global:
            seen = self._global_seen + self._tally()[0].value
            return skipped_of(seen, self._rate)
        if self._tallies is None:
            return self._skipped
        return self._skipped + self._tallies[0].value - self._tallies[1].value

    # -- application --------------------------------------------------------------------------
    def apply(self, iterable: Iterable[Any], permit: bool) -> Iterable[Any]:
        """The iterations of ``iterable`` that run under this site's knob."""
        fast = self._fast
        if fast is None or permit:
            return self._apply(iterable, permit, None if permit else getattr(iterable, "__len__", None))
        items: Any = iterable
        kind = type(items)
        if kind is list or kind is tuple or kind is range:
            m = len(items)
        else:
            size = getattr(items, "__len__", None)
            if size is None:
                return self._apply(iterable, permit, None)
            m = size()
        p, q, pattern, slices = fast
        skipped = (m * p) // q
        self.entries += 1
        self._executed += m - skipped
        self._skipped += skipped
        if kind is list:  # the first m items, then what the list gains while it runs
            head = (_sliced(items, m - skipped, slices) if slices is not None
                    else itertools.compress(itertools.islice(items, m), itertools.cycle(pattern)))
            return itertools.chain(head, self._grown(items, m))
        if slices is not None and (kind is tuple or kind is range):
            return _sliced(items, m - skipped, slices)
        return itertools.compress(items, itertools.cycle(pattern))

    def _grown(self, items: list[Any], m: int) -> Iterator[Any]:
        """What a list gained while its first ``m`` items ran sliced (a worklist appended to
        in the loop), perforated on from iteration m and counted as it runs."""
        if len(items) > m:
            assert self._fast is not None
            _, q, pattern, _ = self._fast
            seen, kept = self._tally()
            selectors = itertools.islice(itertools.cycle(pattern), m % q, None)
            yield from kept.wrap(itertools.compress(seen.wrap(itertools.islice(items, m, None)),
                                                    selectors))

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
            seen, kept = self._tally()
            return kept.wrap(seen.wrap(iterable))
        selectors: Iterator[int] | None
        if isinstance(knob, Modulo):
            selectors = self._shared if self._shared is not None else itertools.cycle(self._pattern)
            if size is not None:  # global: `apply` takes a sized loop-scope one
                self._global_seen += size()
                return itertools.compress(iterable, selectors)
            if self._global:
                return itertools.compress(self._tally()[0].wrap(iterable), selectors)
        elif isinstance(knob, Random) and size is not None:
            m = size()
            mask = (self._rng.random(m) >= knob.rate).tobytes()
            kept_count = mask.count(1)
            self._executed += kept_count
            self._skipped += m - kept_count
            assert self._shared is not None
            # the shared stream continues the selection if a list grows while it is iterated
            return itertools.compress(iterable, itertools.chain(mask, self._shared))
        else:
            selectors = self._shared  # Random over an unsized iterable
        assert selectors is not None
        seen, kept = self._tally()
        return kept.wrap(itertools.compress(seen.wrap(iterable), selectors))

    def _truncate(self, iterable: Iterable[Any], knob: Truncate, permit: bool) -> Iterable[Any]:
        items: Any = (
            iterable if hasattr(iterable, "__len__") and hasattr(iterable, "__getitem__") else list(iterable)
        )
        m = len(items)
        skipped = skipped_of(m, knob.rate)
        self._skipped += skipped
        kept = itertools.islice(items, m - skipped) if knob.keep == "start" else itertools.islice(items, skipped, None)
        if permit:  # counted as it runs; `skipped` is what the knob dropped, seen - kept is 0
            seen, counted = self._tally()
            return counted.wrap(seen.wrap(kept))
        self._executed += m - skipped
        return kept

    def _random_chunks(self) -> Iterator[bytes]:
        rate = self._rate
        while True:
            yield (self._rng.random(_RANDOM_CHUNK) >= rate).tobytes()
