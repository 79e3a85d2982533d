"""Modulo's fast path (lists, tuples and ranges selected by slicing, other sized iterables by
compress and their length) against the general path
(the same knob over an unsized iterator, selected item by item and counted as it runs)."""

import math
from collections import deque
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

import approxkit as ak
from approxkit.perforation import MAX_SLICES, LoopPerforation, modulo_pattern

# a deque is sized but not sliced: selected by compress, counted by its length
SOURCES = {"list": list, "tuple": tuple, "range": lambda r: r, "deque": deque}
rates = st.one_of(st.floats(0, 1, exclude_max=True), st.integers(1, 999).map(lambda k: k / 1000),
                  st.sampled_from([0.5, 0.75, 0.88, 0.2, 1 / 3, 0.9]))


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
    # 0.33 = 33/100 keeps more than MAX_SLICES offsets (selected by compress)
    p, q = ak.Modulo(rate).fraction.as_integer_ratio()
    assert (q - p > MAX_SLICES) == (rate == 0.33) and len(modulo_pattern(rate)) == q
    site = f"{__name__}.worklist:for_x"
    with ak.use({site: ak.Modulo(rate)}) as run:
        seen = worklist(30, 120)
    reference, total = worklist_reference(rate, 30, 120)
    assert seen == reference and max(seen) >= 1000
    assert (run.stats[site].executed, run.stats[site].skipped) == (len(seen), total - len(seen))
