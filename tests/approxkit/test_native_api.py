"""The public API native sites and moved modules use: counts so far, rate fractions, namespaces.

The functions are decorated inside the tests (see tests/approxkit/test_approximable.py: so that
mutation testing exercises the decorator's mutants).
"""

from decimal import Decimal
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

import approxkit as ak

NATIVE = "tests.native.kernel:inner"
ak.declare(NATIVE, "loop")


def moved_total(xs):
    total = 0
    for x in xs:
        total += x
    return ak.endorse(total)


def moved_runtime_form(xs):
    return sum(ak.loop(xs, "items"))


def moved(fn, discover=True):
    """``fn`` decorated as if it had moved from the old module ``pkg.old_home``."""
    return ak.approximable(discover=discover, namespace="pkg.old_home")(fn)


def test_namespace_replaces_the_module_in_every_site_id():
    ids = [s.id for s in ak.sites(moved(moved_total))]
    assert ids == ["pkg.old_home.moved_total:endorse", "pkg.old_home.moved_total:for_x"]
    # listed under the module that defines them too, where a newcomer looks for them
    listed = [s.id for s in ak.sites(__name__) if s.function.endswith(".moved_total")]
    assert listed == ids


def test_declared_sites_are_listed_under_the_declaring_module_too():
    assert NATIVE in [s.id for s in ak.sites(__name__)]


def test_a_namespaced_site_is_configured_by_its_namespaced_id():
    xs = list(range(100))
    total = moved(moved_total)
    with ak.use({"pkg.old_home.moved_total:for_x": "modulo:0.5"}) as run:
        approx = total(xs)
    assert approx == sum(xs[0::2])
    assert run.stats["pkg.old_home.moved_total:for_x"].skipped == 50


def test_run_time_sites_of_a_namespaced_function_use_the_namespace():
    xs = list(range(10))
    runtime_form = moved(moved_runtime_form, discover=False)
    ak.declare("pkg.old_home.moved_runtime_form:items", "loop")
    with ak.use({"pkg.old_home.moved_runtime_form:items": "modulo:0.5"}) as run:
        assert runtime_form(xs) == sum(xs[0::2])
    assert run.stats["pkg.old_home.moved_runtime_form:items"].skipped == 5
    assert "pkg.old_home.moved_runtime_form:endorse" in [s.id for s in ak.sites(runtime_form)]


@pytest.mark.parametrize("bad", ["", "1pkg", "pkg..mod", "pkg mod", 3])
def test_a_bad_namespace_is_refused_naming_it(bad):
    with pytest.raises(ak.ApproxkitError, match="namespace"):
        ak.approximable(namespace=bad)


def test_counted_is_what_the_run_has_recorded_so_far():
    assert ak.counted(NATIVE) == ak.SiteStats()
    assert ak.current_run() is None
    with ak.use({NATIVE: "modulo:0.5"}) as run:
        assert ak.current_run() is run
        ak.record(NATIVE, executed=3, skipped=2)
        ak.record(NATIVE, executed=1, skipped=4, entries=2)
        so_far = ak.counted(NATIVE)
        assert (so_far.executed, so_far.skipped, so_far.entries) == (4, 6, 3)
        so_far.executed = 99  # a copy: changing it changes nothing
        assert ak.counted(NATIVE).executed == 4
        assert ak.counted(NATIVE) == run.stats[NATIVE]
    assert ak.current_run() is None and ak.counted(NATIVE) == ak.SiteStats()


def test_record_adds_only_what_it_is_given_and_counted_copies_every_count():
    falls_back = ak.approximable(sums_checked)
    with ak.use({NATIVE: "modulo:0.5"}):
        assert ak.active(NATIVE) == ak.Modulo(0.5) and ak.active("pkg.nowhere:x") == ak.Exact()
        ak.record(NATIVE, executed=2)
        assert ak.counted(NATIVE) == ak.SiteStats(executed=2, entries=1)
        ak.record(NATIVE, hits=3, entries=0)  # hits alone, misses alone, both
        ak.record(NATIVE, misses=1, entries=0)
        ak.record(NATIVE, hits=2, misses=5, entries=0)
        assert ak.counted(NATIVE) == ak.SiteStats(executed=2, hits=5, misses=6, entries=1)
        fallback = f"{__name__}.sums_checked:endorse"
        assert falls_back([1, 2, 3, 4]) == 10
        assert ak.counted(fallback).fallbacks == 0
    with ak.use({f"{__name__}.sums_checked:for_x": "modulo:0.5"}):
        assert falls_back([1, 2, 3, 4]) == 10
        assert ak.counted(fallback).fallbacks == 1


def sums_checked(xs):
    total = 0
    for x in xs:
        total += x
    return ak.endorse(total, check=lambda t: t == sum(xs))


def test_counted_includes_the_iterations_a_perforated_loop_ran_and_skipped():
    total = moved(moved_total)
    with ak.use({"pkg.old_home.moved_total:for_x": "modulo:0.75:global"}) as run:
        total(range(7))
        total(iter(range(5)))
        so_far = ak.counted("pkg.old_home.moved_total:for_x")
    assert so_far.executed + so_far.skipped == 12 and so_far.skipped == 9
    assert so_far == run.stats["pkg.old_home.moved_total:for_x"]


rates = st.decimals(min_value=0, max_value=Decimal("0.9999"), places=4)


@given(rates, st.sampled_from([ak.Modulo, ak.Truncate, ak.Random]))
def test_rate_knobs_share_the_exact_fraction_of_their_decimal(rate, cls):
    knob = cls(float(rate))
    assert isinstance(knob, ak.RateKnob)
    assert knob.fraction == Fraction(rate)
    assert knob.is_exact == (rate == 0)


def test_default_loop_levels_are_the_default_loop_rates():
    site = ak.declare("tests.native.kernel:defaults", "loop")
    assert site.levels == tuple(ak.Modulo(r) for r in ak.DEFAULT_LOOP_RATES)


def test_counted_adds_what_a_loop_ran_to_what_was_recorded_for_its_site():
    """A site perforated in Python and recorded by native code: every count is the sum."""
    site = "pkg.old_home.moved_total:for_x"
    total = moved(moved_total)
    config = ak.Config({site: "modulo:0.5"})
    with ak.use(config) as run:
        assert run.config == config and ak.current_run().config == config
        assert total(range(10)) == sum(range(0, 10, 2))
        ak.record(site, executed=1, skipped=2, hits=3, misses=4)
        assert ak.counted(site) == ak.SiteStats(executed=6, skipped=7, hits=3, misses=4, fallbacks=0,
                                                entries=2)
    assert run.stats[site] == ak.SiteStats(executed=6, skipped=7, hits=3, misses=4, fallbacks=0,
                                           entries=2)


def test_an_all_exact_run_passes_every_argument_through():
    """All-exact runs call the counting version (directly): keywords included."""
    total = moved(moved_total)
    with ak.use({"pkg.old_home.moved_total:for_x": "exact"}) as run:
        assert total(xs=[1, 2, 3]) == 6
    assert run.stats["pkg.old_home.moved_total:for_x"].executed == 3
