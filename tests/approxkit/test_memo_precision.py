"""Approximate memoization and precision scaling against direct references."""

import math
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import approxkit as ak

M = __name__
CALLS: list[tuple] = []


@ak.memoize(maxsize=3)
def slow_square(x, *, offset=0.0):
    CALLS.append((x, offset))
    return x * x + offset


MEMO = f"{M}.slow_square:memo"


def test_no_config_means_no_cache():
    CALLS.clear()
    assert slow_square(2.0) == slow_square(2.0) == 4.0
    assert len(CALLS) == 2


@given(st.lists(st.floats(-100, 100), max_size=30))
def test_tolerance_zero_hits_only_on_equal_inputs(xs):
    CALLS.clear()
    with ak.use({MEMO: ak.Memo(0)}) as run:
        out = [slow_square(x) for x in xs]
    assert out == [x * x for x in xs]  # exact: never a result for another input
    s = run.stats[MEMO]
    assert s.hits + s.misses == len(xs)
    assert s.misses >= len(set(xs)) and s.misses == len(CALLS)


@given(st.lists(st.floats(-10, 10), min_size=1, max_size=30), st.sampled_from([0.1, 0.5, 2.0]))
def test_quantised_hits_reuse_a_result_from_the_same_bucket(xs, tol):
    with ak.use({MEMO: ak.Memo(tol)}) as run:
        out = [slow_square(x) for x in xs]
    buckets = [round(x / tol) for x in xs]
    for x, y, b in zip(xs, out, buckets, strict=True):
        # the result came from some input in the same bucket: |source - x| <= tol
        source = math.sqrt(y)
        assert any(abs(abs(x2) - source) < 1e-9 for x2, b2 in zip(xs, buckets, strict=True) if b2 == b)
    assert run.stats[MEMO].misses <= len(set(buckets)) + 3 * len(xs)  # bounded by the LRU size


def test_cache_is_bounded_lru():
    CALLS.clear()
    with ak.use({MEMO: "memo:0"}) as run:
        for x in (1.0, 2.0, 3.0, 4.0, 1.0):  # 1.0 was evicted by 4.0 (maxsize 3)
            slow_square(x)
        slow_square(4.0)  # still cached
    assert run.stats[MEMO].misses == 5 and run.stats[MEMO].hits == 1


def test_keyword_arguments_are_part_of_the_key():
    with ak.use({MEMO: "memo:0"}):
        assert slow_square(2.0, offset=1.0) == 5.0
        assert slow_square(2.0, offset=2.0) == 6.0


def test_arrays_are_quantised():
    calls = []

    @ak.memoize(site=f"{M}:arrays")
    def total(a):
        calls.append(1)
        return float(a.sum())

    with ak.use({f"{M}:arrays": "memo:0.5"}) as run:
        total(np.array([1.0, 2.0]))
        total(np.array([1.1, 2.1]))
        total(np.array([3.0, 2.0]))
    assert run.stats[f"{M}:arrays"].hits == 1 and len(calls) == 2


def test_memo_knob_on_a_loop_is_rejected_with_the_allowed_knobs():
    @ak.approximable
    def f(xs):
        for x in xs:
            pass

    with pytest.raises(ak.ConfigError, match="loop sites take: exact, modulo, truncate, random"):
        with ak.use({f"{M}.test_memo_knob_on_a_loop_is_rejected_with_the_allowed_knobs.<locals>.f:for_x": "memo:0.1"}):
            pass


def mantissa_bits_used(x: float) -> int:
    """How many mantissa bits after the leading one a float actually needs."""
    if x == 0 or not math.isfinite(x):
        return 0
    m, _ = math.frexp(abs(x))
    bits = 0
    while m != int(m):
        m *= 2
        bits += 1
    return max(bits - 1, 0)


normal_floats = st.floats(allow_nan=False, allow_infinity=False).filter(
    lambda x: x == 0 or abs(x) >= sys.float_info.min)  # subnormals carry fewer bits by design


@given(normal_floats, st.integers(0, 52))
def test_scale_keeps_bits_and_rounds_to_nearest(x, bits):
    y = ak.scale(x, bits)
    assert isinstance(y, float)
    assert mantissa_bits_used(y) <= bits
    if x != 0 and math.isfinite(y):
        assert abs(y - x) <= abs(x) * 2.0 ** -(bits + 1) * (1 + 1e-12)


@given(hnp.arrays(np.float32, st.integers(0, 20), elements=st.floats(-1e6, 1e6, width=32).filter(
           lambda v: v == 0 or abs(v) >= np.finfo(np.float32).tiny)),
       st.integers(0, 23))
def test_scale_float32_arrays(a, bits):
    b = ak.scale(a, bits)
    assert b.dtype == np.float32 and b.shape == a.shape
    raw = b.view(np.uint32)
    low = (1 << (23 - bits)) - 1
    assert np.all((raw & low) == 0)
    assert np.all(np.abs(b - a) <= np.abs(a) * 2.0 ** -(bits + 1) * 1.0001)


def test_scale_keeps_specials_and_ints():
    assert math.isinf(ak.scale(math.inf, 3)) and math.isnan(ak.scale(math.nan, 3))
    assert ak.scale(7, 1) == 7
    with pytest.raises(ak.ConfigError, match="0 to 52"):
        ak.scale(1.0, 60)


@ak.precision(args=("x",))
def mixed(x, y):
    return x, y


def test_precision_scales_only_named_arguments_under_bits():
    site = f"{M}.mixed:precision"
    third = 1 / 3
    assert mixed(third, third) == (third, third)
    with ak.use({site: "bits:4"}):
        x, y = mixed(third, third)
    assert x == ak.scale(third, 4) != third and y == third
    with pytest.raises(ak.ConfigError, match="does not take"):
        ak.precision(args=("nope",))(lambda a: a)
