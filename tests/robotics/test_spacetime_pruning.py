"""Space-time A* prunes states that can no longer reach the goal: the pruning bound against a
brute-force time-expanded search, the same paths with and without it, and a failing search
that ends early."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import GridMap, NoPathError
from robotics.fleets import spacetime
from robotics.fleets import spacetime_kernels as k
from robotics.fleets.spacetime import Reservations, spacetime_astar
from robotics.testing import fleets, grids
from tests.robotics.test_spacetime import exact_paths

NEVER = k.NEVER


def brute_latest(grid, forever, goal, diagonal):
    """The latest time each cell may be occupied and the goal still be reached, by the
    definition: alive(p, t) iff p is not held at t and p is the goal or a wait or move leads to
    a cell alive at t + 1; from the last hold on, nothing changes (a flood fill)."""
    rows, cols = grid.shape
    moves = [(0, 1), (1, 0), (0, -1), (-1, 0)] + (
        [(1, 1), (1, -1), (-1, 1), (-1, -1)] if diagonal else [])
    cells = [(r, c) for r in range(rows) for c in range(cols) if not grid.blocked[r, c]]
    held = {p: forever[p] for p in cells if forever[p] != NEVER}
    horizon = max(held.values(), default=0) + 1

    def near(p):
        return [(p[0] + dr, p[1] + dc) for dr, dc in moves if (p[0] + dr, p[1] + dc) in forever]

    static = set()  # alive at the horizon and ever after
    if forever[goal] > horizon:
        static, todo = {goal}, [goal]
        while todo:
            for q in near(todo.pop()):
                if q not in static and forever[q] > horizon:
                    static.add(q)
                    todo.append(q)
    alive = {horizon: static}
    for t in range(horizon - 1, -1, -1):
        later = alive[t + 1]
        alive[t] = {p for p in cells if forever[p] > t and (
            p == goal or p in later or any(q in later for q in near(p)))}
    return {p: NEVER if p in static else max((t for t in range(horizon) if p in alive[t]),
                                               default=-1) for p in cells}


@settings(max_examples=80)
@given(grids(max_size=7, density=0.2), st.data(), st.booleans())
def test_latest_times_are_the_brute_force_bound(grid, data, diagonal):
    cells = grid.free_cells()
    goal = data.draw(st.sampled_from(cells))
    holds = data.draw(st.dictionaries(st.sampled_from(cells), st.integers(0, 12), max_size=6))
    forever = {p: holds.get(p, NEVER) for p in cells}
    dense = np.full(grid.padded_free.size, NEVER, dtype=np.int64)
    for (r, c), t in forever.items():
        dense[(r + 1) * grid.padded_width + c + 1] = t
    out = np.full(grid.padded_free.size, 7, dtype=np.int64)  # filled over, whatever it held
    got = k.latest_times(grid.padded_free, grid.padded_width, dense, grid.cell_index(goal),
                         diagonal, out)
    want = brute_latest(grid, forever, goal, diagonal)
    assert {p: int(got[grid.cell_index(p)]) for p in cells} == want


@settings(max_examples=60)
@given(fleets(min_robots=2, max_robots=5), st.sampled_from(["stay", "vanish"]),
       st.integers(0, 1))
def test_pruning_from_the_first_expansion_finds_the_same_paths(scenario, at_goal, clearance):
    *others, robot = scenario.robots
    paths = exact_paths(scenario.grid, others)
    res = Reservations(paths, at_goal=at_goal, clearance=clearance,
                       blocked=[scenario.robots[0].start] if at_goal == "vanish" else ())
    outcomes = []
    default = spacetime.PRUNE_AFTER
    for prune_after in (0.0, 1e9):  # from the first expansion, and never
        spacetime.PRUNE_AFTER = prune_after
        try:
            found = spacetime_astar(scenario.grid, robot.start, robot.waypoints,
                                    dwell=robot.dwell, reservations=res)
            outcomes.append((found.cells, found.expansions))
        except NoPathError as exc:
            outcomes.append((str(exc), None))
        finally:
            spacetime.PRUNE_AFTER = default
    (pruned, pruned_work), (plain, plain_work) = outcomes
    assert pruned == plain
    if pruned_work is not None:
        assert pruned_work <= plain_work


def test_a_goal_cut_off_for_good_fails_after_little_work(monkeypatch):
    # two robots park at both ends of the corridor that holds the goal at t = 1, long before the
    # robot can get there; a third waits 100 steps far away, so the reservations last that long
    grid = GridMap.from_ascii("""
        ....................
        #######.#####.######
        #######.......######
        """)
    others = {"west": [(0, 7), (1, 7)], "east": [(0, 13), (1, 13)],
              "late": [(0, 0)] * 100 + [(0, 1)]}
    res = Reservations(others)
    work = []

    def search(*args):
        found = original(*args)
        work.append(found[1])
        return found

    original = k.search
    monkeypatch.setattr(k, "search", search)
    budget = spacetime.PRUNE_AFTER * grid.padded_free.size
    for prune_after in (spacetime.PRUNE_AFTER, 1e9):
        monkeypatch.setattr(spacetime, "PRUNE_AFTER", prune_after)
        with pytest.raises(NoPathError, match="no conflict-free path"):
            spacetime_astar(grid, (0, 19), [(2, 10)], reservations=res)
    pruned, plain = work
    assert pruned < budget + 40 < 1_000 < plain
