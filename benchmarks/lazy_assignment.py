"""An exact assignment that costs only what the solver needs: measured against the dense one.

The dense exact method (`robotics.assign`: `cost_matrix`, one search per task over the whole
map, then the Hungarian method) against a *lazy* exact one, on seeded fleets of
`robotics.workloads:warehouse_fleet` (500 x 500 random warehouse):

1. start from the approximate cost matrix of ``robotics.fleets.assign.cost_matrix:goals`` at
   ``--level`` (a lower bound everywhere, exact in the executed tasks' columns and near pairs);
2. solve it (Hungarian method) and check every chosen pair's cost with the tuned A*;
3. where a chosen entry is below its true cost, make that robot's row and that task's column
   exact (two whole-map searches) and solve again, until every chosen entry is exact.

A matrix that bounds every cost from below and is exact on the chosen pairs makes the
assignment optimal (any other assignment costs at least its lower bound, which is at least
this optimum), so both methods reach the same optimal total cost (checked). What the lazy
method pays is the re-solves. Runs interleave (each repeat times both, alternating which goes
first, after a warm-up); CPU time of this process (all threads). The machine may be shared:
compare the ratios of one run.

Run: ``.venv/bin/python benchmarks/lazy_assignment.py`` (``--robots 200,1000``,
``--repeat 3``, ``--level modulo:0.98``); writes ``benchmarks/results/lazy_assignment.json``.
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

import approxkit as ak
from robotics import astar
from robotics.fleets.assign import GOALS, cost_matrix, solve
from robotics.planning.fields import field_matrix
from robotics.planning.grid import Cell, GridMap
from robotics.task_workload import TEST_SEED, WAREHOUSE, TaskFleet, fleet_map

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import ratio, record, spread  # noqa: E402


def dense(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> tuple[float, int]:
    """The landed exact assignment: its total cost, and 1 solve."""
    return solve(cost_matrix(grid, starts, goals)).cost, 1


def lazy(grid: GridMap, starts: list[Cell], goals: list[Cell],
         level: ak.Knob) -> tuple[float, int]:
    """The lazy exact assignment (module docstring): its total cost and the solves it took."""
    with ak.use(ak.Config({GOALS: level})):
        costs = cost_matrix(grid, starts, goals)
    rows = np.array([grid.cell_index(s) for s in starts])
    cols = np.array([grid.cell_index(g) for g in goals])
    checked: set[tuple[int, int]] = set()
    solves = 0
    while True:
        chosen = solve(costs)
        solves += 1
        low = []
        for i, j in chosen.items():
            if (i, j) not in checked:
                true = astar(grid, starts[i], goals[j]).cost
                if true > costs[i, j]:
                    low.append((i, j))
                checked.add((i, j))
        if not low:
            return chosen.cost, solves
        r = sorted({i for i, _ in low})
        c = sorted({j for _, j in low})
        costs[:, c] = field_matrix(grid, cols[c], rows)
        costs[r, :] = field_matrix(grid, rows[r], cols).T


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="200,1000", help="fleet sizes, comma-separated")
    parser.add_argument("--repeat", type=int, default=3, help="interleaved runs per method")
    parser.add_argument("--level", default="modulo:0.98", help="the starting estimate's knob")
    args = parser.parse_args()
    level = ak.Knob.parse(args.level)
    console = Console(width=150)
    rows: list[dict[str, Any]] = []
    for n in [int(x) for x in args.robots.split(",") if x]:
        grid = fleet_map(WAREHOUSE)
        starts, goals = TaskFleet(WAREHOUSE, n, TEST_SEED + n).tasks()
        methods = {"dense": partial(dense, grid, starts, goals),
                   "lazy": partial(lazy, grid, starts, goals, level)}
        for fn in methods.values():  # warm-up
            fn()
        cpu: dict[str, list[float]] = {name: [] for name in methods}
        outcome: dict[str, tuple[float, int]] = {}
        for r in range(args.repeat):
            order = list(methods.items())
            for name, fn in order if r % 2 == 0 else order[::-1]:
                c0 = time.process_time()
                outcome[name] = fn()
                cpu[name].append(time.process_time() - c0)
        if outcome["dense"][0] != outcome["lazy"][0]:
            raise SystemExit(f"{n} robots: lazy cost {outcome['lazy'][0]} is not the optimum "
                             f"{outcome['dense'][0]}")
        row = {"robots": n, "dense exact CPU s": spread(cpu["dense"]),
               "lazy exact CPU s": spread(cpu["lazy"]),
               "dense / lazy": ratio(cpu["dense"], cpu["lazy"]),
               "solves": outcome["lazy"][1], "optimal cost": int(outcome["dense"][0])}
        rows.append(row)
        console.print(f"{n:,} robots: dense {row['dense exact CPU s']['median']:.3f} s, lazy "
                      f"{row['lazy exact CPU s']['median']:.3f} s "
                      f"({row['dense / lazy']['median']:.2f}x), {row['solves']} solves, "
                      f"cost {row['optimal cost']:,} both")
    formats = {"dense exact CPU s": ".3f", "lazy exact CPU s": ".3f", "dense / lazy": ".2f"}
    path = record("lazy_assignment", rows, {"level": str(level), "formats": formats,
                                            "units": {"dense / lazy": "×"}})
    console.print(f"wrote {path}")


if __name__ == "__main__":
    main()
