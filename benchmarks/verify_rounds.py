"""What rounds of ``robotics.fleets.assign.assign_tasks:verify`` do to the bounds-only estimate.

For every train and test fleet of `robotics.workloads:warehouse_fleet`, under
``estimate=value:0`` with ``verify`` off, ``value:1``, ``value:2``, ``value:4`` and run to
convergence (no chosen pair left at its bound: the exact optimum): the true total of the
chosen pairs before repair against the optimum, and the path cost after repair against the
exact pipeline's (`fleet_quality`: the study's error). Quality only, no timing.

Run: ``.venv/bin/python benchmarks/verify_rounds.py``.
"""

from __future__ import annotations

import approxkit as ak
from robotics.fleets.assign import ESTIMATE, VERIFY, assign_tasks, cost_matrix
from robotics.fleets.tasks import plan_tasks
from robotics.task_workload import (
    TEST_SEED,
    TRAIN_SEED,
    TaskFleet,
    fleet_map,
    fleet_quality,
    fleets,
    outcome,
)

ROUNDS: tuple[int | None, ...] = (None, 1, 2, 4, 10**6)  # 10**6: to convergence


def row(fleet: TaskFleet) -> list[str]:
    """'before / after repair' errors in % of one fleet, per number of rounds."""
    grid = fleet_map(fleet.map)
    starts, goals = fleet.tasks()
    exact_costs = cost_matrix(grid, starts, goals)
    optimum = assign_tasks(grid, starts, goals).cost
    exact = outcome(plan_tasks(grid, starts, goals))
    cells = []
    for rounds in ROUNDS:
        config = ak.Config({ESTIMATE: ak.Value(0)}
                           | ({VERIFY: ak.Value(rounds)} if rounds else {}))
        with ak.use(config):
            chosen = assign_tasks(grid, starts, goals)
        before = sum(exact_costs[i, j] for i, j in chosen.items()) / optimum - 1
        after = fleet_quality(exact, outcome(plan_tasks(grid, starts, goals, config=config)),
                              fleet).error
        cells.append(f"{100 * before:+.2f} / {100 * after:+.2f}")
    return cells


def main() -> None:
    print("| split | fleet | value:0 | verify 1 | verify 2 | verify 4 | converged |")
    print("|---|---|---|---|---|---|---|")
    for split, seed, sizes in (("train", TRAIN_SEED, (50, 200)),
                               ("test", TEST_SEED, (50, 200, 1000))):
        for fleet in fleets(sizes, seed):
            print(f"| {split} | {fleet} | " + " | ".join(row(fleet)) + " |", flush=True)
    print("cells: true total before repair vs the optimum % / path cost after repair vs the "
          "exact pipeline's %")


if __name__ == "__main__":
    main()
