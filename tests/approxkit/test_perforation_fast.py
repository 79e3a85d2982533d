"""Modulo's fast path (lists, tuples and ranges selected by slicing, other sized iterables by
compress and their length) against the general path
(the same knob over an unsized iterator, selected item by item and counted as it runs)."""

import gc
import math
import weakref
from collections import deque
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

import approxkit as ak
from approxkit import perforation
from approxkit.perforation import SLICE_ITEMS, LoopPerforation, modulo_pattern
from tests.approxkit.test_perforation import KNOBS

# a deque is sized but not sliced: selected by compress, counted by its length
SOURCES = {"list": list, "tuple": tuple, "range": lambda r: r, "deque": deque}
rates = st.one_of(st.floats(0, 1, exclude_max=True), st.integers(1, 999).map(lambda k: k / 1000),
                  st.sampled_from([0.5, 0.75, 0.88, 0.2, 1 / 3, 0.9, 0.83]))  # 0.83: 17 slices


def general(rate: float, lengths: list[int]) -> tuple[list[list[int]], int, int]:
    """The items each entry keeps and the executed/skipped counts, by the general path."""
    loop = LoopPerforation("t.f:x", ak.Modulo(rate))
    kept = [list(loop.apply(iter(range(m)), False)) for m in lengths]
    return kept, loop.executed, loop.skipped


@given(rates, st.lists(st.integers(0, 300), min_size=1, max_size=4),
       st.sampled_from(sorted(SOURCES)), st.integers(-5, 5), st.integers(1, 3))
def test_the_fast_path_keeps_and_counts_what_the_general_path_does(rate, lengths, source, start, step):
    loop = LoopPerforation("t.f:x", ak.Modulo(rate))
    kept = []
    for m in lengths:
        seq = SOURCES[source](range(start, start + m * step, step))
        kept.append([(x - start) // step for x in loop.apply(seq, False)])
    assert (kept, loop.executed, loop.skipped) == general(rate, lengths)
    assert loop.entries == len(lengths)


@ak.approximable
def worklist(first: int, limit: int) -> list[int]:
    items = list(range(first))
    seen = []
    for x in items:
        seen.append(x)
        if len(items) < limit:
            items += [x + 1000, x + 2000]
    return seen


def worklist_reference(rate: float, first: int, limit: int) -> tuple[list[int], int]:
    """What a worklist loop under Modulo(rate) sees, and how many items it went over."""
    r = Fraction(ak.Modulo(rate).fraction)
    items, seen, i = list(range(first)), [], 0
    while i < len(items):
        if math.floor((i + 1) * r) == math.floor(i * r):
            seen.append(items[i])
            if len(items) < limit:
                items += [items[i] + 1000, items[i] + 2000]
        i += 1
    return seen, len(items)


@pytest.mark.parametrize("rate", [0.5, 0.88, 0.33, 0.75])
def test_a_list_growing_while_it_is_perforated_is_followed_and_counted(rate):
    # 0.5 and 0.75 keep one offset per period (one slice), 0.88 three (interleaved slices),
    # 0.33 = 33/100 keeps 67, too many to slice 60 items (selected by compress)
    p, q = ak.Modulo(rate).fraction.as_integer_ratio()
    assert (SLICE_ITEMS * (q - p) > 60) == (rate == 0.33) and len(modulo_pattern(rate)) == q
    site = f"{__name__}.worklist:for_x"
    with ak.use({site: ak.Modulo(rate)}) as run:
        seen = worklist(60, 240)
    reference, total = worklist_reference(rate, 60, 240)
    assert seen == reference and max(seen) >= 1000
    assert (run.stats[site].executed, run.stats[site].skipped) == (len(seen), total - len(seen))


# -- a for statement (enter / more) against one iterable (apply) -----------------------------
@ak.approximable
def grown(lists: list[list[int]], gains: list[int], limit: int) -> list[int]:
    """Each list in turn, as a worklist: the i-th iteration that runs appends ``gains[i %
    len(gains)]`` items, while the list is shorter than ``limit``."""
    ran: list[int] = []
    for items in ak.loop(lists, "lists", permit=True):  # not perforated here: a site of its own
        for x in items:
            ran.append(x)
            if len(items) < limit:
                items.extend(range(len(items), len(items) + gains[len(ran) % len(gains)]))
    return ran


GROWN = f"{__name__}.grown:for_x"


def grown_by_apply(knob, lists, gains, limit):
    """`grown` with its inner loop taken from `LoopPerforation.apply` (one iterable)."""
    loop, ran = LoopPerforation(GROWN, knob), []
    for items in lists:
        for x in loop.apply(items, False):
            ran.append(x)
            if len(items) < limit:
                items.extend(range(len(items), len(items) + gains[len(ran) % len(gains)]))
    return ran, (loop.executed, loop.skipped, loop.entries)


@pytest.mark.parametrize("kind", sorted(KNOBS))
@given(data=st.data(), lengths=st.lists(st.integers(0, 60), min_size=1, max_size=3),
       gains=st.lists(st.integers(0, 3), min_size=1, max_size=4), limit=st.integers(0, 150))
def test_a_for_statement_runs_and_counts_what_one_iterable_of_the_same_knob_does(
        kind, data, lengths, gains, limit):
    """The compiled for statement (its iterations from `enter`, what a growing list gained from
    `more`) and `apply` select the same items, draw the same random numbers and count the same,
    over lists that grow or not; and the counts add up to the lists' final lengths."""
    knob = data.draw(KNOBS[kind], label="knob")
    lists = [list(range(n)) for n in lengths]
    with ak.use({GROWN: knob}) as run:
        ran = grown(lists, gains, limit)
    counted = run.stats[GROWN]
    reference, counts = grown_by_apply(knob, [list(range(n)) for n in lengths], gains, limit)
    assert ran == reference
    assert (counted.executed, counted.skipped, counted.entries) == counts
    assert counted.executed == len(ran) and counted.executed + counted.skipped == sum(map(len, lists))


@given(st.lists(st.tuples(st.integers(-30, 30), st.integers(-30, 30), st.sampled_from([1, 2, 3, -1, -2])),
                min_size=1, max_size=8),
       st.sampled_from([0.5, 0.75, 0.88, 0.2, 0.33, 1 / 3]), st.integers(4, 40))
def test_the_values_kept_of_a_range_are_cached_within_a_bound_and_stay_right(ranges, rate, bound):
    """A range's kept values are reused for an equal range under the same rate; the cache never
    holds more than `RANGE_CACHE_VALUES` values and what it gives is what the general path keeps."""
    saved = perforation.RANGE_CACHE_VALUES
    perforation.RANGE_CACHE_VALUES = bound
    perforation._KEPT_RANGES.clear()  # from empty, as at import
    perforation._cached_values[0] = 0
    try:
        for start, stop, step in ranges * 2:  # each range twice: the second from the cache
            loop = LoopPerforation("t.f:x", ak.Modulo(rate))
            r = range(start, stop, step)
            kept = list(loop.apply(r, False))
            assert kept == [r[i] for i in general(rate, [len(r)])[0][0]]
            cached = sum(len(values) for _, values in perforation._KEPT_RANGES.values())
            assert cached == perforation._cached_values[0] <= bound
    finally:
        perforation.RANGE_CACHE_VALUES = saved


# -- the list of kept items an entry refills (see LoopPerforation._spares) --------------------
def kept_reference(rate: float, items: list) -> list:
    pattern = modulo_pattern(rate)
    return [x for i, x in enumerate(items) if pattern[i % len(pattern)]]


@ak.approximable
def nested(lists: list[list[int]], depth: int) -> list[list[int]]:
    """What the loop over ``lists[depth]`` sees, level by level: each iteration's body first
    recurses into the next level (whose entry of the same loop site comes while this one's
    kept items are still being run)."""
    seen: list[int] = []
    inner: list[list[int]] = []
    for x in lists[depth]:
        if not inner and depth + 1 < len(lists):
            inner = nested(lists, depth + 1)
        seen.append(x)
    return [seen, *inner]


@pytest.mark.parametrize("rate", [0.88, 0.83, 0.6])  # 3, 17 and 2 slices interleaved
def test_an_entry_never_refills_the_kept_items_a_running_loop_still_holds(rate):
    p, q = ak.Modulo(rate).fraction.as_integer_ratio()
    m = SLICE_ITEMS * (q - p) * 2  # long enough to be sliced
    lists = [list(range(level * 10_000, level * 10_000 + m)) for level in range(4)]
    with ak.use({f"{__name__}.nested:for_x": ak.Modulo(rate)}):
        first = nested(lists, 0)
        again = nested(lists, 0)  # the spare lists now exist: the same again
    assert first == again == [kept_reference(rate, items) for items in lists]


def test_the_kept_items_apply_gave_stay_the_callers_and_are_let_go_when_the_run_ends():
    class Item:
        pass

    items = [Item() for _ in range(200)]
    probe = weakref.ref(items[0])
    with ak.use({f"{__name__}.nested:for_x": ak.Modulo(0.88)}) as run:
        loop = run.loops[f"{__name__}.nested:for_x"]
        held = loop.apply(items, False)  # not run yet
        other = list(loop.apply(items[::-1], False))  # the same length: refills a spare list
        assert list(held) == kept_reference(0.88, items)
        assert other == kept_reference(0.88, items[::-1])
        del held
        assert list(loop.apply(items, False)) == kept_reference(0.88, items)
    del items
    gc.collect()
    assert probe() is None  # the run's loop held its last kept items only while it was in force
