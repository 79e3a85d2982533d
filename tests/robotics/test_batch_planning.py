"""Planning a fleet in one compiled call: the same paths, expansions and counts as `astar` and
`plan_fleet` robot by robot; approximate planners are not batched."""

from __future__ import annotations

import contextlib
import re
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import approxkit as ak
from robotics import GridMap, InvalidCellError, NoPathError, OptionError, Robot, astar, maps
from robotics.errors import FleetError
from robotics.fleets import fleet
from robotics.fleets.assign import GAP
from robotics.fleets.fleet import plan_independent
from robotics.fleets.paths import PathLists
from robotics.planning.astar import NEIGHBOURS, WEIGHT, astar_batch, planner_is_exact, workspace
from tests.robotics.test_astar import grid_and_query, open_grid_and_queries


def one_by_one(grid, queries, diagonal):
    """What `astar` gives each query: (cells, expansions), or None without a path."""
    out = []
    for start, goal in queries:
        try:
            path = astar(grid, start, goal, diagonal=diagonal)
        except NoPathError:
            out.append(None)
        else:
            out.append((path.array.tolist(), path.expansions))
    return out


def batched(batch):
    return [(batch.cells[batch.offsets[q]:batch.offsets[q + 1]].tolist(), int(batch.expansions[q]))
            if batch.found[q] else None for q in range(len(batch.found))]


@settings(max_examples=40)
@given(open_grid_and_queries(), st.lists(grid_and_query(), max_size=1), st.booleans())
def test_a_batch_is_astar_query_by_query(case, unreachable, diagonal):
    grid, queries = case
    if unreachable:  # a small grid's query, often without a path
        grid, start, goal = unreachable[0]
        queries = [(start, goal), (goal, start), (start, start)]
    batch = astar_batch(grid, [s for s, _ in queries], [g for _, g in queries], diagonal=diagonal)
    assert batched(batch) == one_by_one(grid, queries, diagonal)
    assert batch.offsets[-1] == len(batch.cells)


def warehouse_queries(n=60, seed=4):
    grid = maps.random_warehouse(40, 40, seed=seed)
    free = grid.free_cells()
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(free), 2 * n, replace=False)
    return grid, [(free[pick[i]], free[pick[n + i]]) for i in range(n)]


@pytest.mark.parametrize(("diagonal", "ties"), [(True, "astar"), (False, "astar"), (False, "last")])
def test_a_full_heap_grows_and_the_batch_is_searched_again(diagonal, ties):
    grid, queries = warehouse_queries()
    starts, goals = [s for s, _ in queries], [g for _, g in queries]
    expected = batched(astar_batch(grid, starts, goals, diagonal=diagonal, ties=ties))
    workspace(grid).heap_capacity = 3  # as if the heap (or the bucket queue) had filled up
    assert batched(astar_batch(grid, starts, goals, diagonal=diagonal, ties=ties)) == expected
    assert workspace(grid).heap_capacity >= grid.padded_free.size
    if ties == "astar":
        assert expected == one_by_one(grid, queries, diagonal)


@settings(max_examples=30)
@given(open_grid_and_queries(), st.lists(grid_and_query(), max_size=1), st.booleans())
def test_every_integer_search_sets_the_cells_it_saw_back_to_unseen(case, unreachable, full):
    """`astar_kernels.astar_grid` and `astar_bucket` keep no generation in a cell's word: a
    search that ends (a path, none, or a full heap) leaves every word as the workspace made it,
    or the next search would take this one's cells as seen."""
    grid, queries = case
    if unreachable:  # a small grid's query, often without a path
        grid, start, goal = unreachable[0]
        queries = [(start, goal), (goal, start), (start, start)]
    ws = workspace(grid)
    starts, goals = [s for s, _ in queries], [g for _, g in queries]
    for ties in ("astar", "last"):
        if full:
            ws.heap_capacity = 3  # as if the heap (or the bucket queue) had filled up
        astar_batch(grid, starts, goals, ties=ties)
        assert np.array_equal(ws.words, ws.blank)
    for start, goal in queries:
        with contextlib.suppress(NoPathError):
            astar(grid, start, goal)
        assert np.array_equal(ws.words, ws.blank)


def test_the_generation_counter_wraps_within_a_batch():
    from robotics.planning.astar import _MAX_GEN

    grid, queries = warehouse_queries(n=8)
    expected = one_by_one(grid, queries, False)
    ws = workspace(grid)
    ws.gen = _MAX_GEN - 3  # the batch would pass the counter's end
    batch = astar_batch(grid, [s for s, _ in queries], [g for _, g in queries])
    assert batched(batch) == expected and ws.gen == len(queries)  # started afresh
    last = batched(astar_batch(grid, [s for s, _ in queries], [g for _, g in queries],
                               ties="last"))
    ws.gen = _MAX_GEN - 3
    assert batched(astar_batch(grid, [s for s, _ in queries], [g for _, g in queries],
                               ties="last")) == last


def test_a_batch_records_the_neighbour_counts_of_its_queries():
    grid, queries = warehouse_queries(n=20)
    with ak.use({}) as alone:
        for s, g in queries:
            astar(grid, s, g)
    with ak.use({}) as together:
        astar_batch(grid, [s for s, _ in queries], [g for _, g in queries])
    assert together.stats[NEIGHBOURS] == alone.stats[NEIGHBOURS]
    assert alone.stats[NEIGHBOURS].entries > 0


@given(st.lists(st.tuples(st.integers(-2, 5), st.integers(-2, 4)), max_size=8),
       st.sampled_from(["list", np.int64, np.int32]))
def test_a_batchs_cells_are_the_padded_indices_index_of_gives(cells, kind):
    """`astar_batch`'s cells (a list of pairs or an integer array), checked in one compiled
    pass: the indices `GridMap.index_of` gives them one by one, or its error for the first
    cell off the map or blocked."""
    from robotics.planning.astar import _indices

    grid = GridMap.from_ascii(".#..\n....\n#..#")
    given_cells = cells if kind == "list" else np.array(cells, dtype=kind).reshape(-1, 2)
    try:
        expected = [grid.index_of(c, f"start {q}") for q, c in enumerate(cells)]
    except InvalidCellError as error:
        with pytest.raises(InvalidCellError, match=re.escape(str(error))):
            _indices(grid, given_cells, "start")
    else:
        assert _indices(grid, given_cells, "start").tolist() == expected


def test_bad_batches_are_refused():
    grid, queries = warehouse_queries(n=2)
    with pytest.raises(OptionError, match="2 starts but 1 goals"):
        astar_batch(grid, [queries[0][0], queries[1][0]], [queries[0][1]])
    with pytest.raises(InvalidCellError, match=r"goal 1 \(99, 0\) is off the map"):
        astar_batch(grid, [queries[0][0], queries[1][0]], [queries[0][1], (99, 0)])
    with pytest.raises(OptionError, match="diagonal 1 is not allowed"):
        astar_batch(grid, [queries[0][0]], [queries[0][1]], diagonal=1)
    with pytest.raises(OptionError, match="ties 'first' is not allowed; allowed: astar, last"):
        astar_batch(grid, [queries[0][0]], [queries[0][1]], ties="first")
    wall = tuple(int(v) for v in np.argwhere(grid.blocked)[0])
    for bad, words in (((0, -1), "is off the map"), ((-1, 0), "is off the map"),
                       ((0, grid.cols), "is off the map"), (wall, "is blocked"),
                       ((0.5, 1), "is not a \\(row, col\\) pair of integers"),
                       ((True, 1), "is not a \\(row, col\\) pair of integers")):
        with pytest.raises(InvalidCellError, match=f"start 1 {re.escape(str(bad))} {words}"):
            astar_batch(grid, [queries[0][0], bad], [queries[0][1], queries[1][1]])
    as_array = astar_batch(grid, np.array([s for s, _ in queries]), [g for _, g in queries])
    assert batched(as_array) == one_by_one(grid, queries, False)
    empty = astar_batch(grid, [], [])
    assert empty.cells.shape == (0, 2) and empty.offsets.tolist() == [0]


@pytest.mark.parametrize(("config", "exact"), [
    ({}, True), ({NEIGHBOURS: "modulo:0.5"}, False), ({WEIGHT: "value:1.5"}, False),
    ({GAP: "value:0.01"}, True),
])
def test_the_planner_is_exact_unless_its_own_sites_are_approximated(config, exact):
    with ak.use(config):
        assert planner_is_exact() is exact


def fleet_robots(n, seed, waypoints=1, dwell=0):
    grid = maps.random_warehouse(40, 40, seed=seed)
    free = grid.free_cells()
    pick = np.random.default_rng(seed).choice(len(free), n * (1 + waypoints), replace=False)
    return grid, [Robot(f"r{i:02d}", free[pick[i]],
                        tuple(free[pick[n + i * waypoints + w]] for w in range(waypoints)),
                        dwell=dwell) for i in range(n)]


@pytest.mark.parametrize(("waypoints", "dwell", "config"), [
    (1, 0, None), (3, 2, None), (2, 1, ak.Config({NEIGHBOURS: "modulo:0.5"})),
    (1, 0, ak.Config({WEIGHT: "value:2.0"})),
])
@pytest.mark.parametrize("diagonal", [False, True])
def test_a_fleet_planned_in_one_call_is_the_fleet_planned_robot_by_robot(
        monkeypatch, waypoints, dwell, config, diagonal):
    grid, robots = fleet_robots(fleet.BATCH_MIN + 4, seed=waypoints + dwell, waypoints=waypoints,
                                dwell=dwell)
    together = plan_independent(grid, robots, config=config, diagonal=diagonal, replace_lost=True)
    monkeypatch.setattr(fleet, "BATCH_MIN", 10**9)
    alone = plan_independent(grid, robots, config=config, diagonal=diagonal, replace_lost=True)
    assert together.paths == alone.paths and together.expansions == alone.expansions
    assert together.lost == alone.lost
    assert (together.timed is not None) == (config is None)  # only the exact planner is batched
    if together.timed is not None:
        assert PathLists(together.timed) == together.paths


@pytest.mark.parametrize("n", [5, fleet.BATCH_MIN + 4])  # robot by robot, in one call
def test_a_known_path_is_taken_only_for_its_own_robot_from_its_start_to_its_goal(n):
    """Known paths replace searches only where they are what the search gives: another
    robot's path, a path from a multi-waypoint robot's start to its goal, or any path under an
    approximate planner is ignored (the plan is the one planned without them)."""
    grid, robots = fleet_robots(n, seed=6)
    _, two_legs = fleet_robots(n, seed=6, waypoints=2)
    mine = astar_batch(grid, [r.start for r in robots], [r.goal for r in robots])
    half = astar_batch(grid, [r.start for r in robots], [r.goal if i % 2 else r.start
                                                          for i, r in enumerate(robots)])
    others = astar_batch(grid, [r.start for r in robots[1:] + robots[:1]],
                         [r.goal for r in robots[1:] + robots[:1]])
    legs = astar_batch(grid, [r.start for r in two_legs], [r.goal for r in two_legs])
    approximate = ak.Config({NEIGHBOURS: "modulo:0.5"})

    def searches(robots, config=None, known=None):
        with mock.patch.object(fleet, "astar_batch", wraps=fleet.astar_batch) as batch, \
                mock.patch.object(fleet, "astar", wraps=fleet.astar) as one:
            got = plan_independent(grid, robots, config=config, known=known, replace_lost=True)
        fresh = plan_independent(grid, robots, config=config, replace_lost=True)
        assert got.paths == fresh.paths and got.expansions == fresh.expansions
        return sum(len(c.args[1]) for c in batch.call_args_list) + one.call_count

    assert searches(robots, known=mine) == 0
    assert searches(robots, known=half) == (n + 1) // 2  # the others' paths end at their start
    assert searches(robots, known=others) == n
    assert searches(two_legs, known=legs) == 2 * n
    with pytest.raises(FleetError, match=f"{n - 1} known paths for {n} robots"):
        plan_independent(grid, robots, known=astar_batch(grid, [r.start for r in robots[1:]],
                                                         [r.goal for r in robots[1:]]))
    assert searches(robots, config=approximate, known=mine) >= n  # (+ lost paths replanned)


def test_known_paths_are_taken_for_one_leg_robots_among_robots_with_more():
    """In a fleet of one-leg and two-leg robots the one-leg robots' known paths are taken and
    the rest searched: the plan (paths joined with their dwell, expansions per robot) is the
    one planned without them."""
    _, one = fleet_robots(fleet.BATCH_MIN, seed=8)
    grid, two = fleet_robots(fleet.BATCH_MIN, seed=8, waypoints=2, dwell=1)
    robots = [one[i] if i % 3 else two[i] for i in range(fleet.BATCH_MIN)]
    known = astar_batch(grid, [r.start for r in robots], [r.goal for r in robots])
    with mock.patch.object(fleet, "astar_batch", wraps=fleet.astar_batch) as batch:
        got = plan_independent(grid, robots, known=known)
    fresh = plan_independent(grid, robots)
    assert got.paths == fresh.paths and got.expansions == fresh.expansions
    assert len(batch.call_args.args[1]) == 2 * sum(len(r.waypoints) == 2 for r in robots)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.booleans())
def test_robots_ends_given_as_arrays_plan_as_the_robots_themselves(seed, known):
    """``ends`` (the starts and goals `robotics.plan_tasks` has as arrays) give the plan read
    from the robots; ends of another shape are refused."""
    grid, robots = fleet_robots(fleet.BATCH_MIN + seed % 5, seed=seed)
    starts = np.array([r.start for r in robots])
    goals = np.array([r.goal for r in robots])
    paths = astar_batch(grid, starts, goals, ties="last") if known else None
    got = plan_independent(grid, robots, known=paths, ties="last", ends=(starts, goals))
    fresh = plan_independent(grid, robots, ties="last")
    assert got.paths == fresh.paths and got.expansions == fresh.expansions
    with pytest.raises(FleetError, match=r"ends of shapes \(\d+, 2\) and \(\d+, 2\) for \d+ "
                                         r"robots; expected \(robots, 2\) each"):
        plan_independent(grid, robots, ties="last", ends=(starts, goals[1:]))


def test_a_robot_without_a_path_is_named_in_a_batch():
    blocked = np.zeros((20, 20), dtype=bool)
    blocked[9:12, 9:12] = True
    blocked[10, 10] = False  # a free cell walled in
    robots = [Robot(f"r{i:02d}", (0, i), ((19, i), (18, i))) for i in range(fleet.BATCH_MIN)]
    robots[5] = Robot("r05", (0, 5), ((19, 5), (10, 10)))
    with pytest.raises(NoPathError, match=r"^robot 'r05': no path from \(19, 5\) to \(10, 10\) "
                                          "on the 20x20 map$"):
        plan_independent(GridMap(blocked), robots)


def test_in_an_observed_run_a_batch_is_timed_as_astar_is():
    """hotspots' instrumented run (a `Run` subclass under an all-exact config) times both
    through `Run.call`; a plain all-exact run calls them directly."""
    from approxkit.runtime import CURRENT, Run

    seen = []

    class Timed(Run):
        __slots__ = ()

        def call(self, site_id, fn, /, *args, **kwargs):
            seen.append(site_id)
            return fn(*args, **kwargs)

    grid, queries = warehouse_queries(n=3)
    starts, goals = [s for s, _ in queries], [g for _, g in queries]
    with ak.use({}):
        astar(grid, *queries[0])
        astar_batch(grid, starts, goals)
    assert seen == []
    token = CURRENT.set(Timed(ak.Config({})))
    try:
        astar(grid, *queries[0])
        astar_batch(grid, starts, goals)
    finally:
        CURRENT.reset(token)
    assert len(seen) == 2 and seen[0] == seen[1] == astar.__approxkit_function__
