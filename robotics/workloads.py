"""Workloads for the approxkit explorer: the paper's A* queries and its robot fleets.

- ``warehouse_astar``: random start/goal queries on the paper's warehouse, planned by the
  textbook A* (the paper's setting); sites: the open-list scan and the heuristic weight.
  ``warehouse_astar_tuned``: the same queries, tuned A*; sites: the neighbour loop and the weight.
  Quality is the paper's E_p for one query: the relative path-length increase
  ``(approx - exact) / exact``; degraded = a longer path; failed = no path (or a fallback).
- ``fleet`` (textbook A*) and ``fleet_tuned``: fleet scenarios on the warehouse (2 and 4 robots,
  tasks by the Hungarian method) and the room (the handshake missions), with
  `robotics.FleetSafety` over a larger seeded scenario family as the constraint.
- ``warehouse_fleet``: the whole task pipeline (`robotics.plan_tasks`: assignment, planning,
  repair) on fleets of 50 to 1,000 robots, with the assignment's cost model and solver as
  sites; see `robotics.task_workload`. ``warehouse500_fleet``: the same on the 500 x 500
  warehouse alone (the map of issue 11's targets).

Train and test cases are drawn from different seeds, so a version chosen on the train cases is
reported on cases it was not tuned on. Each workload is built on first use (``module:attribute``
lookups trigger it), so importing this module costs nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

import approxkit as ak
from robotics.errors import OptionError
from robotics.fleets.fleet import FleetPlan, Scenario, plan_fleet
from robotics.fleets.safety import FleetSafety
from robotics.fleets.scenarios import SCENES, family
from robotics.planning.astar import NEIGHBOURS, OPEN_SCAN, WEIGHT, Path, astar
from robotics.planning.grid import Cell, GridMap
from robotics.task_workload import warehouse500_fleet_workload, warehouse_fleet_workload

TRAIN_SEED, TEST_SEED, SAFETY_SEED = 101, 202, 303
SITES = {"textbook": (OPEN_SCAN, WEIGHT), "tuned": (NEIGHBOURS, WEIGHT)}


@dataclass(frozen=True)
class Query:
    """One A* query on a scene (see `robotics.fleets.scenarios.SCENES`), with the planner that answers it."""

    start: Cell
    goal: Cell
    variant: str = "textbook"
    scene: str = "warehouse"


def queries(n: int, seed: int, variant: str = "textbook", min_distance: int = 4,
            scene: str = "warehouse") -> list[Query]:
    """``n`` seeded random queries between free cells at least ``min_distance`` apart (L1)."""
    grid = scene_grid(scene)
    free = np.argwhere(~grid.blocked)
    rng = np.random.default_rng(seed)
    out: list[Query] = []
    while len(out) < n:
        a, b = rng.choice(len(free), size=2, replace=False)
        start, goal = (int(free[a][0]), int(free[a][1])), (int(free[b][0]), int(free[b][1]))
        if abs(start[0] - goal[0]) + abs(start[1] - goal[1]) >= min_distance:
            out.append(Query(start, goal, variant, scene))
    return out


def plan_query(query: Query) -> Path:
    """The workload's computation: one A* query."""
    return astar(scene_grid(query.scene), query.start, query.goal, variant=query.variant)


@cache
def scene_grid(scene: str) -> GridMap:
    """The map of a scene, built once per process."""
    if scene not in SCENES:
        raise OptionError(f"scene {scene!r} is unknown; allowed: {', '.join(SCENES)}")
    return SCENES[scene]()


def path_quality(exact: Path, approx: Path, query: Query) -> ak.Quality:
    """The relative path-length increase (the paper's E_p for one case); longer = degraded."""
    increase = max(approx.cost - exact.cost, 0.0) / exact.cost
    return ak.Quality(increase, degraded=approx.cost > exact.cost + 1e-9)


def astar_workload(variant: str, n_train: int = 40, n_test: int = 60,
                   scene: str = "warehouse") -> ak.Workload:
    """The A* query workload for one planner variant (``n_train=0``: search on the test cases)."""
    return ak.Workload(
        name=f"{scene}_astar[{variant}]",
        run=plan_query,
        cases=queries(n_test, TEST_SEED, variant, scene=scene),
        train=queries(n_train, TRAIN_SEED, variant, scene=scene) if n_train else None,
        quality=path_quality,
        sites=SITES[variant],
    )


@dataclass(frozen=True)
class FleetCase:
    """One fleet scenario and the planner its robots use."""

    scenario: Scenario
    variant: str = "textbook"


def plan_case(case: FleetCase) -> FleetPlan:
    """The fleet workload's computation: every robot planned on its own (like the paper)."""
    return plan_fleet(case.scenario.grid, case.scenario.robots, variant=case.variant)


def fleet_quality(exact: FleetPlan, approx: FleetPlan, case: FleetCase) -> ak.Quality:
    """Relative increase of the fleet's total path steps; degraded when any path is longer."""
    increase = max(approx.cost - exact.cost, 0) / max(exact.cost, 1)
    longer = any(approx.costs[name] > cost for name, cost in exact.costs.items())
    return ak.Quality(increase, degraded=longer)


def scenarios(n_warehouse: int, n_room: int, seed: int) -> list[Scenario]:
    """A seeded mix of warehouse fleets and room handshake missions, 2 and 4 robots each."""
    return [*family("warehouse", n_warehouse, seed=seed).scenarios,
            *family("room", n_room, seed=seed).scenarios]


def fleet_workload(variant: str, n_cases: tuple[int, int] = (30, 10),
                   n_safety: tuple[int, int] = (150, 50)) -> ak.Workload:
    """The fleet workload: per-scenario planning quality, and fleet safety as the constraint."""
    def cases(seed: int, counts: tuple[int, int]) -> list[FleetCase]:
        return [FleetCase(s, variant) for s in scenarios(*counts, seed=seed)]

    return ak.Workload(
        name=f"fleet[{variant}]",
        run=plan_case,
        cases=cases(TEST_SEED, n_cases),
        train=cases(TRAIN_SEED, n_cases),
        quality=fleet_quality,
        constraints=(FleetSafety(scenarios(*n_safety, seed=SAFETY_SEED), variant=variant),),
        sites=SITES[variant],
    )


_BUILDERS = {
    "warehouse_astar": lambda: astar_workload("textbook"),
    "warehouse_astar_tuned": lambda: astar_workload("tuned"),
    "fleet": lambda: fleet_workload("textbook"),
    "fleet_tuned": lambda: fleet_workload("tuned"),
    "warehouse_fleet": warehouse_fleet_workload,
    "warehouse500_fleet": warehouse500_fleet_workload,
}
_BUILT: dict[str, ak.Workload] = {}


def __getattr__(name: str) -> ak.Workload:
    """Build a workload on first access (PEP 562), then keep it."""
    if name not in _BUILDERS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    if name not in _BUILT:
        _BUILT[name] = _BUILDERS[name]()
    return _BUILT[name]


def __dir__() -> list[str]:
    return sorted([*globals(), *_BUILDERS])
