"""The approximate solver (``assign_tasks:candidates``) against column generation, on several fleets.

For each fleet size, several seeded fleets of the 500 x 500 random warehouse (robots and tasks
on 2n distinct free cells, `robotics.task_workload.TaskFleet`) are assigned under
``estimate=value:0`` (the bounds' optimum: column generation, or the dense route on small
fleets) and under ``candidates=value:k`` for each k asked (each robot's k nearest goals by
bound, an auction, no column generation), with ``--verify`` rounds of ``:verify`` on top of
the recommended config (`robotics.task_workload.RECOMMENDED`), and the verified exact
assignment (`robotics.fleets.assign.VERIFIED`: the optimum, its ties broken another way than
the lazy method's, so its after-repair row is repair's own noise). Per version and size: the
CPU time of the two assignment stages (``cost matrix``, ``assignment solve``; the median of
``--calls`` calls per fleet, then the median over fleets) and of the whole pipeline
(`robotics.plan_tasks`: the verification rounds' A* paths are reused by planning), the
assignment's true total before repair against the
optimum (`robotics.cost_matrix`), and the path cost after repair against the exact pipeline's
(`robotics.plan_tasks`; repair's waits move it by about +-1 % per fleet at 1,000 robots, so the
mean and the largest over the fleets are shown), and the conflicts left (must be 0). The map's
landmark fields are searched once before anything is timed.

Run: ``.venv/bin/python benchmarks/candidates.py`` (``--robots 200,1000``, ``--fleets 5``,
``--k 24,32,48``, ``--verify 1,2``, ``--calls 5``); writes ``benchmarks/results/candidates.json``, which
``benchmarks/render_docs.py`` turns into the table in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

import approxkit as ak
from robotics.fleets.assign import CANDIDATES, ESTIMATE, VERIFIED, VERIFY, assign_tasks, cost_matrix
from robotics.fleets.tasks import plan_tasks
from robotics.planning.fields import map_landmarks
from robotics.task_workload import RECOMMENDED, TEST_SEED, WAREHOUSE, TaskFleet, fleet_map

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import console_table, record  # noqa: E402

STAGES = ("cost matrix", "assignment solve")


def pipeline_cpu(config: ak.Config, starts: list, goals: list, calls: int) -> float:
    """Median CPU ms of the whole pipeline over ``calls`` calls under ``config``."""
    grid = fleet_map(WAREHOUSE)
    spent = []
    for _ in range(calls):
        start = time.process_time()
        plan_tasks(grid, starts, goals, config=config)
        spent.append(1000 * (time.process_time() - start))
    return statistics.median(spent)


def stage_cpu(config: ak.Config, starts: list, goals: list, calls: int) -> dict[str, float]:
    """Median CPU ms of each assignment stage over ``calls`` calls under ``config``."""
    spent: dict[str, float] = {}

    @contextmanager
    def timer(name: str) -> Iterator[None]:
        start = time.process_time()
        yield
        spent[name] = spent.get(name, 0.0) + time.process_time() - start

    per_call: dict[str, list[float]] = {s: [] for s in STAGES}
    grid = fleet_map(WAREHOUSE)
    for _ in range(calls):
        spent.clear()
        with ak.use(config):
            assign_tasks(grid, starts, goals, stage=timer)
        for s in STAGES:
            per_call[s].append(1000 * spent.get(s, 0.0))
    return {s: statistics.median(v) for s, v in per_call.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="200,1000", help="fleet sizes, comma-separated")
    parser.add_argument("--fleets", type=int, default=5, help="seeded fleets per size")
    parser.add_argument("--k", default="24,32,48", help="candidates per robot, comma-separated")
    parser.add_argument("--verify", default="1,2",
                        help="rounds of :verify on top of RECOMMENDED, comma-separated")
    parser.add_argument("--calls", type=int, default=5, help="timed calls per fleet and version")
    args = parser.parse_args()
    if args.fleets < 1 or args.calls < 1:
        parser.error(f"--fleets and --calls must be at least 1, got {args.fleets}, {args.calls}")
    versions = {"estimate=value:0": ak.Config({ESTIMATE: "value:0"})}
    versions |= {f"candidates=value:{k}": ak.Config({CANDIDATES: f"value:{k}"})
                 for k in (int(x) for x in args.k.split(",") if x)}
    versions |= {f"recommended + verify=value:{r}": ak.Config({**RECOMMENDED.knobs,
                                                               VERIFY: f"value:{r}"})
                 for r in (int(x) for x in args.verify.split(",") if x)}
    versions["verified (exact)"] = VERIFIED
    grid = fleet_map(WAREHOUSE)
    map_landmarks(grid)
    console = Console(width=150)
    rows: list[dict[str, Any]] = []
    for n in [int(x) for x in args.robots.split(",") if x]:
        fleets = [TaskFleet(WAREHOUSE, n, TEST_SEED + n + 7 * i) for i in range(args.fleets)]
        seen: dict[str, dict[str, list[float]]] = {
            v: {"cost model": [], "solve": [], "pipeline": [], "before": [], "after": [],
                "conflicts": []}
            for v in versions}
        for fleet in fleets:
            console.print(f"running {fleet} ...")
            starts, goals = fleet.tasks()
            exact = cost_matrix(grid, starts, goals)
            optimum = assign_tasks(grid, starts, goals).cost
            exact_cost = plan_tasks(grid, starts, goals).cost
            for name, config in versions.items():
                with ak.use(config):
                    chosen = assign_tasks(grid, starts, goals)
                ms = stage_cpu(config, starts, goals, args.calls)
                plan = plan_tasks(grid, starts, goals, config=config)
                got = seen[name]
                got["cost model"].append(ms["cost matrix"])
                got["solve"].append(ms["assignment solve"])
                got["pipeline"].append(pipeline_cpu(config, starts, goals, args.calls))
                got["before"].append(100 * (sum(exact[i, j] for i, j in chosen.items())
                                            / optimum - 1))
                got["after"].append(100 * (plan.cost / exact_cost - 1))
                got["conflicts"].append(len(plan.conflicts))
        for name, got in seen.items():
            rows.append({
                "robots": n, "version": name, "fleets": len(fleets),
                "cost model ms": statistics.median(got["cost model"]),
                "solve ms": statistics.median(got["solve"]),
                "pipeline ms": statistics.median(got["pipeline"]),
                "before repair % mean": float(np.mean(got["before"])),
                "before repair % max": max(got["before"]),
                "after repair % mean": float(np.mean(got["after"])),
                "after repair % max": max(got["after"]),
                "conflicts": int(sum(got["conflicts"]))})
        console.print(console_table(f"{n:,} robots", [r for r in rows if r["robots"] == n], {}))
    formats = {"cost model ms": ".2f", "solve ms": ".2f", "pipeline ms": ".1f", "before repair % mean": "+.2f",
               "before repair % max": "+.2f", "after repair % mean": "+.2f",
               "after repair % max": "+.2f"}
    seeds = {n: [TEST_SEED + int(n) + 7 * i for i in range(args.fleets)]
             for n in args.robots.split(",") if n}
    console.print(f"wrote {record('candidates', rows, {'formats': formats, 'seeds': seeds})}")


if __name__ == "__main__":
    main()
