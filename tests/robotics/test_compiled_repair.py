"""The compiled targeted repair (`robotics.fleets.repair_kernels.targeted`) repairs exactly as
the Python loop over `Reservations` and `spacetime_astar` does: the same robots replanned in
the same order, the same paths, the same expansions, the same fallbacks."""

from __future__ import annotations

from unittest import mock

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import FleetError, GridMap, RepairError, Robot
from robotics.fleets import repair, repair_kernels, spacetime
from robotics.fleets import spacetime_kernels as k
from robotics.fleets.conflicts import find_conflicts
from robotics.fleets.paths import TimedPaths
from robotics.fleets.repair import Repair, _targeted_compiled, repair_paths
from robotics.testing import fleets, grids

from .test_lazy_repair import independent_paths

KINDS = [("vertex",), ("vertex", "swap"), ("vertex", "swap", "following")]


def repaired(scenario, paths, timed: bool, kinds, at_goal) -> Repair | str:
    """repair_paths of ``paths``; ``timed``: handed them flat too (the compiled loop)."""
    try:
        return repair_paths(scenario.grid, scenario.robots, paths, kinds=kinds, clearance=0,
                            at_goal=at_goal, diagonal=False,
                            timed=TimedPaths.of(paths) if timed else None)
    except RepairError as exc:
        return str(exc)


def same(a: Repair | str, b: Repair | str) -> None:
    assert type(a) is type(b)
    assert a == b  # paths, conflicts, robots replanned (in order), strategy, expansions
    if isinstance(a, Repair) and a.strategy == "targeted":
        assert isinstance(b, Repair) and a.timed is not None
        assert {n: a.timed[n].tolist() for n in a.timed} == {
            n: [list(c) for c in p] for n, p in b.paths.items()}


@settings(max_examples=200, deadline=None)
@given(fleets(min_robots=2, max_robots=9, max_waypoints=1,
              grid=None), st.sampled_from(KINDS), st.sampled_from(["stay", "vanish"]))
def test_the_compiled_loop_repairs_as_the_python_loop(scenario, kinds, at_goal):
    paths = independent_paths(scenario)
    same(repaired(scenario, paths, True, kinds, at_goal),
         repaired(scenario, paths, False, kinds, at_goal))
    # the compiled loop ran (one goal each, 4-connected, no clearance) and left its array clean
    conflicts = find_conflicts(paths, kinds=kinds, at_goal=at_goal)
    if conflicts:
        by_name = {r.name: r for r in scenario.robots}
        assert _targeted_compiled(scenario.grid, conflicts, by_name, TimedPaths.of(paths), {},
                                  [], kinds, at_goal) is not None
    assert (spacetime.clean_forever(scenario.grid) == k.NEVER).all()


@settings(max_examples=60, deadline=None)
@given(fleets(min_robots=2, max_robots=8, max_waypoints=1), st.sampled_from(KINDS))
def test_searches_that_outgrow_their_room_repair_the_same(scenario, kinds):
    """With room for 16 nodes every search of the compiled loop grows its room (and goes on
    where it stopped): the same repairs as with the usual room."""
    paths = independent_paths(scenario)
    usual = repaired(scenario, paths, True, kinds, "stay")
    with mock.patch.object(spacetime, "ROOM", 16):
        same(repaired(scenario, paths, True, kinds, "stay"), usual)


def test_robots_with_stops_are_repaired_by_the_python_loop():
    grid = GridMap(np.zeros((1, 5), dtype=bool))
    robots = [Robot("a", (0, 0), ((0, 2), (0, 4))), Robot("b", (0, 4), ((0, 0),))]
    paths = independent_paths(type("S", (), {"grid": grid, "robots": robots})())
    conflicts = find_conflicts(paths)
    assert conflicts
    assert _targeted_compiled(grid, conflicts, {r.name: r for r in robots},
                              TimedPaths.of(paths), {}, [], ("vertex", "swap"), "stay") is None


def test_paths_that_end_on_one_cell_are_left_to_the_python_loop():
    """Two paths ending on one cell hold it twice: the compiled loop does not repair them
    (returns `UNSUPPORTED`, its array as clean as before) and repair gives the Python loop's."""
    grid = GridMap(np.zeros((4, 4), dtype=bool))
    robots = [Robot("a", (0, 0), ((0, 2),)), Robot("b", (2, 2), ((3, 3),))]
    paths = {"a": [(0, 0), (0, 1), (0, 2)], "b": [(2, 2), (1, 2), (0, 2)]}
    flat = TimedPaths.of(paths)
    forever = spacetime.clean_forever(grid)
    left, *_ = repair_kernels.targeted(
        flat.cells, flat.offsets, np.arange(2), np.zeros(2, dtype=np.int64),
        np.zeros(2, dtype=np.int64), np.array([[0, 1]]), np.full(1024, k.EMPTY),
        np.zeros(1024, dtype=np.int32), grid.padded_free, grid.padded_width, forever, True,
        True, False, (spacetime.no_lazy_record(), spacetime._NO_REVERSE()),
        spacetime.search_room(grid), 1000, k.MAX_TIME)
    assert left == repair_kernels.UNSUPPORTED
    assert (forever == k.NEVER).all()
    scenario = type("S", (), {"grid": grid, "robots": robots})()
    same(repaired(scenario, paths, True, ("vertex", "swap"), "stay"),
         repaired(scenario, paths, False, ("vertex", "swap"), "stay"))


@settings(max_examples=60)
@given(st.integers(0, 2**16), st.integers(1, 3000))
def test_a_table_made_roomier_keeps_its_counts_and_is_half_free(seed, new):
    rng = np.random.default_rng(seed)
    keys, counts = np.full(1024, k.EMPTY), np.zeros(1024, dtype=np.int32)
    drawn = rng.integers(0, 1 << 40, size=int(rng.integers(0, 500)))
    taken = k.table_add(keys, counts, drawn, 1)
    taken += k.table_add(keys, counts, drawn[::2], -1)  # some counts back to 0
    grown_keys, grown_counts, grown_taken = repair_kernels._room_for(keys, counts, taken, new)
    assert 2 * (grown_taken + new) <= grown_keys.size

    def live(a, b):
        used = (a != k.EMPTY) & (b > 0)
        return dict(zip(a[used].tolist(), b[used].tolist(), strict=True))

    assert live(grown_keys, grown_counts) == live(keys, counts)
    assert all(k.table_count(grown_keys, grown_counts, key) == count
               for key, count in live(keys, counts).items())
    if grown_keys is not keys:
        assert grown_taken == len(live(keys, counts))


@settings(max_examples=30, deadline=None)
@given(grids(max_size=10, density=0.2), st.data())
def test_crowded_fleets_repair_the_same(grid, data):
    """Many robots on a small map: robots that cannot be replanned around the others, the
    others tried in order, and the prioritised fallbacks after the compiled loop."""
    scenario = data.draw(fleets(grid=grid, min_robots=4, max_robots=14, max_waypoints=1))
    paths = independent_paths(scenario)
    for kinds in KINDS[1:]:
        same(repaired(scenario, paths, True, kinds, "stay"),
             repaired(scenario, paths, False, kinds, "stay"))


@settings(max_examples=60, deadline=None)
@given(fleets(min_robots=2, max_robots=9, max_waypoints=1), st.sampled_from(KINDS))
def test_the_reused_tables_are_left_empty(scenario, kinds):
    """The compiled loop reuses its reservation table from repair to repair (`_clean_table`)
    and empties it at the end: every table kept is empty, so a second repair is the first."""
    paths = independent_paths(scenario)
    first = repaired(scenario, paths, True, kinds, "stay")
    for keys, counts in getattr(repair._TABLES, "by_size", {}).values():
        assert (keys == k.EMPTY).all() and (counts == 0).all()
    same(repaired(scenario, paths, True, kinds, "stay"), first)


@settings(max_examples=60, deadline=None)
@given(fleets(min_robots=2, max_robots=8, max_waypoints=1), st.integers(0, 3))
def test_paths_too_long_for_the_table_are_refused_alike(scenario, over):
    """With the table's time limit just above (or at) the fleet's longest path, a longer
    replanned path (or the fleet itself) is refused with the `FleetError` the Python loop's
    `Reservations` gives."""
    paths = independent_paths(scenario)
    limit = max(map(len, paths.values())) + over

    def outcome(timed: bool) -> Repair | str:
        try:
            return repaired(scenario, paths, timed, ("vertex", "swap"), "stay")
        except FleetError as exc:
            return f"FleetError: {exc}"

    with mock.patch.object(k, "MAX_TIME", limit):
        compiled, python = outcome(True), outcome(False)
    same(compiled, python)


@settings(max_examples=60, deadline=None)
@given(fleets(min_robots=3, max_robots=9, max_waypoints=1), st.randoms(use_true_random=False))
def test_paths_handed_over_in_any_order_of_the_names_repair_the_same(scenario, rnd):
    """Ties go to the smaller name whatever order the flat paths come in."""
    paths = independent_paths(scenario)
    names = list(paths)
    rnd.shuffle(names)
    sorted_flat = TimedPaths.of(paths)
    shuffled = TimedPaths(names, np.concatenate([sorted_flat[n] for n in names]),
                          np.concatenate([[0], np.cumsum([len(paths[n]) for n in names])]))
    try:
        got: Repair | str = repair_paths(scenario.grid, scenario.robots, paths,
                                         kinds=("vertex", "swap"), clearance=0, at_goal="stay",
                                         diagonal=False, timed=shuffled)
    except RepairError as exc:
        got = str(exc)
    same(got, repaired(scenario, paths, False, ("vertex", "swap"), "stay"))
