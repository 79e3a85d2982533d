"""Fleets of 100 to 2,000 robots on a 500 x 500 warehouse: plan, find every conflict, repair.

Each row runs in a fresh Python process (so its peak RSS is its own), on
``robotics.planning.maps.random_warehouse(size, size, seed)``, after a small warm-up fleet (numba
kernels loaded from their cache, not timed). Tasks: distinct random free starts and distinct
random free goals (``random``), or those goals assigned to the robots by the Hungarian method
on true path costs (``assign``: `robotics.fleets.assign`, one distance field per goal). Task
generation is timed on its own (wall clock: its fields run on every thread); the one-minute
budget is for the rest, timed in CPU time of the process (one thread: on a quiet machine the
wall time, and on a shared one not inflated by other work; the wall time of the total is shown
too):

- plan: `robotics.plan_fleet` (independent tuned A* per robot), exact or under ``--config``
- conflict detection: `robotics.find_conflicts` on the paths as integer (steps, 2) arrays
- total: ``plan_fleet(..., repair=True)`` in one call, which plans, finds the conflicts,
  repairs (space-time A*) and checks the result conflict-free; repair = total - plan - detection

Each run of a row is its own process; ``--repeat`` runs of every row are interleaved (every
row once per round, the order rotated from round to round), and the table shows the median and
range. Peak RSS is ``ru_maxrss`` of the run's process at its end (the baseline after
imports, map and warm-up is in the JSON). The counts (conflicts, robots repaired) are the same
in every run: the script fails otherwise.

Run: ``.venv/bin/python benchmarks/fleet_scale.py`` (``--robots 100,300,1000,2000``, ``--assigned
1000``, ``--name fleet_scale``); writes ``benchmarks/results/<name>.json``.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from results import MIN_RUNS, console_table, record, spread
from rich.console import Console
from rich.progress import Progress

T = TypeVar("T")
BUDGET_S = 60.0
APPROX = '{"robotics.astar.astar:weight": "value:1.5"}'


def timed(fn: Callable[[], T]) -> tuple[float, float, T]:
    """Wall-clock and CPU seconds (this process, every thread) of one call, and its result."""
    t0, c0 = time.perf_counter(), time.process_time()
    result = fn()
    return time.perf_counter() - t0, time.process_time() - c0, result


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kilobytes


def row(spec: dict[str, Any]) -> dict[str, Any]:
    """One measured row (runs in its own process, see `main`)."""
    import approxkit as ak
    from robotics import Robot, assign, find_conflicts, maps, plan_fleet

    size, n = spec["size"], spec["robots"]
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

    task_s, _, robots = timed(tasks)
    config = ak.Config.from_json(spec["config"]) if spec["config"] else None
    _, plan_s, plan = timed(lambda: plan_fleet(grid, robots, config=config))
    t0 = time.perf_counter()
    arrays = {name: np.array(p, dtype=np.int64) for name, p in plan.paths.items()}
    convert_s = time.perf_counter() - t0
    _, detect_s, conflicts = timed(lambda: find_conflicts(arrays))
    total_wall_s, total_s, fixed = timed(lambda: plan_fleet(grid, robots, config=config, repair=True))
    assert fixed.conflicts_before == conflicts and find_conflicts(fixed.paths) == []
    return {
        **spec,
        "map": grid.name, "free_cells": int((~grid.blocked).sum()),
        "task_s": task_s, "plan_s": plan_s, "convert_s": convert_s, "detect_s": detect_s,
        "total_s": total_s, "repair_s": total_s - plan_s - detect_s, "total_wall_s": total_wall_s,
        "conflicts": len(conflicts),
        "by_kind": ", ".join(f"{kind} {count:,}" for kind, count in
                             sorted(Counter(c.kind for c in conflicts).items())),
        "in_conflict": len({name for c in conflicts for name in c.robots}),
        "repaired": len(fixed.repaired), "strategy": fixed.strategy, "lost": len(fixed.lost),
        "repair_expansions": fixed.repair_expansions,
        "cost_before": fixed.cost_before, "cost": fixed.cost,
        "makespan_before": max(len(p) - 1 for p in fixed.paths_before.values()),
        "makespan": fixed.makespan,
        "base_rss_mb": base_rss, "peak_rss_mb": peak_rss_mb(),
    }


#: counts that every run of a row must reproduce exactly
COUNTS = ("conflicts", "by_kind", "in_conflict", "repaired", "strategy", "lost", "cost", "makespan")


def summarise(spec: dict[str, Any], runs: list[dict[str, Any]]) -> dict[str, Any]:
    """One table row from the runs of one spec: timings as spreads, counts checked equal."""
    first = runs[0]
    for key in COUNTS:
        values = {r[key] for r in runs}
        if len(values) > 1:
            raise SystemExit(f"{spec}: {key} differs between runs: {sorted(values)}")
    total = [r["total_s"] for r in runs]
    return {
        "robots": spec["robots"], "config": "weight 1.5" if spec["config"] else "exact",
        "tasks": spec["tasks"], "task generation s (not in budget)": spread([r["task_s"] for r in runs]),
        "plan CPU s": spread([r["plan_s"] for r in runs]), "conflicts": first["conflicts"],
        "conflicts by kind": first["by_kind"], "robots in conflicts": first["in_conflict"],
        "detection CPU s": spread([r["detect_s"] for r in runs]),
        "robots repaired": first["repaired"], "strategy": first["strategy"],
        "repair CPU s": spread([r["repair_s"] for r in runs]), "total CPU s": spread(total),
        "of budget": f"{100 * statistics.median(total) / BUDGET_S:.1f} %",
        "total wall s": spread([r["total_wall_s"] for r in runs]),
        "peak RSS MB": spread([r["peak_rss_mb"] for r in runs]),
        "baseline RSS MB": statistics.median(r["base_rss_mb"] for r in runs),
        "path cost added by repair": f"{100 * (first['cost'] / first['cost_before'] - 1):+.1f} %",
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="100,300,1000,2000", help="fleet sizes, comma-separated")
    parser.add_argument("--assigned", default="1000",
                        help="fleet sizes also run with goals by robotics.fleets.assign ('' for none)")
    parser.add_argument("--size", type=int, default=500, help="map side")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=MIN_RUNS,
                        help=f"interleaved runs per row, at least {MIN_RUNS}")
    parser.add_argument("--config", default=APPROX, help="the approximate config (JSON)")
    parser.add_argument("--name", default="fleet_scale", help="results name (benchmarks/results/NAME.json)")
    parser.add_argument("--row", help=argparse.SUPPRESS)  # internal: one run, in a child process
    args = parser.parse_args()
    if args.row:
        print(json.dumps(row(json.loads(args.row))))
        return
    if args.repeat < MIN_RUNS:
        parser.error(f"--repeat must be at least {MIN_RUNS}, got {args.repeat}")
    specs = [
        {"robots": n, "tasks": tasks, "config": config, "size": args.size, "seed": args.seed}
        for tasks, sizes in (("random", args.robots), ("assign", args.assigned))
        for n in [int(x) for x in sizes.split(",") if x]
        for config in ("", args.config)
    ]
    console = Console(width=220)
    runs: list[list[dict[str, Any]]] = [[] for _ in specs]
    with Progress(console=console) as progress:
        task = progress.add_task("fleet runs", total=len(specs) * args.repeat)
        for i in range(args.repeat):
            order = list(range(len(specs)))
            for k in order[i % len(specs):] + order[:i % len(specs)]:
                out = subprocess.run([sys.executable, __file__, "--row", json.dumps(specs[k])],
                                     capture_output=True, text=True, check=True)
                runs[k].append(json.loads(out.stdout.strip().splitlines()[-1]))
                progress.advance(task)
    rows = [summarise(spec, r) for spec, r in zip(specs, runs, strict=True)]
    first = runs[0][0]
    meta = {"map": first["map"], "free_cells": first["free_cells"], "approximate config": args.config,
            "budget_s": BUDGET_S,
            "formats": {"task generation s (not in budget)": ".2f", "plan CPU s": ".2f",
                        "detection CPU s": ".3f", "repair CPU s": ".2f", "total CPU s": ".2f",
                        "total wall s": ".2f",
                        "peak RSS MB": ".0f", "baseline RSS MB": ".0f"}}
    console.print(console_table(f"Fleets on a {args.size} x {args.size} random warehouse: plan, "
                                f"find every conflict, repair (budget {BUDGET_S:.0f} s for plan + "
                                f"conflicts + repair)", rows, meta))
    console.print(f"map {first['map']}: {first['free_cells']:,} free cells; approximate "
                  f"config {args.config}")
    console.print(f"wrote {record(args.name, rows, meta)}")


if __name__ == "__main__":
    main()
