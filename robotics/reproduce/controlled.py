"""Controlled approximation, the paper's future work: keep the savings, lose the collisions.

Two ways, both measured against exact independent planning of the same scenarios:

- *repair*: plan every robot approximately, find the conflicts, and replan only the robots in
  them with space-time A* (`plan_fleet(..., repair=True)`): conflict-free by construction;
- *fleet-aware levels*: per scenario class (scene and fleet size) pick, on training scenarios,
  the level that saves the most planning time with no induced collision and no planning
  failure, then check that policy on separate test scenarios; compared with the best single
  level for every class (the best uniform level).

A level is one knob on one site (a perforation rate on the scan, a heuristic weight).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import approxkit as ak
import energy
from robotics.errors import NoPathError
from robotics.fleets.fleet import Scenario, plan_fleet
from robotics.fleets.safety import collision_upper_bound, verify
from robotics.reproduce.results import ControlledRow, FleetAware

Advance = Callable[[], None]
EXACT = ak.Config({})


@dataclass(frozen=True)
class Cost:
    """The best window of a planning measurement: seconds and joules (None: time only)."""

    seconds: float
    joules: float | None


def planning_cost(scenarios: Sequence[Scenario], variant: str, config: ak.Config,
                  meter: energy.Meter, *, repair: bool = False, min_window_s: float = 0.02,
                  repeats: int = 3) -> Cost:
    """Time and energy of planning every scenario under ``config`` (optionally repaired): the
    best of ``repeats`` windows, since a window plans a whole family and a single disturbance
    (another process, a collection) would otherwise decide the number. Without repair a fleet
    whose approximate planner loses a path costs what it cost up to the failure."""
    def plan_all() -> None:
        with ak.exact():
            for s in scenarios:
                try:
                    plan_fleet(s.grid, s.robots, config=config or None, variant=variant,
                               repair=repair)
                except NoPathError:
                    continue

    m = energy.measure(plan_all, meter=meter, min_window_s=min_window_s, repeats=repeats, warmup=0)
    return Cost(m.seconds_spread[0], None if m.joules_spread is None else m.joules_spread[0])


def repair_rows(scene: str, scenarios: Sequence[Scenario], variant: str,
                configs: Sequence[ak.Config], meter: energy.Meter, min_window_s: float,
                repeats: int, advance: Advance = lambda: None) -> list[ControlledRow]:
    """Repair at each level: conflicts before and after, robots replanned, what was saved.
    The exact baselines (independent, and repaired the same way) are measured once."""
    def cost(config: ak.Config, repair: bool) -> Cost:
        return planning_cost(scenarios, variant, config, meter, repair=repair,
                             min_window_s=min_window_s, repeats=repeats)

    exact_plans = [plan_fleet(s.grid, s.robots, variant=variant) for s in scenarios]
    exact_cost = sum(p.cost for p in exact_plans)
    exact, exact_repaired = cost(EXACT, False), cost(EXACT, True)
    rows = []
    for config in configs:
        plans = [plan_fleet(s.grid, s.robots, config=config, variant=variant, repair=True)
                 for s in scenarios]
        approx, repaired = cost(config, False), cost(config, True)
        rows.append(ControlledRow(
            variant=variant, scene=scene, level=str(config), n_scenarios=len(scenarios),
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
            time_saving_vs_exact_repaired=1.0 - repaired.seconds / exact_repaired.seconds,
            exact_conflicts=sum(len(p.conflicts()) for p in exact_plans),
        ))
        advance()
    return rows


def scenario_class(scenario: Scenario) -> str:
    """Scene and fleet size, e.g. ``room-4``: what a fleet controller knows before planning."""
    return f"{scenario.name.rsplit('-', 2)[0]}-{len(scenario.robots)}"


def by_class(scenarios: Sequence[Scenario]) -> dict[str, list[Scenario]]:
    groups: dict[str, list[Scenario]] = defaultdict(list)
    for s in scenarios:
        groups[scenario_class(s)].append(s)
    return dict(sorted(groups.items()))


def fleet_aware(train: Sequence[Scenario], test: Sequence[Scenario], variant: str,
                levels: Sequence[ak.Config], meter: energy.Meter, min_window_s: float,
                repeats: int, advance: Advance = lambda: None,
                executor: Executor | None = None) -> FleetAware:
    """Choose a level per scenario class on ``train``; evaluate it and the best uniform level
    on ``test``. The exact config is always a candidate, so a class may stay exact."""
    candidates = [EXACT, *levels]
    train_classes, test_classes = by_class(train), by_class(test)
    safe: dict[tuple[str, ak.Config], bool] = {}
    seconds: dict[tuple[str, ak.Config], float] = {}
    for cls, group in train_classes.items():
        for cfg in candidates:
            seconds[cls, cfg] = planning_cost(group, variant, cfg, meter,
                                              min_window_s=min_window_s, repeats=repeats).seconds
            safe[cls, cfg] = cfg is EXACT or verify(cfg, group, variant=variant,
                                                    executor=executor).accepted
            advance()
    chosen = {cls: min((c for c in candidates if safe[cls, c]), key=lambda c: seconds[cls, c])
              for cls in train_classes}
    uniform = min((c for c in candidates if all(safe[k, c] for k in train_classes)),
                  key=lambda c: sum(seconds[k, c] for k in train_classes))

    def on_test(level_of: Callable[[str], ak.Config]) -> tuple[float, int, dict[str, dict[str, Any]]]:
        exact_s = approx_s = 0.0
        colliding = 0
        detail: dict[str, dict[str, Any]] = {}
        for cls, group in test_classes.items():
            cfg = level_of(cls)
            e = planning_cost(group, variant, EXACT, meter, min_window_s=min_window_s,
                              repeats=repeats).seconds
            a = planning_cost(group, variant, cfg, meter, min_window_s=min_window_s,
                              repeats=repeats).seconds
            n_colliding = verify(cfg, group, variant=variant, executor=executor).n_colliding
            colliding += n_colliding
            exact_s, approx_s = exact_s + e, approx_s + a
            detail[cls] = {"level": str(cfg), "saving": 1.0 - a / e, "colliding": n_colliding,
                           "scenarios": len(group)}
            advance()
        return 1.0 - approx_s / exact_s, colliding, detail

    saving, colliding, detail = on_test(lambda cls: chosen.get(cls, EXACT))
    uniform_saving, uniform_colliding, _ = on_test(lambda cls: uniform)
    return FleetAware(
        variant=variant, levels={cls: str(cfg) for cls, cfg in chosen.items()},
        uniform_level=str(uniform), saving=saving, uniform_saving=uniform_saving,
        test_scenarios=len(test), test_colliding=colliding,
        uniform_test_colliding=uniform_colliding,
        upper95=collision_upper_bound(colliding, len(test)), class_savings=detail,
    )
