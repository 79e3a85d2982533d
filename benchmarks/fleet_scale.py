"""Fleets of 1,000 robots on a 500 x 500 warehouse: plan, find every conflict, repair.

Each row runs in a fresh Python process (so its peak RSS is its own), on
``robotics.planning.maps.random_warehouse(size, size, seed)``, after a small warm-up fleet (numba
kernels loaded from their cache, not timed). Tasks: distinct random free starts and distinct
random free goals (``random``), or those goals assigned to the robots by the Hungarian method
on true path costs (``assign``: `robotics.fleets.assign`, one Dijkstra per goal). Task generation is
timed on its own; the one-minute budget is for the rest:

- plan: `robotics.plan_fleet` (independent tuned A* per robot), exact or under ``--config``
- conflict detection: `robotics.find_conflicts` on the paths as integer (steps, 2) arrays
- total: ``plan_fleet(..., repair=True)`` in one call, which plans, finds the conflicts,
  repairs (space-time A*) and checks the result conflict-free; repair = total - plan - detection

Times are medians of ``--repeat`` runs (wall clock). Peak RSS is ``ru_maxrss`` of the row's
process at its end (the baseline after imports, map and warm-up is in the JSON).

Run: ``.venv/bin/python benchmarks/fleet_scale.py`` (``--robots 100,300,1000``, ``--json PATH``).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from rich.console import Console
from rich.table import Table

T = TypeVar("T")
BUDGET_S = 60.0
APPROX = '{"robotics.astar.astar:weight": "value:1.5"}'


def timed(fn: Callable[[], T], repeat: int) -> tuple[float, T]:
    """Median wall-clock seconds of ``repeat`` runs, and the last result."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result  # type: ignore[return-value]


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kilobytes


def row(spec: dict[str, Any]) -> dict[str, Any]:
    """One measured row (runs in its own process, see `main`)."""
    import approxkit as ak
    from robotics import Robot, assign, find_conflicts, maps, plan_fleet

    size, n, repeat = spec["size"], spec["robots"], spec["repeat"]
    grid = maps.random_warehouse(size, size, seed=spec["seed"])
    small = maps.random_warehouse(40, 40, seed=1)  # warm-up: load the compiled kernels
    cells = [(r, c) for r, c in np.argwhere(~small.blocked).tolist()]
    plan_fleet(small, [Robot(f"w{i}", cells[i], (cells[-1 - i],)) for i in range(20)], repair=True)
    base_rss = peak_rss_mb()

    def tasks() -> list[Robot]:
        free = np.argwhere(~grid.blocked)
        rng = np.random.default_rng(spec["seed"] + 1)
        starts = [(r, c) for r, c in free[rng.choice(len(free), n, replace=False)].tolist()]
        goals = [(r, c) for r, c in free[rng.choice(len(free), n, replace=False)].tolist()]
        if spec["tasks"] == "assign":
            chosen = assign(grid, starts, goals)
            goals = [goals[chosen[i]] for i in range(n)]
        return [Robot(f"r{i:04d}", s, (g,)) for i, (s, g) in enumerate(zip(starts, goals,
                                                                          strict=True))]

    task_s, robots = timed(tasks, 1)
    config = ak.Config.from_json(spec["config"]) if spec["config"] else None
    plan_s, plan = timed(lambda: plan_fleet(grid, robots, config=config), repeat)
    t0 = time.perf_counter()
    arrays = {name: np.array(p, dtype=np.int64) for name, p in plan.paths.items()}
    convert_s = time.perf_counter() - t0
    detect_s, conflicts = timed(lambda: find_conflicts(arrays), repeat)
    total_s, fixed = timed(lambda: plan_fleet(grid, robots, config=config, repair=True), repeat)
    assert fixed.conflicts_before == conflicts and find_conflicts(fixed.paths) == []
    return {
        **spec,
        "map": grid.name, "free_cells": int((~grid.blocked).sum()),
        "task_s": task_s, "plan_s": plan_s, "convert_s": convert_s, "detect_s": detect_s,
        "total_s": total_s, "repair_s": total_s - plan_s - detect_s,
        "conflicts": len(conflicts),
        "in_conflict": len({name for c in conflicts for name in c.robots}),
        "repaired": len(fixed.repaired), "strategy": fixed.strategy, "lost": len(fixed.lost),
        "repair_expansions": fixed.repair_expansions,
        "cost_before": fixed.cost_before, "cost": fixed.cost,
        "makespan_before": max(len(p) - 1 for p in fixed.paths_before.values()),
        "makespan": fixed.makespan,
        "base_rss_mb": base_rss, "peak_rss_mb": peak_rss_mb(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="100,300,1000", help="fleet sizes, comma-separated")
    parser.add_argument("--assigned", default="1000",
                        help="fleet sizes also run with goals by robotics.fleets.assign ('' for none)")
    parser.add_argument("--size", type=int, default=500, help="map side")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3, help="runs per timing (median)")
    parser.add_argument("--config", default=APPROX, help="the approximate config (JSON)")
    parser.add_argument("--json", help="write the rows here")
    parser.add_argument("--row", help=argparse.SUPPRESS)  # internal: one row, in a child process
    args = parser.parse_args()
    if args.row:
        print(json.dumps(row(json.loads(args.row))))
        return
    specs = [
        {"robots": n, "tasks": tasks, "config": config, "size": args.size, "seed": args.seed,
         "repeat": args.repeat}
        for tasks, sizes in (("random", args.robots), ("assign", args.assigned))
        for n in [int(x) for x in sizes.split(",") if x]
        for config in ("", args.config)
    ]
    console = Console(width=220)
    rows = []
    for spec in specs:
        console.print(f"running {spec['robots']} robots, {spec['tasks']} tasks, "
                      f"{spec['config'] or 'exact'} ...")
        out = subprocess.run([sys.executable, __file__, "--row", json.dumps(spec)],
                             capture_output=True, text=True, check=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    table = Table(title=f"Fleets on a {args.size} x {args.size} random warehouse: plan, find "
                        f"every conflict, repair (median of {args.repeat}; budget "
                        f"{BUDGET_S:.0f} s for plan + conflicts + repair)")
    for col in ("robots", "config", "tasks (s, not in budget)", "plan s", "conflicts",
                "robots in conflicts", "conflict detection s", "robots repaired", "strategy",
                "repair s", "total s", "of budget", "peak RSS MB"):
        table.add_column(col, justify="left" if col in ("config", "strategy") else "right")
    for r in rows:
        table.add_row(
            f"{r['robots']:,}", "weight 1.5" if r["config"] else "exact",
            f"{r['tasks']} {r['task_s']:.2f}", f"{r['plan_s']:.2f}", f"{r['conflicts']:,}",
            f"{r['in_conflict']:,}", f"{r['detect_s']:.3f}", f"{r['repaired']:,}",
            r["strategy"], f"{r['repair_s']:.2f}", f"{r['total_s']:.2f}",
            f"{r['total_s'] / BUDGET_S:.1%}", f"{r['peak_rss_mb']:.0f}",
        )
    console.print(table)
    console.print(f"map {rows[0]['map']}: {rows[0]['free_cells']:,} free cells; approximate "
                  f"config {args.config}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
