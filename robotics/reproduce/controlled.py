"""Controlled approximation, the paper's future work: keep the savings, lose the collisions.

Two ways, both measured against exact independent planning of the same scenarios:

- *repair*: plan every robot approximately, find the conflicts, and replan only the robots in
  them with space-time A* (`plan_fleet(..., repair=True)`): conflict-free by construction;
- *fleet-aware levels*: per scenario class (scene and fleet size) pick, on training scenarios,
  the perforation rate that saves the most planning time with no induced collision and no
  planning failure, then check that policy on separate test scenarios; compared with the best
  single rate for every class (the best uniform level).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence

import approxkit as ak
import energy
from robotics.errors import NoPathError
from robotics.fleet import Scenario, plan_fleet
from robotics.reproduce.results import ControlledRow, FleetAware
from robotics.reproduce.table1 import PERFORATED
from robotics.safety import collision_upper_bound, verify

Advance = Callable[[], None]


def _config(variant: str, rate: float) -> ak.Config:
    return ak.Config({PERFORATED[variant]: ak.Modulo(rate)} if rate else {})


def planning_cost(scenarios: Sequence[Scenario], variant: str, rate: float, meter: energy.Meter,
                  *, repair: bool = False, min_window_s: float = 0.02,
                  repeats: int = 3) -> energy.Measurement:
    """Time and energy of planning every scenario (approximately at ``rate``, optionally
    repaired). Without repair a fleet whose approximate planner loses a path costs what it cost
    up to the failure (that fleet then has no plan)."""
    config = _config(variant, rate) if rate else None

    def plan_all() -> None:
        with ak.exact():
            for s in scenarios:
                try:
                    plan_fleet(s.grid, s.robots, config=config, variant=variant, repair=repair)
                except NoPathError:
                    continue

    return energy.measure(plan_all, meter=meter, min_window_s=min_window_s, repeats=repeats,
                          warmup=0)


def repair_row(scenarios: Sequence[Scenario], variant: str, rate: float, meter: energy.Meter,
               min_window_s: float, repeats: int) -> ControlledRow:
    config = _config(variant, rate)
    plans = [plan_fleet(s.grid, s.robots, config=config, variant=variant, repair=True)
             for s in scenarios]
    exact_plans = [plan_fleet(s.grid, s.robots, variant=variant) for s in scenarios]
    exact = planning_cost(scenarios, variant, 0, meter, min_window_s=min_window_s, repeats=repeats)
    approx = planning_cost(scenarios, variant, rate, meter, min_window_s=min_window_s, repeats=repeats)
    repaired = planning_cost(scenarios, variant, rate, meter, repair=True,
                             min_window_s=min_window_s, repeats=repeats)
    exact_cost = sum(p.cost for p in exact_plans)
    return ControlledRow(
        variant=variant, rate=rate, n_scenarios=len(scenarios),
        n_robots=sum(len(s.robots) for s in scenarios),
        conflicts_before=sum(len(p.conflicts_before or ()) for p in plans),
        scenarios_colliding_before=sum(1 for p in plans if p.conflicts_before),
        conflicts_after=sum(len(p.conflicts()) for p in plans),
        robots_repaired=sum(len(p.repaired) for p in plans),
        robots_lost=sum(len(p.lost) for p in plans),
        cost_change_pct=100.0 * (sum(p.cost for p in plans) - exact_cost) / max(exact_cost, 1),
        time_saving=1.0 - repaired.seconds / exact.seconds,
        energy_saving=(None if repaired.joules is None or not exact.joules
                       else 1.0 - repaired.joules / exact.joules),
        time_saving_unrepaired=1.0 - approx.seconds / exact.seconds,
    )


def scenario_class(scenario: Scenario) -> str:
    """Scene and fleet size, e.g. ``warehouse-4``: what a fleet controller knows before planning."""
    return f"{scenario.name.split('-')[0]}-{len(scenario.robots)}"


def by_class(scenarios: Sequence[Scenario]) -> dict[str, list[Scenario]]:
    groups: dict[str, list[Scenario]] = defaultdict(list)
    for s in scenarios:
        groups[scenario_class(s)].append(s)
    return dict(sorted(groups.items()))


def fleet_aware(train: Sequence[Scenario], test: Sequence[Scenario], variant: str,
                rates: Sequence[float], meter: energy.Meter, min_window_s: float, repeats: int,
                advance: Advance = lambda: None) -> FleetAware:
    """Choose a rate per scenario class on ``train``; evaluate it and the best uniform rate on ``test``."""
    train_classes, test_classes = by_class(train), by_class(test)
    safe: dict[tuple[str, float], bool] = {}
    seconds: dict[tuple[str, float], float] = {}
    for cls, group in train_classes.items():
        for rate in (0.0, *rates):
            seconds[cls, rate] = planning_cost(group, variant, rate, meter,
                                               min_window_s=min_window_s, repeats=repeats).seconds
            safe[cls, rate] = rate == 0 or verify(_config(variant, rate), group, variant=variant).accepted
            advance()
    levels = {cls: min((r for r in (0.0, *rates) if safe[cls, r]), key=lambda r: seconds[cls, r])
              for cls in train_classes}
    uniform_candidates = [r for r in (0.0, *rates) if all(safe[c, r] for c in train_classes)]
    uniform = min(uniform_candidates,
                  key=lambda r: sum(seconds[c, r] for c in train_classes))

    def test_run(rate_of: Callable[[str], float]) -> tuple[float, int, dict[str, dict[str, float]]]:
        exact_s = approx_s = 0.0
        colliding = 0
        detail: dict[str, dict[str, float]] = {}
        for cls, group in test_classes.items():
            rate = rate_of(cls)
            e = planning_cost(group, variant, 0, meter, min_window_s=min_window_s, repeats=repeats).seconds
            a = planning_cost(group, variant, rate, meter, min_window_s=min_window_s, repeats=repeats).seconds
            report = verify(_config(variant, rate), group, variant=variant)
            colliding += report.n_colliding
            exact_s, approx_s = exact_s + e, approx_s + a
            detail[cls] = {"rate": rate, "saving": 1.0 - a / e, "colliding": report.n_colliding,
                           "scenarios": len(group)}
            advance()
        return 1.0 - approx_s / exact_s, colliding, detail

    saving, colliding, detail = test_run(lambda cls: levels.get(cls, 0.0))
    uniform_saving, uniform_colliding, _ = test_run(lambda cls: uniform)
    return FleetAware(
        variant=variant, levels=levels, uniform_rate=uniform, saving=saving,
        uniform_saving=uniform_saving, test_scenarios=len(test), test_colliding=colliding,
        uniform_test_colliding=uniform_colliding,
        upper95=collision_upper_bound(colliding, len(test)), class_savings=detail,
    )
