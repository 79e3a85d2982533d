"""The fleet pipeline's stages after the assignment, this tree against another commit: CPU per
stage, the same robots and tasks, one run.

The seeded 1,000- and 200-robot test fleets of `robotics.workloads:warehouse_fleet` on the
500 x 500 random warehouse and its 200-robot fleet on the MovingAI warehouse map (``--fleets``:
others, ``MAP:ROBOTS`` for the test fleet of that size, ``MAP:ROBOTS:SEED`` for the fleet of
that seed), with the tasks assigned once by this tree's exact `robotics.assign`
(``--assignment recommended``: by `robotics.fleets.assign.assign_tasks` under
`robotics.task_workload.RECOMMENDED`, the pairs the recommended pipeline plans), run through
`robotics.plan_tasks` in two worker
processes: one imports this tree, the other a `git archive` of ``--base`` (unpacked once under
the temporary folder, its compiled kernels cached there). Both are handed that assignment (the
worker replaces the assignment step of its `robotics.fleets.tasks` by it, whatever the step is
called at that commit), so the four stages after it get the same problem in both. Each worker
plans (its planning stage timed) and then hands the stages after planning this tree's planned
paths (computed once, like the assignment), whatever its own planner produced: planners that
break ties differently (equally short paths, some other ones) still give detection, repair and
verification the same problem. The workers take turns, the order alternating from run to
run, each after one untimed warm-up run. Per stage the CPU seconds of every run are kept
(`robotics.fleets.stages.Stage.cpu_seconds`: the machine may be shared) and the energy of the
`energy` meter (without RAPL an estimate from CPU time, labelled); ratios base / this tree are
per run. Both versions must plan paths of the same lengths robot by robot (both exact), find
the same conflicts and repair the same robots (a digest of each run), or the script stops;
``same planned paths`` says whether their planned paths were the very same cells.

Run: ``.venv/bin/python benchmarks/fleet_stages.py --base REV [--runs 5]
[--fleets warehouse-500:1000,warehouse-500:200,warehouse-10-20-10-2-1:200]
[--assignment exact|recommended] [--stages planning,...] [--name fleet_stages]``; writes
``benchmarks/results/NAME.json`` (the rows of ``--stages`` only: a stage of
`AFTER_ASSIGNMENT` or ``the four stages``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from results import console_table, ratio, record, spread
from rich.console import Console

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = Path(os.environ.get("MOVINGAI_DATA") or ROOT.parent / "shared" / "data" / "movingai")
AFTER_ASSIGNMENT = ("planning", "conflict detection", "repair", "verification")
TOTAL = "the four stages"


def worker(tasks: str) -> None:
    """Answer every ``run`` line on stdin with one JSON line: each stage's CPU seconds and
    joules, and a digest of what the pipeline produced. ``tasks`` is a JSON file of the map,
    the starts and each robot's assigned task."""
    import numpy as np

    import robotics.fleets.tasks as pipeline
    from robotics.fleets import fleet
    from robotics.fleets.paths import PathLists, TimedPaths
    from robotics.task_workload import fleet_map

    problem = json.loads(Path(tasks).read_text())
    grid = fleet_map(problem["map"])
    starts = [tuple(c) for c in problem["starts"]]
    goals = [tuple(c) for c in problem["goals"]]
    n = len(starts)
    fixed = {i: i for i in range(n)}  # robot i's task is goals[i]
    if hasattr(pipeline, "assign_tasks"):  # the lazy exact assignment (from 0485196 on)
        pipeline.assign_tasks = lambda *a, **kw: pipeline.Assignment(  # type: ignore[attr-defined]
            fixed, dict.fromkeys(fixed, 0.0), robots=n, unreachable=[], costs=np.zeros((n, n)))
    else:  # cost matrix + solve (before)
        pipeline.cost_matrix = lambda *a, **kw: np.zeros((n, n))  # type: ignore[attr-defined]
        pipeline.solve = lambda costs: pipeline.Assignment(fixed, costs)  # type: ignore[attr-defined]

    planner = pipeline.plan_independent
    names = [f"robot{i:0{len(str(n - 1))}d}" for i in range(n)]
    cells = np.array(problem["planned"]["cells"], dtype=np.int64).reshape(-1, 2)
    offsets = np.array(problem["planned"]["offsets"], dtype=np.int64)
    own: list[Any] = []

    def planned_then_given(*args: Any, **kwargs: Any) -> Any:
        own.append(planner(*args, **kwargs))  # timed as this version's planning
        return given

    given: Any = None
    pipeline.plan_independent = planned_then_given  # type: ignore[attr-defined]

    def run() -> dict[str, Any]:
        nonlocal given
        timed = TimedPaths(names, cells, offsets)
        given = fleet.Independent(PathLists(timed), timed, dict.fromkeys(names, 0))
        own.clear()
        plan = pipeline.plan_tasks(grid, starts, goals)
        mine = own[0].paths
        made = repr(([len(mine[r]) for r in names], sorted(plan.plan.paths.items()),
                     plan.plan.conflicts_before, plan.plan.repaired, plan.plan.strategy,
                     plan.conflicts))
        paths = repr([list(map(tuple, mine[r])) for r in names])
        return {"stages": {s.name: [s.cpu_seconds, s.joules or 0.0] for s in plan.stages},
                "energy": plan.stages[0].source,
                "digest": hashlib.sha256(made.encode()).hexdigest(),
                "paths": hashlib.sha256(paths.encode()).hexdigest()}

    run()  # compiled kernels loaded, caches warm
    print("ready", flush=True)
    for line in sys.stdin:
        if line.strip() == "run":
            print(json.dumps(run()), flush=True)


def assigned(map_name: str, robots: int, seed: int, recommended: bool, folder: Path) -> Path:
    """The fleet's starts, each robot's task by this tree's exact assignment (``recommended``:
    the recommended pipeline's) and this tree's planned paths (`robotics.plan_tasks`' planning,
    given to the stages after it), as a file."""
    import approxkit as ak
    from robotics import assign
    from robotics.fleets.assign import assign_tasks
    from robotics.fleets.fleet import Robot, plan_independent
    from robotics.fleets.paths import TimedPaths
    from robotics.fleets.tasks import PLANNING_TIES
    from robotics.task_workload import RECOMMENDED, TaskFleet, fleet_map

    grid = fleet_map(map_name)
    starts, goals = TaskFleet(map_name, robots, seed).tasks()
    if recommended:
        with ak.use(RECOMMENDED):
            pairs = assign_tasks(grid, starts, goals)
    else:
        pairs = assign(grid, starts, goals)
    tasks = [goals[pairs[i]] for i in range(robots)]
    planned = plan_independent(grid, [Robot(f"r{i}", s, (g,)) for i, (s, g) in
                                      enumerate(zip(starts, tasks, strict=True))],
                               ties=PLANNING_TIES)
    timed = planned.timed or TimedPaths.of(planned.paths)
    path = folder / f"{map_name}-{robots}-{seed}.json"
    path.write_text(json.dumps({"map": map_name, "starts": starts, "goals": tasks,
                                "planned": {"cells": timed.cells.tolist(),
                                            "offsets": timed.offsets.tolist()}}))
    return path


def base_tree(rev: str) -> Path:
    """``rev``'s files, unpacked once under the temporary folder."""
    commit = subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout.strip()
    where = Path(tempfile.gettempdir()) / f"approxkit-base-{commit}"
    if not (where / "robotics").is_dir():
        where.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "archive", commit], cwd=ROOT, check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    return where


def start(tree: Path, tasks: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": str(tree), "MOVINGAI_DATA": str(MOVINGAI)}
    proc = subprocess.Popen([sys.executable, __file__, "--worker", str(tasks)],
                            cwd=tree, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True)
    assert proc.stdout is not None
    if proc.stdout.readline().strip() != "ready":
        raise SystemExit(f"the worker on {tree} did not start")
    return proc


def ask(proc: subprocess.Popen[str]) -> dict[str, Any]:
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("run\n")
    proc.stdin.flush()
    answer: dict[str, Any] = json.loads(proc.stdout.readline())
    return answer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", help="the commit to compare with (required)")
    parser.add_argument("--runs", type=int, default=5, help="interleaved runs (at least 3)")
    parser.add_argument("--fleets", default="warehouse-500:1000,warehouse-500:200,warehouse-10-20-10-2-1:200",
                        help="MAP:ROBOTS,... (maps of robotics.task_workload.fleet_map)")
    parser.add_argument("--assignment", choices=("exact", "recommended"), default="exact",
                        help="whose assignment the fleets' robots get (default exact)")
    parser.add_argument("--stages", default=",".join([*AFTER_ASSIGNMENT, TOTAL]),
                        help="the stages whose rows are kept (default all four and their sum)")
    parser.add_argument("--name", default="fleet_stages", help="the results file's name")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker)
        return
    if not args.base:
        parser.error("--base REV is required: the commit to compare this tree with")
    if args.runs < 3:
        parser.error(f"--runs {args.runs}: at least 3 runs are needed for a spread")
    kept = args.stages.split(",")
    if not set(kept) <= {*AFTER_ASSIGNMENT, TOTAL}:
        parser.error(f"--stages {args.stages}: allowed: {', '.join([*AFTER_ASSIGNMENT, TOTAL])}")
    console = Console(width=150)
    trees = {"base": base_tree(args.base), "this tree": ROOT}
    folder = Path(tempfile.mkdtemp(prefix="fleet_stages_"))
    rows: list[dict[str, Any]] = []
    energy = ""
    from robotics.task_workload import TEST_SEED

    for item in args.fleets.split(","):
        map_name, robots, *seeded = item.split(":")
        seed = int(seeded[0]) if seeded else TEST_SEED + int(robots)
        console.print(f"{map_name}, {robots} robots, seed {seed}: assigning, starting the "
                      "workers ...")
        tasks = assigned(map_name, int(robots), seed, args.assignment == "recommended", folder)
        procs = {name: start(tree, tasks) for name, tree in trees.items()}
        runs: dict[str, list[dict[str, Any]]] = {name: [] for name in trees}
        for i in range(args.runs):
            for name in list(trees)[i % 2:] + list(trees)[:i % 2]:
                runs[name].append(ask(procs[name]))
        for proc in procs.values():
            proc.communicate("")
        digests = {r["digest"] for name in trees for r in runs[name]}
        if len(digests) != 1:
            raise SystemExit(f"{map_name}/{robots}: the two versions' path lengths or later "
                             "stages differ")
        same_paths = "yes" if len({r["paths"] for n in trees for r in runs[n]}) == 1 else "no"
        energy = runs["this tree"][0]["energy"]
        part: list[dict[str, Any]] = []
        for stage in [s for s in [*AFTER_ASSIGNMENT, TOTAL] if s in kept]:
            parts = AFTER_ASSIGNMENT if stage == TOTAL else (stage,)

            def per_run(name: str, what: int, parts: tuple[str, ...] = parts,
                        runs: dict[str, list[dict[str, Any]]] = runs) -> list[float]:
                return [sum(r["stages"][p][what] for p in parts) for r in runs[name]]

            before, after = per_run("base", 0), per_run("this tree", 0)
            part.append({"fleet": f"{map_name}, {int(robots):,} robots"
                                  + (f", seed {seed}" if seeded else ""), "stage": stage,
                         "base CPU ms": spread([1e3 * s for s in before]),
                         "this tree CPU ms": spread([1e3 * s for s in after]),
                         "base / this tree": ratio(before, after),
                         "base J": spread(per_run("base", 1)),
                         "this tree J": spread(per_run("this tree", 1)),
                         "same results": "yes", "same planned paths": same_paths})
        console.print(console_table(f"{map_name}, {robots} robots", part, {}))
        rows += part
    meta = {"base": subprocess.run(["git", "rev-parse", "--short", args.base], cwd=ROOT,
                                   check=True, capture_output=True, text=True).stdout.strip(),
            "energy": energy, "assignment": args.assignment,
            "formats": {"base CPU ms": ".1f", "this tree CPU ms": ".1f",
                        "base / this tree": ".1f", "base J": ".3f", "this tree J": ".3f"},
            "units": {"base / this tree": "×"}}
    console.print(f"energy: {energy}")
    console.print(f"wrote {record(args.name, rows, meta)}")


if __name__ == "__main__":
    main()
