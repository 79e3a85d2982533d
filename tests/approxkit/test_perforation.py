"""Perforation semantics against direct references, for sized and unsized iterables."""

import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats

import approxkit as ak
from approxkit import perforation

rates = st.floats(min_value=0, max_value=0.9999).map(lambda r: round(r, 4))
any_rates = st.floats(min_value=0, max_value=1, exclude_max=True)


def read_as(rate: float) -> Fraction:
    """The documented reading of a rate: the nearest fraction with denominator <= 10**6, kept
    below 1 (docs/guide.md, "Knobs")."""
    frac = Fraction(rate).limit_denominator(10**6)
    return frac if frac < 1 else Fraction(10**6 - 1, 10**6)


@ak.approximable
def collect(xs):
    out = []
    for x in xs:
        out.append(x)
    return out


@ak.approximable
def collect_twice(xs, ys):
    out = []
    for x in ak.loop(xs, "first"):
        out.append(x)
    for y in ak.loop(ys, "second"):
        out.append(y)
    return out


SITE = f"{__name__}.collect:for_x"


def modulo_reference(m: int, rate: float) -> list[int]:
    """Iteration i runs iff floor((i+1) r) == floor(i r), with r the rate as read."""
    r = read_as(rate)
    return [i for i in range(m) if math.floor((i + 1) * r) == math.floor(i * r)]


def as_sized_or_not(draw_sized: bool, m: int):
    return list(range(m)) if draw_sized else iter(range(m))


SOURCES = {"list": lambda m: list(range(m)), "tuple": lambda m: tuple(range(m)), "range": range,
           "iterator": lambda m: iter(range(m))}


@given(st.integers(0, 400), any_rates | rates, st.sampled_from(sorted(SOURCES)))
def test_modulo_skips_exactly_floor_m_rate_and_keeps_the_first(m, rate, source):
    with ak.use({SITE: ak.Modulo(rate)}) as run:
        out = collect(SOURCES[source](m))
    assert out == modulo_reference(m, rate)
    assert len(out) == m - math.floor(m * read_as(rate))
    if m:
        assert out[0] == 0
    assert run.stats[SITE].executed == len(out)
    assert run.stats[SITE].skipped == m - len(out)


@pytest.mark.parametrize(("rate", "fraction"), [(1 / 3, Fraction(1, 3)), (0.1 + 0.2, Fraction(3, 10)),
                                               (2 / 7, Fraction(2, 7)), (0.29, Fraction(29, 100)),
                                               (1 - 1e-9, Fraction(999_999, 10**6)),
                                               (4e-7, Fraction(0)), (6e-7, Fraction(1, 10**6))])
def test_computed_float_rates_are_read_as_small_fractions_in_bounded_memory(rate, fraction):
    knob = ak.Modulo(rate)
    assert knob.fraction == fraction
    assert len(perforation.modulo_pattern(rate)) == fraction.denominator <= 10**6
    with ak.use({SITE: knob}) as run:
        out = collect(range(3000))
    assert len(out) == 3000 - 3000 * fraction.numerator // fraction.denominator
    assert run.stats[SITE].skipped == 3000 * fraction.numerator // fraction.denominator


@given(st.integers(0, 400), any_rates | rates, st.sampled_from(sorted(SOURCES)))
def test_the_jth_iteration_modulo_runs_is_floor_j_over_one_minus_the_rate(m, rate, source):
    """The order and spacing docs/guide.md states: the kept iterations are floor(j / (1 - r))."""
    r = read_as(rate)
    with ak.use({SITE: ak.Modulo(rate)}):
        out = collect(SOURCES[source](m))
    assert out == [math.floor(j / (1 - r)) for j in range(len(out))]


def test_modulo_075_runs_every_fourth_iteration():
    with ak.use({SITE: "modulo:0.75"}):
        assert collect(range(13)) == [0, 4, 8, 12]


@given(st.lists(st.integers(0, 30), min_size=1, max_size=12), rates, st.booleans())
def test_global_scope_counts_across_loop_entries(lengths, rate, sized):
    total = sum(lengths)
    with ak.use({SITE: ak.Modulo(rate, "global")}) as run:
        outs = [collect(as_sized_or_not(sized, n)) for n in lengths]
    keep = set(modulo_reference(total, rate))
    offset, expected = 0, []
    for n in lengths:
        expected.append([i - offset for i in range(offset, offset + n) if i in keep])
        offset += n
    assert outs == expected
    assert run.stats[SITE].skipped == math.floor(total * read_as(rate))


@given(st.integers(0, 300), rates, st.sampled_from(["start", "end"]), st.booleans())
def test_truncate_keeps_a_contiguous_block(m, rate, keep, sized):
    with ak.use({SITE: ak.Truncate(rate, keep)}) as run:
        out = collect(as_sized_or_not(sized, m))
    n = m - math.floor(m * read_as(rate))
    assert out == (list(range(n)) if keep == "start" else list(range(m - n, m)))
    assert run.stats[SITE].executed == n


@given(st.integers(0, 300), rates, st.integers(0, 1000), st.booleans())
def test_random_is_reproducible_by_seed_and_preserves_order(m, rate, seed, sized):
    with ak.use({SITE: ak.Random(rate, seed)}):
        first = collect(as_sized_or_not(sized, m))
    with ak.use({SITE: ak.Random(rate, seed)}):
        second = collect(as_sized_or_not(sized, m))
    assert first == second
    assert first == sorted(first)
    assert set(first) <= set(range(m))


@pytest.mark.parametrize("rate", [0.1, 0.5, 0.88])
@pytest.mark.parametrize("sized", [True, False])
def test_random_empirical_rate_matches(rate, sized):
    m = 20000
    with ak.use({SITE: ak.Random(rate, seed=7)}) as run:
        collect(as_sized_or_not(sized, m))
    skipped = run.stats[SITE].skipped
    # a two-sided binomial test at 1e-4: fails only if the skip probability is not `rate`
    assert stats.binomtest(skipped, m, rate).pvalue > 1e-4


def test_random_seeds_differ():
    with ak.use({SITE: ak.Random(0.5, 1)}):
        a = collect(range(200))
    with ak.use({SITE: ak.Random(0.5, 2)}):
        b = collect(range(200))
    assert a != b


def test_exact_and_unconfigured_sites_change_nothing():
    with ak.use({SITE: ak.Exact()}) as run:
        assert collect(range(50)) == list(range(50))
    assert run.stats[SITE].executed == 50
    with ak.use({f"{__name__}.collect_twice:first": "modulo:0.5"}):
        assert collect_twice([1, 2, 3, 4], [5, 6]) == [1, 3, 5, 6]


def test_iterable_growing_during_iteration_is_followed():
    # a worklist appended to while it is iterated: the pattern must go on past its first length
    site = f"{__name__}.worklist:for_x"
    with ak.use({site: ak.Modulo(0.5)}) as run:
        seen = worklist()
    items, reference = list(range(10)), []
    i = 0
    while i < len(items):
        if i % 2 == 0:  # modulo:0.5 runs iterations 0, 2, 4, ...
            reference.append(items[i])
            if len(items) < 60:
                items += [items[i] + 100, items[i] + 200]
        i += 1
    assert seen == reference
    assert max(seen) >= 100
    assert run.stats[site].executed == len(seen)
    assert run.stats[site].executed + run.stats[site].skipped == len(items)


@ak.approximable
def worklist():
    items = list(range(10))
    seen = []
    for x in items:
        seen.append(x)
        if len(items) < 60:
            items += [x + 100, x + 200]
    return seen


@ak.approximable
def collect_until(xs, stop):
    out = []
    for x in ak.loop(xs, "until", permit=True):
        if x == stop:
            break
        out.append(x)
    return out


UNTIL = f"{__name__}.collect_until:until"


@ak.approximable
def collect_below(xs, stop):
    out = []
    for x in ak.loop(xs, "below", permit=True):
        if x >= stop:
            break
        out.append(x)
    return out


BELOW = f"{__name__}.collect_below:below"


def expected_kept(knob, lengths: list[int]) -> list[list[int]] | None:
    """What each loop entry keeps under ``knob`` (None for Random: only its counts are known)."""
    if isinstance(knob, ak.Modulo) and knob.scope == "global":
        keep, offset, out = set(modulo_reference(sum(lengths), knob.rate)), 0, []
        for n in lengths:
            out.append([i - offset for i in range(offset, offset + n) if i in keep])
            offset += n
        return out
    if isinstance(knob, ak.Modulo):
        return [modulo_reference(n, knob.rate) for n in lengths]
    if isinstance(knob, ak.Truncate):
        kept = [n - math.floor(n * Fraction(repr(knob.rate))) for n in lengths]
        return [list(range(k)) if knob.keep == "start" else list(range(n - k, n))
                for n, k in zip(lengths, kept, strict=True)]
    if isinstance(knob, ak.Random):
        return None
    return [list(range(n)) for n in lengths]


#: each kind of loop knob, drawn with its parameters (one test per kind, so that every kind gets
#: its share of examples, also under the small `mutate` hypothesis profile)
KNOBS = {
    "exact": st.just(ak.Exact()),
    "modulo": rates.map(ak.Modulo),
    "global": rates.map(lambda r: ak.Modulo(r, "global")),
    "truncate": st.tuples(rates, st.sampled_from(["start", "end"])).map(lambda a: ak.Truncate(*a)),
    "random": st.tuples(rates, st.integers(0, 9)).map(lambda a: ak.Random(*a)),
}


@pytest.mark.parametrize("permitted", [False, True], ids=["plain", "permitted"])
@pytest.mark.parametrize("kind", sorted(KNOBS))
@given(data=st.data(), entries=st.lists(st.tuples(st.integers(0, 40), st.booleans()), min_size=1,
                                        max_size=6))
def test_every_entry_keeps_what_its_knob_says_and_the_counts_add_up(kind, permitted, data, entries):
    """Several entries of one loop in one run, sized and unsized, with and without permit:
    each entry's items, and executed/skipped/entries summed over all of them."""
    knob = data.draw(KNOBS[kind], label="knob")
    site, lengths = (UNTIL if permitted else SITE), [n for n, _ in entries]
    with ak.use({site: knob}) as run:
        outs = [collect_until(as_sized_or_not(sized, n), -1) if permitted
                else collect(as_sized_or_not(sized, n)) for n, sized in entries]
    expected = expected_kept(knob, lengths)
    if expected is not None:
        assert outs == expected
    assert all(out == sorted(out) and set(out) <= set(range(n)) for out, n in zip(outs, lengths, strict=True))
    counted = run.stats[site]
    assert counted.executed == sum(map(len, outs))
    assert counted.skipped == sum(lengths) - counted.executed
    assert counted.entries == len(entries)


@ak.approximable
def run_until(xs, stop):
    """The items a permitted loop ran (the one it broke out at included)."""
    ran = []
    for x in ak.loop(xs, "stops", permit=True):
        ran.append(x)
        if x == stop:
            break
    return ran


STOPS = f"{__name__}.run_until:stops"


@pytest.mark.parametrize("kind", sorted(KNOBS))
@given(data=st.data(), n=st.integers(1, 60), sized=st.booleans())
def test_a_permitted_loop_counts_the_iterations_that_ran_before_it_left(kind, data, n, sized):
    """Leaving early under every knob: executed is what ran up to the break; skipped is what the
    loop passed over before it (a truncated loop: what the knob cut off)."""
    knob = data.draw(KNOBS[kind], label="knob")
    with ak.use({STOPS: knob}):
        kept = run_until(as_sized_or_not(sized, n), -1)  # the whole loop: what the knob keeps
    stop = data.draw(st.sampled_from(kept) if kept else st.just(-1), label="stop")
    with ak.use({STOPS: knob}) as run:
        ran = run_until(as_sized_or_not(sized, n), stop)
    assert ran == (kept[:kept.index(stop) + 1] if stop in kept else kept)
    counted = run.stats[STOPS]
    assert (counted.executed, counted.entries) == (len(ran), 1)
    if isinstance(knob, ak.Truncate):
        assert counted.skipped == math.floor(n * read_as(knob.rate))
    else:
        assert counted.skipped == (stop + 1 if stop in kept else n) - len(ran)


@ak.approximable
def grow(n, limit):
    """A worklist of ``n`` items; each item that runs appends one more until there are ``limit``."""
    items = list(range(n))
    ran = []
    for x in items:
        ran.append(x)
        if len(items) < limit:
            items.append(len(items))
    return ran, len(items)


GROW = f"{__name__}.grow:for_x"


def grown_reference(n: int, limit: int, rate: float) -> tuple[list[int], int]:
    """`grow` under loop-scope modulo: the keep pattern over the list as it grows, item by item."""
    items, ran, i, r = n, [], 0, read_as(rate)
    while i < items:
        if math.floor((i + 1) * r) == math.floor(i * r):
            ran.append(i)
            if items < limit:
                items += 1
        i += 1
    return ran, items



@pytest.mark.parametrize("kind", sorted(KNOBS))
@given(data=st.data(), n=st.integers(1, 30), extra=st.integers(1, 40))
def test_a_list_that_grows_while_it_runs_is_perforated_on_and_counted(kind, data, n, extra):
    """A worklist: each item that runs appends one more. The knob goes on over the appended
    items (loop-scope modulo: as if they had been there from the start), and the counts add
    up to the final length."""
    knob = data.draw(KNOBS[kind] if kind != "modulo" else
                     (rates.filter(bool) | st.sampled_from([0.1, 0.4, 0.5, 2 / 3, 0.75])).map(ak.Modulo),
                     label="knob")  # rate 0 is exact: see "exact"
    with ak.use({GROW: knob}) as run:
        ran, final = grow(n, n + extra)
    if isinstance(knob, ak.Modulo) and knob.scope == "loop":
        assert (ran, final) == grown_reference(n, n + extra, knob.rate)
    assert ran == sorted(ran) and set(ran) <= set(range(final))
    assert (run.stats[GROW].executed, run.stats[GROW].skipped) == (len(ran), final - len(ran))


def test_a_growing_list_under_random_runs_what_it_gained():
    """The random selection goes on past the list's first length (seeded: the same every run)."""
    with ak.use({GROW: ak.Random(0.2, 3)}):
        ran, final = grow(10, 30)
    assert final == 30 and ran == sorted(ran) and max(ran) >= 10


def test_a_permitted_loop_that_leaves_early_counts_only_what_it_reached():
    with ak.use({UNTIL: "modulo:0.5"}) as run:
        assert collect_until(list(range(10)), 6) == [0, 2, 4]
        assert collect_until(iter(range(10)), 4) == [0, 2]
    counted = run.stats[UNTIL]  # the iterations that broke out ran: 0, 2, 4, 6 and 0, 2, 4
    assert (counted.executed, counted.skipped, counted.entries) == (4 + 3, 3 + 2, 2)


@pytest.mark.parametrize("knob", ["exact", "modulo:0.5", "modulo:0.9", "modulo:0.75:global",
                                  "random:0.5"])
def test_an_unsized_iterable_is_consumed_lazily(knob):
    # a long generator that records what is drawn from it: a knob that materialised it would
    # draw all 100,000 items before the loop body first runs
    drawn: list[int] = []
    source = (drawn.append(i) or i for i in range(100_000))
    with ak.use({BELOW: knob}) as run:
        kept = collect_below(source, 40)
    counted = run.stats[BELOW]
    assert kept and kept[-1] < 40 <= drawn[-1]
    # nothing drawn beyond the item that left the loop: every drawn item ran or was skipped
    assert (counted.executed, counted.skipped) == (len(kept) + 1, len(drawn) - len(kept) - 1)


@pytest.mark.parametrize("sized", [True, False])
def test_an_exact_global_modulo_counts_what_ran(sized):
    with ak.use({SITE: ak.Modulo(0.0, "global")}) as run:
        assert collect(as_sized_or_not(sized, 3)) == [0, 1, 2]
    assert (run.stats[SITE].executed, run.stats[SITE].skipped) == (3, 0)
