"""The explorer end to end on synthetic workloads whose outcomes are known in closed form."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import pytest

from approxkit.config import Config
from approxkit.errors import ConfigError, TargetError
from approxkit.explore.errors import ExploreError
from approxkit.explore.space import build_space
from approxkit.explore.study import explore
from approxkit.explore.target import load_workload
from approxkit.workload import Workload
from tests.approxkit import workloads_fixture as fx

FAST: dict[str, Any] = {"repeats": 2, "min_window_s": 1e-4}


def rate(config: Config, site: str) -> float:
    knob = config.get(site)
    return 0.0 if knob is None else float(knob.rate)  # type: ignore[attr-defined]


def test_grid_measures_every_combination_exactly() -> None:
    study = explore(fx.counting, levels=fx.LEVELS, strategy="grid", meter=fx.CountingMeter(),
                    max_error=0.31, **FAST)
    assert len(study.versions) == 15  # (3 levels + exact)^2 - the exact baseline
    assert len({v.config for v in study.versions}) == 15
    for v in study.versions:
        ra, rb = rate(v.config, fx.SITE_A), rate(v.config, fx.SITE_B)
        assert v.energy_saving == pytest.approx((ra + 2 * rb) / 3, abs=1e-12)
        assert v.mean_error == pytest.approx((ra + rb) / 2, abs=1e-12)
        assert v.metrics.n_timed == 2 and v.metrics.repeats == 2
        assert v.pct_failed == 0 and v.fallbacks == 0
    best = study.recommended
    assert best is not None and best.config == Config({fx.SITE_B: "modulo:0.6"})
    assert "estimated: test counter" in study.meter.source


def test_greedy_climbs_each_site_then_combines_the_best() -> None:
    study = explore(fx.counting, levels=fx.LEVELS, strategy="greedy", meter=fx.CountingMeter(),
                    max_error=0.31, **FAST)
    explored = [v.config.to_dict() for v in study.versions]
    singles = [{s: lv} for s in (fx.SITE_A, fx.SITE_B) for lv in fx.LEVELS]
    # every single-site level fits the budget (error r/2 <= 0.3) and is measured first, in
    # order; then combinations, each once. b=0.6 saves most alone (0.4) and no combination
    # within the budget saves more (a=0.2 with b=0.4: 1/3)
    assert explored[:6] == singles
    assert all(len(c) == 2 for c in explored[6:]) and len({str(c) for c in explored}) == len(explored)
    assert study.recommended is not None
    assert study.recommended.config == Config({fx.SITE_B: "modulo:0.6"})


def test_greedy_sweeps_past_one_level_over_budget_and_combines_within_it() -> None:
    study = explore(fx.counting, levels=fx.LEVELS, strategy="greedy", meter=fx.CountingMeter(),
                    max_error=0.15, **FAST)
    explored = [v.config.to_dict() for v in study.versions]
    # a alone: 0.2 (error 0.1) fits, 0.4 (error 0.2) breaks it, 0.6 is measured anyway (one
    # level over budget does not end a sweep; tests/approxkit/test_greedy.py has the rest)
    assert explored[:3] == [{fx.SITE_A: lv} for lv in fx.LEVELS]
    best = study.recommended
    # combining a=0.2 and b=0.2 has error 0.2: over budget, so b=0.2 alone (saving 2/15) wins
    assert {fx.SITE_A: "modulo:0.2", fx.SITE_B: "modulo:0.2"} in explored
    assert best is not None and best.config == Config({fx.SITE_B: "modulo:0.2"})


def test_failures_fallbacks_and_rejections_are_data_not_crashes() -> None:
    study = explore(fx.fragile_workload, levels=["modulo:0.2", "modulo:0.6", "modulo:0.8"],
                    meter=fx.CountingMeter(), max_error=0.5, **FAST)
    by_rate = {rate(v.config, fx.SITE_STEPS): v for v in study.versions}
    ok, fallback, broken = by_rate[0.2], by_rate[0.6], by_rate[0.8]
    assert ok.pct_failed == 0 and ok.mean_error == pytest.approx(0.2) and not ok.rejected
    assert fallback.fallbacks == 3 and fallback.pct_failed == 100
    assert fallback.metrics.failure_examples == ("endorse fallback",)
    assert broken.pct_failed == 100 and broken.mean_error is None
    assert broken.metrics.failure_examples[0].startswith("RuntimeError: only")
    assert broken.metrics.n_timed == 0 and broken.speedup is None
    for v in (fallback, broken):
        assert v.rejected and not v.on_front and not v.recommended
        assert "> 0.5" in v.verdicts[0].evidence and v.verdicts[0].name == "at_most_half"
    assert study.recommended is ok


def test_quality_and_constraints_run_in_worker_processes() -> None:
    levels = ["modulo:0.2", "modulo:0.6"]
    serial = explore(fx.fragile_workload, levels=levels, meter=fx.CountingMeter(), **FAST)
    with ProcessPoolExecutor(max_workers=2) as pool:
        parallel = explore("tests.approxkit.workloads_fixture:fragile_workload", levels=levels,
                           meter=fx.CountingMeter(), executor=pool, **FAST)
    for s, p in zip(serial.versions, parallel.versions, strict=True):
        assert s.config == p.config
        assert (s.mean_error, s.pct_failed, s.fallbacks) == (p.mean_error, p.pct_failed, p.fallbacks)
        assert s.energy_saving == p.energy_saving
        assert f"pid {os.getpid()}" in s.verdicts[0].evidence
        assert f"pid {os.getpid()}" not in p.verdicts[0].evidence  # judged in a worker


def test_separate_train_cases_drive_the_search_and_test_cases_the_report() -> None:
    workload = Workload("split", run=fx.compute, cases=[3000], train=[1000, 2000],
                        quality=fx.relative_shortfall, sites=[fx.SITE_B])
    study = explore(workload, levels=["modulo:0.5"], meter=fx.CountingMeter(), **FAST)
    (v,) = study.versions
    assert v.train.n_cases == 2 and v.test is not None and v.test.n_cases == 1
    assert v.metrics is v.test
    assert study.settings["separate_train"] is True


def test_space_from_sites_and_levels_is_checked() -> None:
    space = build_space(fx.counting, sites=[fx.SITE_B], levels=["modulo:0.5", "exact", "modulo:0.5"])
    assert space.sites == (fx.SITE_B,) and [str(k) for k in space.dimensions[0].levels] == ["modulo:0.5"]
    assert build_space(fx.counting, levels=fx.LEVELS).grid_size == 15
    with pytest.raises(ConfigError, match="nope"):
        build_space(fx.counting, sites=["tests.approxkit.workloads_fixture.compute:nope"])
    with pytest.raises(ConfigError, match="bits:8"):
        build_space(fx.counting, sites=[fx.SITE_A], levels=["bits:8"])
    with pytest.raises(ExploreError, match="no site of workload 'counting' takes the levels bits:8"):
        build_space(fx.counting, levels=["bits:8"])
    mixed = Workload("mixed", run=fx.compute, cases=[10], quality=fx.relative_shortfall,
                     sites=[fx.SITE_A, fx.SITE_SCALE])
    assert build_space(mixed, levels=["modulo:0.5"]).sites == (fx.SITE_A,)  # the param site
    assert build_space(mixed, levels=["value:2"]).sites == (fx.SITE_SCALE,)  # takes no modulo
    with pytest.raises(ExploreError, match="no non-exact levels"):
        build_space(fx.counting, levels=["exact"])
    bare = Workload("bare", run=len, cases=[[1]], quality=fx.relative_shortfall)
    with pytest.raises(ExploreError, match="names no sites"):
        build_space(bare)


def test_bad_settings_and_targets_raise_typed_errors() -> None:
    with pytest.raises(ExploreError, match="objective 'speed'"):
        explore(fx.counting, levels=fx.LEVELS, objective="speed")
    with pytest.raises(ExploreError, match="unknown strategy 'annealing'"):
        explore(fx.counting, levels=fx.LEVELS, strategy="annealing")
    with pytest.raises(ExploreError, match="repeats 0"):
        explore(fx.counting, levels=fx.LEVELS, repeats=0)
    with pytest.raises(TargetError, match="cannot import module 'no_such_module'"):
        load_workload("no_such_module:w")
    with pytest.raises(TargetError, match="not an approxkit Workload"):
        load_workload("tests.approxkit.workloads_fixture:compute")
    with pytest.raises(TargetError, match="malformed"):
        load_workload("tests.approxkit.workloads_fixture")


def test_a_workload_whose_exact_run_fails_is_a_user_error() -> None:
    def broken(n: int) -> int:
        raise ValueError(f"bad case {n}")

    workload = Workload("broken", run=broken, cases=[1], quality=fx.relative_shortfall,
                        sites=[fx.SITE_A])
    with pytest.raises(ExploreError, match="case 0 fails under exact execution: ValueError: bad case 1"):
        explore(workload, levels=["modulo:0.5"], meter=fx.CountingMeter(), **FAST)
