"""Where the planning stage's CPU goes: the exact tuned searches of the assigned fleets, their
work per path cell, and the kernels side by side.

For each fleet (the seeded 200- and 1,000-robot test fleets of
`robotics.workloads:warehouse_fleet` on the 500 x 500 random warehouse, tasks assigned by the
exact `robotics.assign`), the queries robot -> its task run through the batch kernel
(`robotics.planning.astar_kernels.astar_batch`) three ways, interleaved: on `astar_grid` (the
binary heap: `astar`'s ties and paths), on `astar_bucket` (`astar_batch`'s ``ties="last"``,
what `robotics.plan_tasks` plans with), and with every goal equal to its start (what a search
costs beside its expansions); and the whole stage (`robotics.fleets.fleet.plan_independent`
with either ties, and on the verified exact assignment's pairs with and without the paths its
verification searched: `robotics.fleets.assign.Assignment.paths`). CPU time (``time.process_time``: the machine may be shared), per call and
per path cell and expansion; the counts say how much work a path takes (expansions per path
cell, moves relaxed per expansion).

Run: ``.venv/bin/python benchmarks/planning_cost.py [--runs 7]``; writes
``benchmarks/results/planning_cost.json``.
"""

from __future__ import annotations

import argparse
import time
from functools import partial
from typing import Any

import numpy as np
from results import interleaved, ratio, record, spread
from rich.console import Console

import approxkit as ak
from robotics import assign
from robotics.fleets.assign import VERIFIED, assign_tasks
from robotics.fleets.fleet import Robot, plan_independent
from robotics.planning import astar as planner
from robotics.planning import astar_kernels as k
from robotics.task_workload import TEST_SEED, TaskFleet, fleet_map

MAP = "warehouse-500"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=7, help="interleaved runs (at least 3)")
    parser.add_argument("--robots", default="200,1000", help="fleet sizes")
    args = parser.parse_args()
    console = Console(width=150)
    grid = fleet_map(MAP)
    ws = planner.workspace(grid)
    rows: list[dict[str, Any]] = []
    for n in map(int, args.robots.split(",")):
        starts, goals = TaskFleet(MAP, n, TEST_SEED + n).tasks()
        pairs = assign(grid, starts, goals)
        tasks = [goals[pairs[i]] for i in range(n)]
        robots = [Robot(f"r{i}", s, (g,)) for i, (s, g) in enumerate(zip(starts, tasks,
                                                                          strict=True))]
        with ak.use(VERIFIED):
            verified = assign_tasks(grid, starts, goals)
        by_verified = [Robot(f"r{i}", s, (goals[verified[i]],)) for i, s in enumerate(starts)]
        src, dst = planner._indices(grid, starts, "start"), planner._indices(grid, tasks, "goal")

        def kernel(kind: int, targets: np.ndarray, src: np.ndarray = src) -> tuple[Any, ...]:
            if ws.gen + src.size >= planner._MAX_GEN:
                ws.restart()
            out = k.astar_batch(grid.padded_free, ws.ints, ws.floats, ws.words,
                                ws.bucket_heads(), ws.keys, ws.heap_capacity,
                                grid.padded_width, src, targets, False, kind, ws.gen + 1)
            ws.gen += src.size
            return out  # type: ignore[no-any-return]

        heap, bucket = kernel(k.GRID, dst), kernel(k.BUCKET, dst)
        if not ((heap[1] == bucket[1]).all() and heap[0] == bucket[0] == n):
            raise SystemExit(f"{n} robots: the two kernels' path lengths differ")
        peers = {"heap kernel (astar's ties)": partial(kernel, k.GRID, dst),
                 "bucket kernel (ties last)": partial(kernel, k.BUCKET, dst),
                 "fixed cost (goal = start)": partial(kernel, k.GRID, src),
                 "stage, astar's ties": partial(plan_independent, grid, robots),
                 "stage, ties last": partial(plan_independent, grid, robots, ties="last"),
                 "stage, verified pairs, searched": partial(plan_independent, grid, by_verified,
                                                            ties="last"),
                 "stage, verified pairs, paths taken": partial(
                     plan_independent, grid, by_verified, ties="last", known=verified.paths)}
        runs = interleaved(peers, runs=args.runs, timer=time.process_time,
                           number=dict.fromkeys(peers, 5))
        cells = int(heap[1][-1])
        work = {"heap kernel (astar's ties)": heap, "bucket kernel (ties last)": bucket}
        for name, times in runs.items():
            ms = [1e3 * t for t in times]
            done = work.get(name)
            expansions = int(done[2].sum()) if done is not None else None
            rows.append({
                "fleet": f"{MAP}, {n:,} robots", "what": name, "CPU ms": spread(ms),
                "ns per path cell": spread([1e6 * t / cells for t in ms]),
                "ns per search": spread([1e6 * t / n for t in ms]),
                "expansions per path cell": None if done is None else expansions / cells,
                "moves per expansion": None if done is None else int(done[3]) / expansions,
                "heap kernel / this": ratio(runs["heap kernel (astar's ties)"], times),
            })
        console.print(f"{n} robots: {cells:,} path cells ({cells / n:.1f} a robot)")
    for row in rows:
        console.print({c: (v["median"] if isinstance(v, dict) else v) for c, v in row.items()})
    meta = {"formats": {"CPU ms": ".2f", "ns per path cell": ".0f", "ns per search": ".0f",
                        "expansions per path cell": ".2f", "moves per expansion": ".2f",
                        "heap kernel / this": ".2f"},
            "units": {"heap kernel / this": "×"}}
    console.print(f"wrote {record('planning_cost', rows, meta)}")


if __name__ == "__main__":
    main()
