"""The fast parts of repair give what the plain ones gave: lazy fields are the full fields bit
for bit, reservations made in one go are the ones made path by path, and leaving out repair's
own final check changes nothing but the time."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import GridMap, RepairError, astar
from robotics.fleets import spacetime_kernels as k
from robotics.fleets.repair import Repair, repair_paths
from robotics.fleets.spacetime import Reservations
from robotics.planning.fields import LazyFields, padded_field
from robotics.testing import fleets, grids


@st.composite
def lazy_queries(draw: st.DrawFn) -> tuple[GridMap, list[int], list[tuple[int, int]], bool]:
    """A grid, a few sources (padded indices) and queries (source row, padded index) in any
    order, cells off the free ones included."""
    grid = draw(grids(max_size=12, density=0.35))
    free = [grid.cell_index(c) for c in grid.free_cells()]
    sources = draw(st.lists(st.sampled_from(free), min_size=1, max_size=3))
    queries = draw(st.lists(st.tuples(st.integers(0, len(sources) - 1),
                                      st.integers(0, grid.padded_free.size - 1)), max_size=40))
    return grid, sources, queries, draw(st.booleans())


@settings(max_examples=120)
@given(lazy_queries(), lazy_queries())
def test_lazy_fields_are_the_full_fields_bit_for_bit_also_on_a_reused_workspace(first, second):
    for grid, sources, queries, diagonal in (first, second, first):
        full = [padded_field(grid, s, diagonal=diagonal) for s in sources]
        with LazyFields(grid, np.array(sources), diagonal=diagonal) as fields:
            got = [fields.distance(row, v) for row, v in queries]
            assert np.array_equal(got, [full[row][v] for row, v in queries])
            # ... and, asked for everything at the end, the whole field
            for row in range(len(sources)):
                whole = [fields.distance(row, v) for v in range(grid.padded_free.size)]
                assert np.array_equal(whole, full[row])


def live_counts(res: Reservations) -> dict[int, int]:
    """The reservation table as key -> count, the keys whose count is not 0."""
    keys, counts = res._keys, res._counts
    used = (keys != k.EMPTY) & (counts != 0)
    return dict(zip(keys[used].tolist(), counts[used].tolist(), strict=True))


def independent_paths(scenario) -> dict[str, list[tuple[int, int]]]:
    paths = {}
    for robot in scenario.robots:
        cells, here = [robot.start], robot.start
        for w in robot.waypoints:
            cells += astar(scenario.grid, here, w).cells[1:]
            here = w
        paths[robot.name] = cells
    return paths


@settings(max_examples=80)
@given(fleets(min_robots=1, max_robots=6),
       st.sampled_from([("vertex",), ("vertex", "swap"), ("vertex", "swap", "following")]),
       st.integers(0, 1), st.sampled_from(["stay", "vanish"]))
def test_reservations_made_at_once_are_those_made_path_by_path(scenario, kinds, clearance,
                                                               at_goal):
    paths = independent_paths(scenario)
    at_once = Reservations(paths, kinds=kinds, clearance=clearance, at_goal=at_goal)
    one_by_one = Reservations(kinds=kinds, clearance=clearance, at_goal=at_goal)
    for name, cells in paths.items():
        one_by_one.add(name, cells)
    assert live_counts(at_once) == live_counts(one_by_one)
    assert at_once.static_from == one_by_one.static_from
    assert at_once._forever == one_by_one._forever
    # removing a path takes back exactly its keys
    name = sorted(paths)[0]
    at_once.remove(name)
    rest = Reservations({n: p for n, p in paths.items() if n != name}, kinds=kinds,
                        clearance=clearance, at_goal=at_goal)
    assert live_counts(at_once) == live_counts(rest)


@settings(max_examples=20)
@given(st.integers(0, 1), st.booleans(), st.integers(0, 2**16))
def test_paths_added_one_by_one_past_the_first_table_keep_it_half_free(clearance, following,
                                                                        seed):
    """`Reservations.add` reserves one path in one compiled call (`table_path`), making room
    first from a bound on its keys: hundreds of added paths outgrow the first table (1,024
    slots) many times, and the table stays at most half full with the fleet's counts."""
    rng = np.random.default_rng(seed)
    kinds = ("vertex", "swap", "following") if following else ("vertex", "swap")
    paths = {}
    for i in range(300):  # random walks of 1-12 steps, some waiting
        steps = rng.integers(-1, 2, size=(int(rng.integers(1, 13)), 2)) * rng.integers(0, 2, (1, 2))
        paths[f"r{i}"] = np.cumsum(steps, axis=0) + rng.integers(0, 40, size=2)
    one_by_one = Reservations(kinds=kinds, clearance=clearance)
    for name, cells in paths.items():
        one_by_one.add(name, cells)
        assert 2 * one_by_one._taken <= len(one_by_one._keys)
    assert len(one_by_one._keys) > 1024
    at_once = Reservations(paths, kinds=kinds, clearance=clearance)
    assert live_counts(one_by_one) == live_counts(at_once)
    for name in list(paths)[::3]:
        one_by_one.remove(name)
    rest = Reservations({n: p for i, (n, p) in enumerate(paths.items()) if i % 3},
                        kinds=kinds, clearance=clearance)
    assert live_counts(one_by_one) == live_counts(rest)


@settings(max_examples=40)
@given(fleets(min_robots=2, max_robots=6))
def test_repair_without_its_final_check_repairs_the_same(scenario):
    paths = independent_paths(scenario)
    options = {"kinds": ("vertex", "swap"), "clearance": 0, "at_goal": "stay",
               "diagonal": False}

    def outcome(verify: bool) -> Repair | str:
        try:
            return repair_paths(scenario.grid, scenario.robots, paths, verify=verify, **options)
        except RepairError as exc:
            return str(exc)

    assert outcome(True) == outcome(False)
