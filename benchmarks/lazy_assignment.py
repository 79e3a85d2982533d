"""The exact assignments side by side: the lazy method against the dense and the verified one.

On seeded test fleets of `robotics.workloads:warehouse_fleet` (500 x 500 random warehouse,
robots and tasks on 2n distinct free cells):

- ``dense``: `robotics.cost_matrix` (one whole-map search per task, the fastest exact ones,
  in one compiled call) and `robotics.fleets.assign.solve` (scipy's Hungarian method on the
  full matrix);
- ``lazy``: `robotics.assign` (`robotics.fleets.assign.assign_tasks`): small searches around
  every robot and task, lower bounds elsewhere, a sparse Hungarian method whose LP duals
  prove the optimum, exact costs only for the pairs the duals cannot rule out;
- ``verified``: `assign_tasks` under ``estimate=value:0`` with ``verify`` rounds until none is
  left (`VERIFIED`): the optimum of the pairs' lower bounds, then exact A* costs for the chosen
  pairs still at a bound and a re-solve, until every chosen pair is exact, which proves the
  optimum (the other pairs' costs are lower bounds).

All reach the same optimal total cost (checked); they may pick different ones of equally
cheap assignments, and the ``after repair`` columns show what that alone does to the path
cost after repair (`robotics.plan_tasks` with ``method="dense"`` / ``"lazy"``: planning,
detection, repair as in the pipeline; the verified one is `"lazy"` under `VERIFIED`). Runs interleave (each repeat times both,
alternating which goes first, after a warm-up); CPU time of this process (all threads),
median and range over the repeats, and the per-run ratio. The machine may be shared:
compare the ratios of one run.

Run: ``.venv/bin/python benchmarks/lazy_assignment.py`` (``--robots 50,200,1000``,
``--repeat 5``); writes ``benchmarks/results/lazy_assignment.json``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rich.console import Console

import approxkit as ak
from robotics.fleets.assign import VERIFIED, Assignment, assign_tasks, cost_matrix, solve
from robotics.fleets.tasks import plan_tasks
from robotics.planning.grid import Cell, GridMap
from robotics.task_workload import TEST_SEED, WAREHOUSE, TaskFleet, fleet_map

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import MIN_RUNS, ratio, record, spread  # noqa: E402


def dense(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> Assignment:
    """The dense exact assignment: the whole matrix, then the Hungarian method on it."""
    return solve(cost_matrix(grid, starts, goals))


def lazy(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> Assignment:
    """The lazy exact assignment (what `robotics.plan_tasks` runs)."""
    return assign_tasks(grid, starts, goals)


def verified(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> Assignment:
    """The verified exact assignment: bounds, then exact costs for the chosen pairs only."""
    with ak.use(VERIFIED):
        return assign_tasks(grid, starts, goals)


METHODS: dict[str, Callable[[GridMap, list[Cell], list[Cell]], Assignment]] = {
    "dense": dense, "lazy": lazy, "verified": verified}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="50,200,1000", help="fleet sizes, comma-separated")
    parser.add_argument("--repeat", type=int, default=5,
                        help=f"interleaved runs per version, at least {MIN_RUNS}")
    args = parser.parse_args()
    if args.repeat < MIN_RUNS:
        parser.error(f"--repeat must be at least {MIN_RUNS}, got {args.repeat}")
    console = Console(width=150)
    rows: list[dict[str, Any]] = []
    grid = fleet_map(WAREHOUSE)
    for n in [int(x) for x in args.robots.split(",") if x]:
        starts, goals = TaskFleet(WAREHOUSE, n, TEST_SEED + n).tasks()
        for fn in METHODS.values():  # warm-up: compiled kernels loaded
            fn(grid, starts, goals)
        cpu: dict[str, list[float]] = {name: [] for name in METHODS}
        cost: dict[str, float] = {}
        for r in range(args.repeat):
            order = list(METHODS.items())
            for name, fn in order if r % 2 == 0 else order[::-1]:
                c0 = time.process_time()
                cost[name] = fn(grid, starts, goals).cost
                cpu[name].append(time.process_time() - c0)
        for name in ("lazy", "verified"):
            if cost[name] != cost["dense"]:
                raise SystemExit(f"{n} robots: {name} cost {cost[name]} is not the optimum "
                                 f"{cost['dense']}")
        after = {name: plan_tasks(grid, starts, goals, method=name).cost for name in ("dense", "lazy")}
        after["verified"] = plan_tasks(grid, starts, goals, config=VERIFIED).cost
        row = {"robots": n, "dense exact CPU s": spread(cpu["dense"]),
               "lazy exact CPU s": spread(cpu["lazy"]),
               "verified exact CPU s": spread(cpu["verified"]),
               "dense / lazy": ratio(cpu["dense"], cpu["lazy"]),
               "verified / lazy": ratio(cpu["verified"], cpu["lazy"]),
               "optimal cost": int(cost["dense"]), "dense: after repair": after["dense"],
               "lazy: after repair": after["lazy"], "verified: after repair": after["verified"]}
        rows.append(row)
        console.print(f"{n:,} robots: dense {row['dense exact CPU s']['median']:.3f} s, lazy "
                      f"{row['lazy exact CPU s']['median']:.3f} s "
                      f"({row['dense / lazy']['median']:.2f}x), verified "
                      f"{row['verified exact CPU s']['median']:.3f} s "
                      f"({row['verified / lazy']['median']:.2f}x of lazy), cost "
                      f"{row['optimal cost']:,} all; after repair {after['dense']:,} dense, "
                      f"{after['lazy']:,} lazy, {after['verified']:,} verified")
    formats = {"dense exact CPU s": ".3f", "lazy exact CPU s": ".3f",
               "verified exact CPU s": ".3f", "dense / lazy": ".2f", "verified / lazy": ".2f"}
    path = record("lazy_assignment", rows, {"formats": formats,
                                            "units": {"dense / lazy": "×", "verified / lazy": "×"}})
    console.print(f"wrote {path}")


if __name__ == "__main__":
    main()
