"""`approxkit hotspots`: counts, times and shares per site of an exact run, native sites too."""

from __future__ import annotations

import energy
from approxkit.explore.hotspots import hotspots
from approxkit.explore.plan import select_sites
from approxkit.explore.space import build_space
from approxkit.knobs import Knob
from tests.approxkit import search_fixture as sx
from tests.approxkit import workloads_fixture as fx


def test_loop_sites_are_counted_per_entry_and_sites_that_never_ran_are_last() -> None:
    report = hotspots(sx.short, meter=energy.NullMeter())
    short = report.site(sx.SHORT)
    assert short is not None and short.ran
    # cases 50 and 80: one inner entry per outer iteration, 4 iterations each
    assert (short.entries, short.iterations, dict(short.trips)) == (130, 520, {4: 130})
    assert short.share is not None and 0 < short.share <= 1
    assert short.skipped_by(Knob.parse("modulo:0.2")) == 0
    assert short.skipped_by(Knob.parse("modulo:0.5")) == 260
    assert short.skipped_by(Knob.parse("modulo:0.2:global")) == 104
    assert short.potential is not None and short.potential <= short.share
    never = report.site(sx.NEVER)
    assert never is not None and not never.ran and report.sites[-1] is never
    assert report.never_ran == [never]
    assert report.n_cases == 2 and report.seconds > 0 and report.seconds_instrumented > 0


def test_a_native_site_reports_through_active_and_record() -> None:
    report = hotspots(sx.native, meter=energy.NullMeter())
    native, loop = report.site(sx.NATIVE), report.site(sx.SLEEPY)
    assert native is not None and loop is not None
    assert (native.entries, native.iterations) == (6, 30)  # 3 entries a call; 10 + 20 steps
    assert native.seconds is not None and loop.seconds is not None
    assert native.share is not None and loop.share is not None
    assert native.share > loop.share > 0  # 4 ms of "kernel" against 1 ms of loop per call
    assert report.sites[0] is native


def test_energy_is_the_metered_sweep_split_by_time_share() -> None:
    report = hotspots(fx.counting, meter=fx.CountingMeter())
    assert report.joules == 3 * (1000 + 2000)  # work units of one exact sweep
    a = report.site(fx.SITE_A)
    assert a is not None and a.share is not None and a.joules is not None
    assert a.joules == a.share * report.joules
    data = report.to_dict()
    assert data["schema"] == "approxkit.hotspots" and data["overhead"] == report.overhead
    assert {s["site"] for s in data["sites"]} == {fx.SITE_A, fx.SITE_B, fx.SITE_SCALE}
    scale = report.site(fx.SITE_SCALE)  # a param site the workload does not vary: listed
    b = report.site(fx.SITE_B)
    assert scale is not None and not scale.in_workload and scale.entries == 2
    # a param's time is its function's, which contains both loops
    assert b is not None and b.share is not None and scale.share is not None
    assert scale.share >= a.share + b.share


def test_memo_precision_and_param_sites_are_timed_by_their_calls() -> None:
    report = hotspots(sx.slow_calls, meter=energy.NullMeter())
    memo, bits, param = (report.site(s) for s in (sx.SLOW_MEMO, sx.SLOW_BITS, sx.SLOW_PARAM))
    assert memo is not None and bits is not None and param is not None
    assert (memo.entries, bits.entries, param.entries) == (6, 4, 2)  # per sweep of 2 cases
    assert memo.seconds is not None and bits.seconds is not None and param.seconds is not None
    assert memo.seconds >= 2 * 3 * 0.002 and bits.seconds >= 2 * 2 * 0.001  # sleeps last at least
    assert param.seconds >= memo.seconds + bits.seconds + 2 * 0.001  # the function contains both
    assert param.share is not None and memo.share is not None and bits.share is not None
    assert param.share > memo.share > bits.share > 0
    assert memo.potential == memo.share  # a hit skips a whole call
    # below the share, the memo is left out; the param and precision sites stay (their values
    # can change work done elsewhere)
    space = build_space(sx.slow_calls)
    kept, left = select_sites(space, report, 0.999)
    assert set(kept.sites) == {sx.SLOW_BITS, sx.SLOW_PARAM} and [s for s, _ in left] == [sx.SLOW_MEMO]
