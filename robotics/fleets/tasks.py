"""The whole fleet pipeline for a set of tasks: assign, plan, detect, repair, verify — per stage.

`plan_tasks` gives each robot one task (a goal cell) minimising the total path cost, plans
every robot, finds the conflicts, repairs them and verifies the result, and reports the time
and energy of each stage (`robotics.fleets.stages`):

=====================  =============================================================
``cost matrix``        `robotics.fleets.assign.assign_tasks`' searches: the path costs it needs
``assignment solve``   `robotics.fleets.assign.assign_tasks`' solves: the minimum-cost assignment
``planning``           `robotics.fleets.fleet.plan_independent`: each robot's path on its own (tuned A*,
                       ties `PLANNING_TIES`; a path the assignment found, `Assignment.paths`, is
                       not searched again)
``conflict detection`` `robotics.find_conflicts` on the independent paths
``repair``             `robotics.fleets.repair.repair_paths` (when asked and needed)
``verification``       the final paths' conflicts (`robotics.fleets.conflicts.conflicts_after_replacing`:
                       what `robotics.find_conflicts` finds, the robots not replanned not searched again)
=====================  =============================================================

Under ``config`` every site of the pipeline applies: the assignment's cost model and solver
(`robotics.fleets.assign`) and the planner's (`robotics.planning.astar`). Whatever the config,
repair makes the plan conflict-free and verification checks it.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

import approxkit as ak
import energy
from robotics.errors import OptionError, TaskError
from robotics.fleets.assign import Assignment, assign_tasks, check_distinct, cost_matrix, solve
from robotics.fleets.conflicts import Conflict, conflicts_after_replacing, find_conflicts
from robotics.fleets.fleet import FleetPlan, Robot, plan_independent
from robotics.fleets.paths import TimedPaths
from robotics.fleets.repair import repair_paths
from robotics.fleets.stages import Stage, StageMeter
from robotics.planning.grid import Cell, GridMap

STAGES = ("cost matrix", "assignment solve", "planning", "conflict detection", "repair",
          "verification")
KINDS = ("vertex", "swap")
METHODS = ("lazy", "dense")  # the exact assignments `plan_tasks` can run
#: how planning breaks ties between equal (f, g) entries: the last pushed first, a bucket
#: queue (`robotics.planning.astar.astar_batch`'s ``ties``): about twice as fast as `astar`'s
#: heap on the warehouse fleets, paths as short (not always `astar`'s)
PLANNING_TIES = "last"


@dataclass(frozen=True, kw_only=True)
class TaskPlan:
    """What `plan_tasks` produced.

    ``assignment`` maps robot index -> task index (its ``costs`` are the cost model's: exact,
    or estimates where a config approximates them); ``plan`` is the fleet plan (robot names
    ``robots[i]``); ``cost`` the true total path steps (moves and waits) of the final paths
    and ``makespan`` the steps until the last robot arrives; ``conflicts`` what verification
    found in the final paths (empty after repair); ``stages`` the per-stage time and energy.
    """

    assignment: Assignment
    plan: FleetPlan
    robots: tuple[str, ...]
    conflicts: list[Conflict]
    stages: tuple[Stage, ...]

    @property
    def cost(self) -> int:
        return self.plan.cost

    @property
    def makespan(self) -> int:
        return self.plan.makespan

    @property
    def seconds(self) -> float:
        """Wall-clock seconds of the whole pipeline (the sum of its stages)."""
        return sum(s.seconds for s in self.stages)

    @property
    def joules(self) -> float | None:
        """Energy of the whole pipeline (None when the meter measures time only)."""
        parts = [s.joules for s in self.stages]
        return None if any(j is None for j in parts) else sum(j for j in parts if j is not None)

    def stage(self, name: str) -> Stage:
        """The stage called ``name`` (one of `STAGES`)."""
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(f"no stage {name!r}; stages: {', '.join(s.name for s in self.stages)}")


def plan_tasks(
    grid: GridMap,
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    *,
    config: ak.Config | None = None,
    repair: bool = True,
    diagonal: bool = False,
    meter: energy.Meter | None = None,
    method: str = "lazy",
) -> TaskPlan:
    """Assign the robots at ``starts`` to the tasks at ``goals`` (one each), plan, repair.

    ``method`` is the exact assignment: ``"lazy"`` (`assign_tasks`, the fastest, where the
    assignment's sites apply) or ``"dense"`` (`cost_matrix` + `solve`, the reference; same
    optimal total, possibly another of equally cheap assignments).

    There may be more tasks than robots (the cheapest set is served), not fewer. Robots move
    one cell per step (``diagonal``: also diagonally) and stay on their task's cell. Raises
    `InvalidCellError` for a start or task off the map or blocked, `TaskError` for two robots
    on one cell, two tasks on one cell, more robots than tasks, or a robot that can reach no
    task left, `RepairError` when repair finds no conflict-free plan.
    """
    start_cells = grid.check_cells(starts, "start of robot")
    goal_cells = grid.check_cells(goals, "task")
    # (int, int) tuples zipped from two lists: no list per cell made (and collected) on the way
    starts = list(zip(start_cells[:, 0].tolist(), start_cells[:, 1].tolist(), strict=True))
    goals = list(zip(goal_cells[:, 0].tolist(), goal_cells[:, 1].tolist(), strict=True))
    _check_tasks(grid, (start_cells, starts), (goal_cells, goals))
    stages = StageMeter(meter)
    if method not in METHODS:
        raise OptionError(f"assignment method {method!r} is not allowed; allowed: "
                          f"{', '.join(METHODS)}")
    # the assignment gets the cells checked above as arrays (its own check of them is then one
    # vectorised pass, not a look at every coordinate's type)
    with ak.use(config) if config is not None else nullcontext():
        if method == "lazy":
            assignment = assign_tasks(grid, start_cells, goal_cells, diagonal=diagonal,
                                      stage=stages.stage)
        else:
            with stages.stage("cost matrix"):
                costs = cost_matrix(grid, start_cells, goal_cells, diagonal=diagonal)
            with stages.stage("assignment solve"):
                assignment = solve(costs)
    _check_served(assignment, starts, goals)
    width = len(str(len(starts) - 1))
    names = tuple(f"robot{i:0{width}d}" for i in range(len(starts)))
    task = np.fromiter(map(assignment.__getitem__, range(len(starts))), np.int64, len(starts))
    robots = [Robot._unchecked(names[i], starts[i], goals[j]) for i, j in enumerate(task.tolist())]
    with stages.stage("planning"):
        # the paths the assignment searched already (its verification's) are not searched again
        independent = plan_independent(grid, robots, config=config, diagonal=diagonal,
                                       known=assignment.paths, ties=PLANNING_TIES,
                                       ends=(start_cells, goal_cells[task]))
        timed = independent.timed or TimedPaths.of(independent.paths)
    with stages.stage("conflict detection"):
        found = find_conflicts(timed, kinds=KINDS)
    final = timed  # the final paths, flat
    with stages.stage("repair"):
        if repair and found:
            # verified below, in its own stage
            fixed = repair_paths(grid, robots, independent.paths, conflicts=found, kinds=KINDS,
                                 clearance=0, at_goal="stay", diagonal=diagonal, verify=False,
                                 timed=timed)
            plan = FleetPlan(paths=fixed.paths, at_goal="stay", paths_before=independent.paths,
                             expansions=independent.expansions, conflicts_before=found,
                             repaired=fixed.repaired, strategy=fixed.strategy,
                             repair_expansions=fixed.expansions)
            # the paths repair replanned replace theirs; the others are not converted again
            final = (fixed.timed if fixed.timed is not None
                     else timed.replaced({n: plan.paths[n] for n in plan.repaired}))
        else:
            plan = FleetPlan(paths=independent.paths, at_goal="stay",
                             paths_before=independent.paths, expansions=independent.expansions,
                             conflicts_before=found)
    with stages.stage("verification"):  # (the robots not replanned: their conflicts are found)
        left = conflicts_after_replacing(final, found, plan.repaired, kinds=KINDS)
    return TaskPlan(assignment=assignment, plan=plan, robots=names, conflicts=left,
                    stages=tuple(stages.stages))


def _check_tasks(grid: GridMap, robots: tuple[np.ndarray, list[Cell]],
                 tasks: tuple[np.ndarray, list[Cell]]) -> None:
    """Robots on distinct cells, tasks on distinct cells, no more robots than tasks. The
    robots' and the tasks' cells come as `GridMap.check_cells`' array and as tuples: the
    array says at once whether two share a cell, `check_distinct` names them if so."""
    for what, (cells, pairs) in (("robots", robots), ("tasks", tasks)):
        if np.unique(cells[:, 0] * grid.cols + cells[:, 1]).size < len(pairs):
            check_distinct(what, pairs)
    starts, goals = robots[1], tasks[1]
    if not starts:
        raise TaskError("no robots; allowed: at least one start")
    if len(starts) > len(goals):
        raise TaskError(
            f"{len(starts)} robots but {len(goals)} tasks: robot {len(goals)} at "
            f"{starts[len(goals)]} and later would get none; allowed: at most as many robots "
            "as tasks")


def _check_served(assignment: Assignment, starts: list[Cell], goals: list[Cell]) -> None:
    """Every robot got a reachable task (the solve leaves a robot out only when it cannot
    reach any task that is left)."""
    if assignment.unassigned:
        i = assignment.unassigned[0]
        free = sorted(set(range(len(goals))) - set(assignment.values()))
        shown = ", ".join(f"task {j} at {goals[j]}" for j in free[:3])
        raise TaskError(f"robot {i} at {starts[i]} can reach no task left ({shown}"
                        f"{', ...' if len(free) > 3 else ''} are in another part of the map)")
