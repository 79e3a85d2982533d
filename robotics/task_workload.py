"""The ``warehouse_fleet`` workload: the whole task pipeline (`robotics.plan_tasks`) on warehouses.

Cases are seeded fleets (`TaskFleet`) of 50, 200 and 1,000 robots on the 500 x 500 random
warehouse and of 50 and 200 robots on the MovingAI warehouse map ``warehouse-10-20-10-2-1``
(1,000 robots and tasks would cover 35 % of its free cells: there even the exact pipeline's
repair fails, a `RepairError`; read from
``../shared/data/movingai/`` beside the checkout, or from ``$MOVINGAI_DATA``; where it is
absent its cases are left out, and `movingai_skipped` says why). Every robot starts and every task lies on its
own free cell (2n distinct cells per fleet). Train and test fleets come from different seeds.

Quality: the relative increase of the total path cost after repair over the exact
pipeline's (the error), degraded when the cost or the makespan grows; failed when a task is
not served, a `RepairError` (or any error) is raised, or conflicts remain. Constraint
(`TaskSafety`): over a seeded family of fleets, every plan under the config has zero conflicts
by `find_conflicts` and every task is served.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

import approxkit as ak
from robotics.errors import OptionError
from robotics.fleets.assign import CANDIDATES, ESTIMATE, GAP, VERIFY
from robotics.fleets.conflicts import find_conflicts
from robotics.fleets.tasks import TaskPlan, plan_tasks
from robotics.planning import maps
from robotics.planning.grid import Cell, GridMap

TRAIN_SEED, TEST_SEED, SAFETY_SEED = 111, 222, 333
WAREHOUSE = "warehouse-500"
MOVINGAI = "warehouse-10-20-10-2-1"
MOVINGAI_DIR = Path(os.environ.get("MOVINGAI_DATA")
                    or Path(__file__).resolve().parents[2] / "shared" / "data" / "movingai")
SITES = (GAP, ESTIMATE, VERIFY, CANDIDATES)
#: The config `approxkit profile robotics.workloads:warehouse500_fleet --max-error 0.01`
#: recommends (docs/benchmarks.md: the study, its train and test errors): the cost model's
#: cheap end, ``estimate=value:0`` (no searches: every pair at its bound from the map's
#: landmarks), solved approximately on each robot's 32 nearest goals by bound
#: (``candidates=value:32``: an auction, no column generation; with the 1,000-robot train
#: fleet the study separates it from 48 and 64, which earlier studies on 50 and 200 robots
#: alone could not: docs/benchmarks.md). The study on the mixed
#: workload (``warehouse_fleet``, with the MovingAI map's crowded fleets, where repair alone
#: puts an equally optimal assignment ~7 % off) picks ``estimate=value:8`` instead. The
#: reproduction and benchmarks/fleet_pipeline.py use this.
RECOMMENDED = ak.Config({ESTIMATE: "value:0", CANDIDATES: "value:32"})


@cache
def fleet_map(name: str) -> GridMap:
    """The map of a fleet: the seeded 500 x 500 warehouse or a MovingAI map by name."""
    if name == WAREHOUSE:
        return maps.random_warehouse(500, 500, seed=0)
    if name == MOVINGAI:
        return GridMap.load_movingai(MOVINGAI_DIR / "maps" / f"{name}.map")
    raise OptionError(f"fleet map {name!r} is unknown; allowed: {WAREHOUSE}, {MOVINGAI}")


def movingai_skipped() -> str | None:
    """Why the MovingAI cases are left out here (None when the map is there)."""
    path = MOVINGAI_DIR / "maps" / f"{MOVINGAI}.map"
    return None if path.is_file() else f"MovingAI map not found at {path}"


@dataclass(frozen=True)
class TaskFleet:
    """One case: ``robots`` robots and as many tasks on map ``map``, drawn with ``seed``."""

    map: str
    robots: int
    seed: int

    def tasks(self) -> tuple[list[Cell], list[Cell]]:
        """(starts, goals): 2n distinct free cells drawn with the seed."""
        free = np.argwhere(~fleet_map(self.map).blocked)
        if 2 * self.robots > len(free):
            raise OptionError(f"{self.robots} robots need {2 * self.robots} free cells; "
                              f"map {self.map} has {len(free)}")
        chosen = free[np.random.default_rng(self.seed).choice(len(free), 2 * self.robots,
                                                              replace=False)]
        cells = [(int(r), int(c)) for r, c in chosen]
        return cells[:self.robots], cells[self.robots:]

    def __str__(self) -> str:
        return f"{self.map}/{self.robots} robots/seed {self.seed}"


@dataclass(frozen=True)
class FleetOutcome:
    """What the quality judges of one run: total path cost, makespan, conflicts left, tasks
    served (a slim record: the full `TaskPlan` is large)."""

    cost: int
    makespan: int
    conflicts: int
    served: int


def run_fleet(case: TaskFleet) -> FleetOutcome:
    """The workload's computation: `plan_tasks` on the fleet, under the config in force."""
    starts, goals = case.tasks()
    plan = plan_tasks(fleet_map(case.map), starts, goals)
    return outcome(plan)


def outcome(plan: TaskPlan) -> FleetOutcome:
    """A plan's `FleetOutcome`; its conflicts are counted anew, not taken from the plan."""
    arrays = {n: np.array(p, dtype=np.int64) for n, p in plan.plan.paths.items()}
    return FleetOutcome(plan.cost, plan.makespan, len(find_conflicts(arrays)),
                        len(plan.assignment))


def fleet_quality(exact: FleetOutcome, approx: FleetOutcome, case: TaskFleet) -> ak.Quality:
    """Relative total-path-cost increase over exact; failed = conflicts or a task unserved."""
    increase = max(approx.cost - exact.cost, 0) / max(exact.cost, 1)
    return ak.Quality(increase,
                      degraded=approx.cost > exact.cost or approx.makespan > exact.makespan,
                      failed=approx.conflicts > 0 or approx.served < case.robots)


class TaskSafety:
    """Constraint: zero conflicts (by `find_conflicts`) and every task served, on every fleet
    of a seeded family, under the config."""

    name = "task_safety"

    def __init__(self, fleets: list[TaskFleet]) -> None:
        self.fleets = fleets

    def __call__(self, config: ak.Config) -> ak.Verdict:
        conflicts = unserved = 0
        for fleet in self.fleets:
            starts, goals = fleet.tasks()
            result = outcome(plan_tasks(fleet_map(fleet.map), starts, goals, config=config))
            conflicts += result.conflicts
            unserved += fleet.robots - result.served
        return ak.Verdict(conflicts == 0 and unserved == 0,
                          {"fleets": len(self.fleets), "conflicts": conflicts,
                           "unserved": unserved})


SIZES = (50, 200, 1000)  # robots per fleet, train and test
MOVINGAI_MAX_ROBOTS = 200  # 1,000 robots on its 5,699 free cells: exact repair fails


def fleets(sizes: tuple[int, ...], seed: int, per_size: int = 1,
           maps: tuple[str, ...] = (WAREHOUSE, MOVINGAI)) -> list[TaskFleet]:
    """Seeded fleets of each size on the warehouse and (where present, up to
    `MOVINGAI_MAX_ROBOTS`) on the MovingAI map; ``maps`` names which of the two."""
    names = [m for m in maps if m == WAREHOUSE or (m == MOVINGAI and not movingai_skipped())]
    return [TaskFleet(name, n, seed + 7 * k + n) for name in names for n in sizes
            for k in range(per_size) if name == WAREHOUSE or n <= MOVINGAI_MAX_ROBOTS]


def warehouse_fleet_workload(maps: tuple[str, ...] = (WAREHOUSE, MOVINGAI),
                             name: str = "warehouse_fleet") -> ak.Workload:
    """The workload: train and test on fleets of 50, 200 and 1,000 robots (issue 11's targets
    are stated for 200 and 1,000: a version is chosen on the sizes it is judged on), from
    different seeds, on ``maps``; the safety constraint checks fleets on both maps whatever
    ``maps`` is."""
    return ak.Workload(
        name=name,
        run=run_fleet,
        cases=fleets(SIZES, TEST_SEED, maps=maps),
        train=fleets(SIZES, TRAIN_SEED, maps=maps),
        quality=fleet_quality,
        constraints=(TaskSafety(fleets((50,), SAFETY_SEED, per_size=4)),),
        sites=SITES,
    )


def warehouse500_fleet_workload() -> ak.Workload:
    """`warehouse_fleet_workload` on the 500 x 500 warehouse alone: the map of issue 11's
    targets, whose fleets are not so crowded that repair's waits decide the error (on the
    MovingAI map's 200-robot fleets two equally optimal assignments end up to ~7 % apart after
    repair, so no version that breaks ties another way stays within a 1 % bound there)."""
    return warehouse_fleet_workload((WAREHOUSE,), "warehouse500_fleet")
