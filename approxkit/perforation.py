"""Loop perforation at C speed: a loop knob turns an iterable into the iterations that run.

Skipping happens in C, so a skipped iteration costs no bytecode: Modulo over a list, tuple or
range takes the kept items by slicing (a cost per kept item only, see `_sliced`; a range's are
cached, see `_kept_of_range`); everything else goes through itertools (``compress`` over a
precomputed keep pattern, ``islice``). Statistics come from arithmetic on ``len()`` where the
iterable is sized and is consumed completely, and from C-level counters otherwise.

A perforated ``for`` statement of an approximable function is compiled (`approxkit.discovery`)
to take its iterations from `LoopPerforation.enter` and, when the iterable is a list that grew
while they ran (a worklist appended to in the loop), what it gained from `LoopPerforation.more`:

    source = ITERABLE
    kept, m, loop = enter(source, site_id)
    while True:
        for TARGET in kept:
            BODY
        if m < 0 or len(source) <= m:
            break
        kept, m = loop.more(source, m)

so neither the kept items nor the loop entry is wrapped in anything run per iteration.
`LoopPerforation.apply` gives the same iterations as one iterable (``ak.loop`` in an expression).
"""

from __future__ import annotations

import itertools
import sys
import zlib
from collections.abc import Iterable, Iterator
from functools import lru_cache
from operator import itemgetter
from typing import Any

import numpy as np

from approxkit.knobs import Knob, Modulo, Random, RateKnob, Truncate, rate_fraction

_FIRST = itemgetter(0)
_NO_SPARE: list[Any] = []
_refcount = sys.getrefcount
_RANDOM_CHUNK = 1024
_compress, _cycle, _islice = itertools.compress, itertools.cycle, itertools.islice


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


#: Modulo over a list, tuple or range of m items selects by slicing (one slice per kept offset
#: of a period, interleaved by extended-slice assignment) when a period keeps at most
#: `MAX_SLICES` iterations and m is at least `SLICE_ITEMS` times that many; otherwise by
#: ``compress``. Measured (CPython 3.11, this repository's machine): a slice costs about what
#: ``compress`` spends scanning 12-16 items, and then about 5 ns a kept item where ``compress``
#: spends about 7 ns on every item, kept or not; so at 0.83 (17 of every 100 kept) over 2,000
#: items slicing takes 2.6 µs and ``compress`` 14 µs, over 200 items 1.8 µs and 2.4 µs.
MAX_SLICES = 128
SLICE_ITEMS = 16

#: Per kept offset j of a period (of k): the slice of the result it fills and the slice of the
#: sequence that fills it, ``(slice(j, None, k), slice(offset_j, None, q))``.
Slices = tuple[tuple[slice, slice], ...]

#: What a Modulo loop needs, made once per rate: p, q, the keep pattern, its slices (None when
#: a period keeps more than `MAX_SLICES`), the one slice that is the selection when a period
#: keeps one iteration (a stride: ``slice(0, None, q)``; else None), and the fewest items
#: selected by slicing (see `SLICE_ITEMS`; never, without slices).
Plan = tuple[int, int, bytes, Slices | None, slice | None, int]


@lru_cache(maxsize=256)
def _modulo_plan(rate: float) -> Plan:
    p, q = _fraction(rate)
    pattern = modulo_pattern(rate)
    if q - p > MAX_SLICES:
        return p, q, pattern, None, None, sys.maxsize
    offsets = np.flatnonzero(np.frombuffer(pattern, dtype=np.uint8)).tolist()
    k = len(offsets)
    slices = tuple((slice(j, None, k), slice(o, None, q)) for j, o in enumerate(offsets))
    return p, q, pattern, slices, slices[0][1] if k == 1 else None, SLICE_ITEMS * k


def _sliced(seq: list[Any] | tuple[Any, ...] | range, kept_count: int, plan: Plan) -> Iterable[Any]:
    """The ``kept_count`` kept items of ``seq`` in C: one slice when a period keeps one
    iteration, else one slice per kept offset, interleaved by extended-slice assignment (the
    kept items are period-major, so offset j's slice, its last period included when that is
    partial, fills exactly the positions j, j + k, ... of the result); by ``compress`` where
    slicing would cost more (see `SLICE_ITEMS`)."""
    slices, stride = plan[3], plan[4]
    if stride is not None:
        return seq[stride]
    if slices is None or len(seq) < plan[5]:
        return _compress(seq, _cycle(plan[2]))
    kept: list[Any] = [None] * kept_count
    for into, source in slices:
        kept[into] = seq[source]
    return kept


#: A range cannot change, so the values Modulo keeps of it are kept for the next loop over an
#: equal range under the same rate: at most this many values in all (then the cache starts
#: afresh), of ranges whose kept values number at most a quarter of it.
RANGE_CACHE_VALUES = 1 << 18
_KEPT_RANGES: dict[range, tuple[Plan, tuple[Any, ...]]] = {}
_cached_values = [0]


def _kept_of_range(r: range, kept_count: int, plan: Plan) -> tuple[Any, ...]:
    """The values of ``r`` that a Modulo plan keeps, as a tuple (iterated faster than a stepped
    range: no int is made per item), cached (see `RANGE_CACHE_VALUES`)."""
    kept = tuple(_sliced(r, kept_count, plan))
    if kept_count <= RANGE_CACHE_VALUES // 4:
        replaced = _KEPT_RANGES.pop(r, None)  # an equal range under another rate
        if replaced is not None:
            _cached_values[0] -= len(replaced[1])
        if _cached_values[0] + kept_count > RANGE_CACHE_VALUES:
            _KEPT_RANGES.clear()
            _cached_values[0] = 0
        _KEPT_RANGES[r] = (plan, kept)
        _cached_values[0] += kept_count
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


class Unperforated:
    """The loop state of a site that the run does not configure: every iteration runs, uncounted."""

    __slots__ = ()

    def enter(self, iterable: Iterable[Any]) -> tuple[Iterable[Any], int, None]:
        return iterable, -1, None

    def apply(self, iterable: Iterable[Any], permit: bool) -> Iterable[Any]:
        return iterable


UNPERFORATED = Unperforated()


#: What `LoopPerforation.enter` gives: the iterations that run, the length of a list (whose
#: growth `LoopPerforation.more` then follows) or -1, and the perforation state itself.
Entry = tuple[Iterable[Any], int, "LoopPerforation"]


class LoopPerforation:
    """One loop site's knob within one run: applies it to each loop entry and counts.

    ``executed`` counts iterations that ran, ``skipped`` the iterations the knob dropped.
    A loop that may leave early (``permit=True``) or an unsized iterable is counted exactly
    by C-level tallies (made on first need); a sized one by arithmetic on its length, and a
    list by its length when its loop has run (a list that grew meanwhile is followed, see
    `more`). Made once per site and run, so construction is kept cheap: what a knob needs is
    cached per rate.

    Interleaving slices into a new list allocates it and frees it again on every entry (about
    a quarter of the selection's cost over a list of 2,000 at 0.88), so the list the last
    entry returned is kept (``_spares``) and refilled by the next entry of the same length,
    unless something still holds it (the loop of a recursive call or of another thread, a
    caller of `apply`); `release` lets it go when the run ends.
    """

    __slots__ = ("knob", "entries", "_rate", "_executed", "_skipped", "_global_seen",
                 "_global", "_tallies", "_pattern", "_shared", "_fast", "_rng", "_spares")

    def __init__(self, site_id: str, knob: Knob) -> None:
        self.knob = knob
        self.entries = self._executed = self._skipped = self._global_seen = 0
        self._tallies: tuple[_Tally, _Tally] | None = None
        self._shared: Iterator[int] | None = None
        self._global = False
        # the common case (modulo, loop scope) has a fast path in `enter`
        self._fast: Plan | None = None
        self._spares: list[list[Any]] = [_NO_SPARE]  # not empty: the first pop raises nothing
        if not isinstance(knob, RateKnob):
            self._rate = 0.0
            return
        rate = self._rate = knob.rate
        if isinstance(knob, Modulo):
            plan = _modulo_plan(rate)
            self._pattern = plan[2]
            if knob.scope == "loop":
                self._fast = plan if rate else None
            elif rate:  # an exact global modulo (rate 0) is applied and counted like any exact knob
                self._global = True
                self._shared = itertools.cycle(self._pattern)
        elif isinstance(knob, Random):
            self._rng = np.random.default_rng([knob.seed, zlib.crc32(site_id.encode())])
            self._shared = itertools.chain.from_iterable(self._random_chunks())

    def release(self) -> None:
        """Let go of the kept items held for reuse (the run is over)."""
        self._spares.clear()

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
    def enter(self, iterable: Iterable[Any]) -> Entry:
        """A loop entry (not permitted to leave early): the iterations of ``iterable`` that
        run, and its length when it is a list (-1 otherwise), whose loop is to call `more`
        if the list has grown by the time they ran."""
        fast = self._fast
        if fast is None:
            return self._enter(iterable)
        items: Any = iterable
        kind = type(items)
        if kind is list:
            m = len(items)
            p, q, pattern, slices, stride, sliced_from = fast
            skipped = (m * p) // q
            count = m - skipped
            self.entries += 1
            self._executed += count
            self._skipped += skipped
            if stride is not None:
                return items[stride], m, self
            if m < sliced_from:  # the first m items: what the list gains is for `more`
                return _compress(_islice(items, m), _cycle(pattern)), m, self
            # the list an earlier entry returned is refilled when nothing holds it any more
            # (see `_spares`): taken (an atomic pop, so no other thread takes it too), it is
            # referenced only by `kept` and getrefcount's argument
            spares = self._spares
            try:
                kept: list[Any] = spares.pop()
            except IndexError:
                kept = _NO_SPARE
            if len(kept) != count or _refcount(kept) != 2:
                kept = [None] * count
            for into, source in slices:  # type: ignore[union-attr]  # sliced_from: slices
                kept[into] = items[source]
            spares.append(kept)
            return kept, m, self
        if kind is not range and kind is not tuple:
            return self._enter(iterable)
        m = len(items)
        skipped = (m * fast[0]) // fast[1]
        self.entries += 1
        self._executed += m - skipped
        self._skipped += skipped
        if kind is tuple:
            return _sliced(items, m - skipped, fast), -1, self
        cached = _KEPT_RANGES.get(items)
        if cached is not None and cached[0] is fast:
            return cached[1], -1, self
        return _kept_of_range(items, m - skipped, fast), -1, self

    def more(self, items: list[Any], m: int) -> tuple[Iterable[Any], int]:
        """What the list ``items`` gained while its loop ran its first ``m`` items (given by
        `enter` or an earlier `more`): the iterations of it that run, and the list's length
        now; ``((), -1)`` when the loop has run them already (it ran over the list itself)."""
        n = len(items)
        fast = self._fast
        if fast is not None:  # loop-scope modulo: the pattern goes on from iteration m
            p, q, pattern = fast[:3]
            skipped = (n * p) // q - (m * p) // q
            self._executed += n - m - skipped
            self._skipped += skipped
            return _compress(_islice(items, m, n), _islice(_cycle(pattern), m % q, None)), n
        knob = self.knob
        if isinstance(knob, Random) and not knob.is_exact:
            mask = (self._rng.random(n - m) >= knob.rate).tobytes()
            kept_count = mask.count(1)
            self._executed += kept_count
            self._skipped += n - m - kept_count
            return _compress(_islice(items, m, n), mask), n
        if self._global:
            self._global_seen += n - m
        elif isinstance(knob, Truncate) and knob.keep == "start" and not knob.is_exact:
            self._skipped += n - m  # the loop stopped before them
        else:
            self._executed += n - m
        return (), -1

    def apply(self, iterable: Iterable[Any], permit: bool) -> Iterable[Any]:
        """The iterations of ``iterable`` that run under this site's knob, as one iterable
        (for ``ak.loop`` in an expression, and loops permitted to leave early)."""
        if permit:
            self.entries += 1
            knob = self.knob
            if isinstance(knob, Truncate) and not knob.is_exact:
                return self._truncate(iterable, knob, True)[0]
            return self._tallied(iterable)
        kept, m, _ = self.enter(iterable)
        if m < 0:
            return kept
        return itertools.chain(kept, self._rest(iterable, m))  # type: ignore[arg-type]

    def _rest(self, items: list[Any], m: int) -> Iterator[Any]:
        """What a list gains while `apply`'s iterations of it run, from `more`."""
        while 0 <= m < len(items):
            kept, m = self.more(items, m)
            yield from kept

    def _enter(self, iterable: Iterable[Any]) -> Entry:
        """`enter` off the fast path."""
        self.entries += 1
        knob = self.knob
        if isinstance(knob, Truncate) and not knob.is_exact:
            kept, m = self._truncate(iterable, knob, False)
            return kept, m, self
        size = getattr(iterable, "__len__", None)
        if size is None:
            return self._tallied(iterable), -1, self
        m = size()
        grows = m if isinstance(iterable, list) else -1
        if knob.is_exact:
            self._executed += m
            return iterable, grows, self
        if isinstance(knob, Modulo):
            if self._global:
                self._global_seen += m
                assert self._shared is not None
                return _compress(iterable, self._shared), grows, self
            # loop scope over a sized iterable that is not a list, tuple or range (a deque), or
            # a list subclass (its first m items; what it gains is for `more`)
            skipped = skipped_of(m, knob.rate)
            self._executed += m - skipped
            self._skipped += skipped
            head = _islice(iterable, m) if grows >= 0 else iterable
            return _compress(head, _cycle(self._pattern)), grows, self
        assert isinstance(knob, Random) and self._shared is not None
        mask = (self._rng.random(m) >= knob.rate).tobytes()
        kept_count = mask.count(1)
        self._executed += kept_count
        self._skipped += m - kept_count
        if grows >= 0:  # a list: its first m items; what it gains is for `more`
            return _compress(iterable, mask), grows, self
        # the shared stream continues the selection if the iterable grows while it is iterated
        return _compress(iterable, itertools.chain(mask, self._shared)), -1, self

    def _tallied(self, iterable: Iterable[Any]) -> Iterator[Any]:
        """The knob over an unsized iterable, or a loop that may leave early: selected item by
        item and counted as it runs."""
        if self.knob.is_exact:
            seen, kept = self._tally()
            return kept.wrap(seen.wrap(iterable))
        if self._global:
            assert self._shared is not None
            return _compress(self._tally()[0].wrap(iterable), self._shared)
        selectors = _cycle(self._pattern) if isinstance(self.knob, Modulo) else self._shared
        assert selectors is not None
        seen, kept = self._tally()
        return kept.wrap(_compress(seen.wrap(iterable), selectors))

    def _truncate(self, iterable: Iterable[Any], knob: Truncate, permit: bool) -> tuple[Iterable[Any], int]:
        """Truncate's iterations of ``iterable`` and the length of a list (-1 otherwise, or
        when ``permit``: the tallies count what runs)."""
        items: Any = (
            iterable if hasattr(iterable, "__len__") and hasattr(iterable, "__getitem__") else list(iterable)
        )
        m = len(items)
        skipped = skipped_of(m, knob.rate)
        self._skipped += skipped
        kept = itertools.islice(items, m - skipped) if knob.keep == "start" else itertools.islice(items, skipped, None)
        if permit:  # counted as it runs; `skipped` is what the knob dropped, seen - kept is 0
            seen, counted = self._tally()
            return counted.wrap(seen.wrap(kept)), -1
        self._executed += m - skipped
        return kept, (m if items is iterable and isinstance(items, list) else -1)

    def _random_chunks(self) -> Iterator[bytes]:
        rate = self._rate
        while True:
            yield (self._rng.random(_RANDOM_CHUNK) >= rate).tobytes()
