"""Planning and searching: sites that matter, levels that cannot pay, budgets, recommendations."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest

import energy
from approxkit.config import Config
from approxkit.explore.errors import ExploreError
from approxkit.explore.hotspots import hotspots
from approxkit.explore.plan import Budget, choose_strategy, flag_levels, plan_study, select_sites
from approxkit.explore.space import Space, build_space
from approxkit.explore.study import explore
from approxkit.workload import Workload
from tests.approxkit import search_fixture as sx
from tests.approxkit import workloads_fixture as fx

FAST: dict[str, Any] = {"repeats": 2, "min_window_s": 1e-4}


def test_greedy_climbs_past_a_level_that_gains_nothing() -> None:
    # modulo:0.2 over 4 iterations skips none of them (gain exactly 1 on the counting meter):
    # ACCEPT's climb stopped there; this one goes on to modulo:0.5, which halves the work
    study = explore(sx.short, sites=[sx.SHORT], levels=["modulo:0.2", "modulo:0.5"],
                    strategy="greedy", meter=fx.CountingMeter(), max_error=0.6, **FAST)
    labels = [str(v.config[sx.SHORT]) for v in study.versions]
    assert labels == ["modulo:0.2", "modulo:0.5"]
    assert study.recommended is not None and str(study.recommended.config[sx.SHORT]) == "modulo:0.5"
    assert study.recommended.energy_saving == pytest.approx(0.5)


def test_auto_notes_a_level_that_skips_nothing_and_a_site_that_never_ran() -> None:
    space = build_space(sx.short, [sx.SHORT, sx.NEVER], ["modulo:0.2", "modulo:0.5"])
    study = explore(sx.short, space=space, strategy="auto", meter=fx.CountingMeter(),
                    max_error=0.6, **FAST)
    notes = {str(v.config): v.notes for v in study.versions}
    short_02 = notes[str(Config({sx.SHORT: "modulo:0.2"}))]
    assert short_02 == ("for__k=modulo:0.2: skips nothing at trip count 4; try modulo:0.2:global",)
    assert notes[str(Config({sx.NEVER: "modulo:0.5"}))] == ("for_x=modulo:0.5: site never ran",)
    assert notes[str(Config({sx.SHORT: "modulo:0.5"}))] == ()
    best = study.recommended
    assert best is not None and best.config == Config({sx.SHORT: "modulo:0.5"})
    assert all(not v.recommended for v in study.versions if v.notes)


def test_the_global_scope_of_a_short_loop_is_not_noted() -> None:
    report = hotspots(sx.short, meter=energy.NullMeter())
    space = flag_levels(build_space(sx.short, [sx.SHORT], ["modulo:0.2", "modulo:0.2:global"]), report)
    assert dict(space.dimensions[0].notes) == {
        "modulo:0.2": "skips nothing at trip count 4; try modulo:0.2:global"}


def test_sites_below_the_share_or_never_run_are_left_out_and_said_why() -> None:
    report = hotspots(sx.short, meter=energy.NullMeter())
    space = build_space(sx.short, [sx.SHORT, sx.NEVER], ["modulo:0.5"])
    kept, left = select_sites(space, report, 0.02)
    assert kept.sites == (sx.SHORT,) and left == [(sx.NEVER, "never ran")]
    assert select_sites(space, report, 0.999, named=[sx.SHORT])[0].sites == (sx.SHORT,)
    with pytest.raises(ExploreError, match="no site takes at least 50 % .*never_called:for_x: never ran"):
        select_sites(Space(space.dimensions[1:]), report, 0.5)


def test_memo_slower_than_exact_is_noted_and_not_recommended() -> None:
    study = explore(sx.memo_heavy, meter="none", objective="time", **FAST)
    (version,) = study.versions
    assert version.speedup is not None and version.speedup < 1
    assert version.notes and "memo look-ups cost more than the calls they save" in version.notes[0]
    assert f"(alone: {1 / version.speedup:.2f}x exact's time)" in version.notes[0]  # the measure named
    assert study.recommended is None


def test_without_an_error_bound_nothing_is_recommended_and_the_workload_default_counts() -> None:
    unbounded = explore(fx.counting, levels=fx.LEVELS, meter=fx.CountingMeter(), **FAST)
    assert unbounded.goal.max_error is None and unbounded.recommended is None
    assert any(v.on_front for v in unbounded.versions)
    bounded = Workload("counting", run=fx.compute, cases=[1000, 2000], quality=fx.relative_shortfall,
                       sites=[fx.SITE_A, fx.SITE_B], max_error=0.31)
    study = explore(bounded, levels=fx.LEVELS, meter=fx.CountingMeter(), **FAST)
    assert study.goal.max_error == 0.31
    assert study.recommended is not None and study.recommended.config == Config({fx.SITE_B: "modulo:0.6"})


def test_a_budget_of_versions_stops_the_search_and_says_so() -> None:
    study = explore(fx.counting, levels=fx.LEVELS, strategy="grid", budget="4",
                    meter=fx.CountingMeter(), max_error=0.31, **FAST)
    assert len(study.versions) == 4
    assert study.stopped == "the search stopped at its budget of 4 versions"


@pytest.mark.parametrize(("text", "versions", "seconds"), [
    ("200", 200, None), ("90s", None, 90.0), ("15m", None, 900.0), ("2h", None, 7200.0),
    ("1.5m", None, 90.0),
])
def test_budget_text(text: str, versions: int | None, seconds: float | None) -> None:
    assert Budget.parse(text) == Budget(versions, seconds)


def test_a_budget_says_what_it_is_in_words() -> None:
    assert [str(Budget.parse(t)) for t in ("1", "200", "90s", "1.5m", "15m", "2h", "0.5s")] == [
        "1 version", "200 versions", "90 s", "90 s", "15 min", "2 h", "0.5 s"]


@pytest.mark.parametrize("text", ["", "abc", "0", "-3", "2.5", "0s", "10d", "5 versions"])
def test_bad_budgets_name_the_value_and_what_is_allowed(text: str) -> None:
    with pytest.raises(ExploreError, match="budget .* is not allowed; allowed"):
        Budget.parse(text)


def test_auto_picks_grid_when_it_fits_and_greedy_otherwise() -> None:
    space = build_space(fx.counting, None, fx.LEVELS)  # 15 grid versions
    grid, estimate, message = choose_strategy("auto", space, Budget(versions=15), 0.1)
    assert grid.name == "grid" and estimate.versions == 15 and message is None
    greedy, estimate, message = choose_strategy("auto", space, Budget(seconds=1.0), 0.1)
    assert greedy.name == "greedy" and estimate.versions == greedy.estimate(space) <= 15
    assert message is not None and "15 versions" in message and "above the budget of 1 s" in message
    chosen, _, message = choose_strategy("grid", space, Budget(versions=1), 0.1)
    assert chosen.name == "grid" and message is None  # asked for: not switched


def test_the_estimate_counts_no_more_versions_than_the_budget_lets_the_search_measure() -> None:
    space = build_space(fx.counting, None, fx.LEVELS)  # 15 grid versions
    plan = plan_study(fx.counting, space, meter=energy.NullMeter(), strategy="auto",
                      budget=Budget(versions=3), min_share=None)
    assert plan.strategy.name == "greedy" and plan.estimate.versions == 3
    assert Budget(versions=3).cap(15, 2.0) == 3 and Budget(versions=30).cap(15, 2.0) == 15
    assert Budget(seconds=9.0).cap(15, 2.0) == 5  # the 5th version starts at 8 s, before 9 s
    assert Budget(seconds=90.0).cap(15, 2.0) == 15


def test_plan_enforces_the_default_budget_only_for_auto() -> None:
    space = build_space(fx.counting, None, fx.LEVELS)
    meter = energy.NullMeter()
    auto = plan_study(fx.counting, space, meter=meter, strategy="auto", min_share=None)
    assert auto.budget == Budget(seconds=900.0) and auto.strategy.name == "grid"
    assert auto.estimate.versions == 15 and auto.estimate.seconds > 0
    asked = plan_study(fx.counting, space, meter=meter, strategy="grid", min_share=None)
    assert asked.budget is None


def test_the_estimate_covers_the_windows_a_study_actually_measures(tmp_path) -> None:
    """The plan counts every window a real study stores for a version, each at least
    ``min_window_s`` (one measured per case, as the study measures them), and calibrating each
    case and role: windows counted at exactly ``min_window_s`` underestimated real studies 2.3x.
    (Counts, not timings: how much longer a window runs depends on the machine's load.)"""
    import sqlite3

    from approxkit.explore.plan import CALIBRATION_WINDOWS, WINDOW_OVERSHOOT

    space = build_space(fx.counting, None, ("modulo:0.5",))
    settings: dict[str, Any] = {"repeats": 2, "min_window_s": 0.01}
    plan = plan_study(fx.counting, space, meter=energy.NullMeter(), strategy="grid",
                      min_share=None, **settings)
    store = tmp_path / "s.sqlite"
    explore(fx.counting, space=plan.space, strategy="grid", meter="none", objective="time",
            store=store, **settings)
    with sqlite3.connect(store) as db:
        per_evaluation = db.execute(
            "select count(*), count(distinct case_index || role) from measurements "
            "group by evaluation_id").fetchall()
    assert len(per_evaluation) == 3  # two sites at one level, alone and together
    for windows, calibrations in per_evaluation:
        assert (windows, calibrations) == (2 * 2 * 2, 2 * 2)  # repeats x cases x roles; cases x roles
        least = 0.01 * (windows + CALIBRATION_WINDOWS / WINDOW_OVERSHOOT * calibrations)
        assert plan.estimate.seconds_per_version >= least


class SharedCores:
    """A stand-in for the ``time`` module of `approxkit.explore.hotspots`: each run of the
    workload below advances its CPU clock by ``cpu`` and its wall clock by ``wall`` (a
    process that gets ``cpu / wall`` of a core while other processes share the machine)."""

    def __init__(self, cpu: float, wall: float) -> None:
        self.cpu, self.wall, self.now, self.spent = cpu, wall, 0.0, 0.0

    def perf_counter(self) -> float:
        return self.now

    def process_time(self) -> float:
        return self.spent

    def tick(self) -> None:
        self.now += self.wall
        self.spent += self.cpu


@pytest.mark.parametrize("wall", [0.002, 0.005, 0.001, 0.0005])
def test_the_estimate_counts_the_wall_time_a_loaded_machine_gives_each_cpu_second(monkeypatch, wall) -> None:
    """On a loaded machine (wall 2x or 5x the CPU time of each run) each run of a case counts 2x
    or 5x what it does on an idle one (wall = CPU); a workload that computes on two threads
    (CPU 2x wall) is not scaled down. Clocks injected: no timing asserted."""
    from approxkit.explore import hotspots as hotspots_module
    from approxkit.explore.plan import CALIBRATION_WINDOWS, WINDOW_OVERSHOOT, seconds_per_version
    from approxkit.render.cli_output import plan_lines

    clock = SharedCores(cpu=0.001, wall=wall)
    monkeypatch.setattr(hotspots_module, "time", clock)

    def run(n: int) -> int:
        clock.tick()
        return n

    workload = Workload("ticks", run=run, cases=[1, 2, 3], quality=lambda e, a, c: 0.0)
    report = hotspots(workload, meter=energy.NullMeter())
    assert report.case_cpu_seconds == pytest.approx((0.001,) * 3)
    assert report.case_seconds == pytest.approx((wall,) * 3)
    contention = max(1.0, wall / 0.001)
    assert report.contention == pytest.approx(contention)
    idle = dataclasses.replace(report, contention=1.0)
    # cases longer than a window (and 3 test cases): every run of them takes `contention` x longer
    assert seconds_per_version(report, 2, 0.0005, 3) == pytest.approx(
        contention * seconds_per_version(idle, 2, 0.0005, 3))
    # short cases: their windows are wall time, counted as measured (here: none, so 1.3x the
    # minimum); the judging and warm-up runs (3 per case) take `contention` x longer
    assert seconds_per_version(report, 5, 0.1) - seconds_per_version(idle, 5, 0.1) == pytest.approx(
        3 * 3 * 0.001 * (contention - 1))
    # windows measured twice as long as that count twice: 5 repeats x 2 roles, and calibrating 2 roles
    default = WINDOW_OVERSHOOT * 0.1
    longer = seconds_per_version(idle, 5, 0.1, windows=[2 * default] * 3)
    assert longer - seconds_per_version(idle, 5, 0.1) == pytest.approx(
        3 * default * (2 * 5 + 2 * CALIBRATION_WINDOWS / WINDOW_OVERSHOOT))
    plan = plan_study(workload, build_space(fx.counting, None, ("modulo:0.5",)),
                      meter=energy.NullMeter(), strategy="grid", min_share=None)
    expected = (f"at this machine's load: {contention:.1f}x wall time per CPU second"
                if contention > 1 else "longer if the machine gets busier")
    assert expected in plan_lines(plan, None)[-1]
