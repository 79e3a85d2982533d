"""Knobs: text forms round-trip, and every bad value is a ConfigError naming it."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

import approxkit as ak

rates = st.floats(min_value=0, max_value=1, exclude_max=True)
knobs = st.one_of(
    st.just(ak.Exact()),
    st.builds(ak.Modulo, rates, st.sampled_from(["loop", "global"])),
    st.builds(ak.Truncate, rates, st.sampled_from(["start", "end"])),
    st.builds(ak.Random, rates, st.integers(0, 2**31)),
    st.builds(ak.Memo, st.floats(0, 1e6)),
    st.builds(ak.Bits, st.integers(0, 52)),
    st.builds(ak.Value, st.floats(-1e9, 1e9) | st.integers(-10**6, 10**6)),
)


@given(knobs)
def test_text_form_round_trips(knob):
    assert ak.Knob.parse(str(knob)) == knob


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("exact", ak.Exact()),
        ("modulo:0.75", ak.Modulo(0.75)),
        ("modulo:0.75:global", ak.Modulo(0.75, "global")),
        ("truncate:0.3:end", ak.Truncate(0.3, "end")),
        ("random:0.2:seed=1", ak.Random(0.2, 1)),
        ("memo:0.01", ak.Memo(0.01)),
        ("bits:10", ak.Bits(10)),
        ("value:1.5", ak.Value(1.5)),
    ],
)
def test_contract_text_forms(text, expected):
    assert ak.Knob.parse(text) == expected
    assert str(expected) == text


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("modulo:1", "out of range"),
        ("modulo:-0.1", "out of range"),
        ("modulo:nan", "out of range"),
        ("modulo:0.5:sideways", "scope"),
        ("truncate:0.5:middle", "keep"),
        ("random:0.5:sed=3", "seed=N"),
        ("bits:53", "0 to 52"),
        ("memo:-1", ">= 0"),
        ("perforate:0.5", "unknown knob"),
        ("modulo", "allowed forms"),
        ("modulo:abc", "allowed forms"),
        ("value:inf", "finite"),
        ("exact:1", "unexpected"),
    ],
)
def test_bad_knobs_name_the_value_and_what_is_allowed(text, fragment):
    with pytest.raises(ak.ConfigError) as info:
        ak.Knob.parse(text)
    assert fragment in str(info.value)
    assert text.split(":")[0] in str(info.value)


@given(st.floats(allow_nan=False).filter(lambda r: not 0 <= r < 1))
def test_rates_outside_the_unit_interval_are_rejected(rate):
    for knob in (ak.Modulo, ak.Truncate, ak.Random):
        with pytest.raises(ak.ConfigError, match="0 <= rate < 1"):
            knob(rate)
