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


BAD_KNOBS = [
    (lambda: ak.Modulo("0.5"), "modulo rate '0.5' is not a number; allowed: 0 <= rate < 1"),
    (lambda: ak.Truncate(True), "truncate rate True is not a number"),
    (lambda: ak.Random(0.5, seed=-1), "random seed -1 is not allowed; allowed: an integer >= 0"),
    (lambda: ak.Random(0.5, seed=True), "random seed True is not allowed"),
    (lambda: ak.Random(0.5, seed=1.5), "random seed 1.5 is not allowed"),
    (lambda: ak.Memo(True), "True"),
    (lambda: ak.Memo("0.1"), "'0.1'"),
    (lambda: ak.Memo(-0.1), "-0.1"),
    (lambda: ak.Memo(float("inf")), "inf"),
    (lambda: ak.Bits(True), "True"),
    (lambda: ak.Bits(2.0), "2.0"),
    (lambda: ak.Bits(53), "53"),
    (lambda: ak.Value(True), "True"),
    (lambda: ak.Value("1.5"), "'1.5'"),
    (lambda: ak.Value(float("nan")), "nan"),
    (lambda: ak.Knob.parse(7), "knob 7 is not text; allowed forms: "),
    (lambda: ak.Knob.parse("modulo:0.5:global:x"), "unexpected 'x'"),
    (lambda: ak.Knob.parse("modulo:0.5:loop:a:b"), "unexpected 'a:b'"),
    (lambda: ak.Knob.parse("truncate:0.3:end:x"), "unexpected 'x'"),
    (lambda: ak.Knob.parse("random:0.2:seed=1:x"), "unexpected 'x'"),
    (lambda: ak.Knob.parse("random:0.2:sed=1"), "expected seed=N, got 'sed=1'"),
    (lambda: ak.Knob.parse("memo:0.1:x"), "unexpected 'x'"),
    (lambda: ak.Knob.parse("bits:3:x"), "unexpected 'x'"),
    (lambda: ak.Knob.parse("value:2:x"), "unexpected 'x'"),
]


@pytest.mark.parametrize(("make", "message"), BAD_KNOBS, ids=[m for _, m in BAD_KNOBS])
def test_every_bad_level_is_a_config_error_naming_it(make, message):
    with pytest.raises(ak.ConfigError) as caught:
        make()
    assert message in str(caught.value)


def test_the_edges_of_the_allowed_levels_are_allowed():
    assert ak.Memo(0).tolerance == 0.0 and ak.Memo(0.01).tolerance == 0.01
    assert ak.Bits(0).n == 0 and ak.Bits(52).n == 52
    assert ak.Modulo(0.5).rate == 0.5 and ak.Truncate(0).rate == 0.0


def test_text_forms_keep_ints_ints_and_print_large_numbers_exactly():
    from fractions import Fraction

    from approxkit.knobs import rate_fraction

    assert type(ak.Knob.parse("value:2").x) is int and ak.Knob.parse("value:2").x == 2
    assert type(ak.Knob.parse("value:2.0").x) is float
    assert type(ak.Knob.parse("value:1e3").x) is float and type(ak.Knob.parse("value:1E3").x) is float
    assert str(ak.Value(2.0)) == "value:2" and str(ak.Value(2.5)) == "value:2.5"
    assert str(ak.Value(1e16)) == "value:1e+16" and str(ak.Value(1e20)) == "value:1e+20"
    assert str(ak.Value(123456789012345)) == "value:123456789012345"
    assert str(ak.Random(0.2)) == "random:0.2" and str(ak.Random(0.2, 3)) == "random:0.2:seed=3"
    assert rate_fraction(0.33) == Fraction(33, 100) == ak.Modulo(0.33).fraction
