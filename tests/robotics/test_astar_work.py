"""The counts docs/robotics.md quotes for the two planners on the first 200 queries of the real
MovingAI scenario files: how much each expands, and what perforating each loop site loses.
They are deterministic (no timing), so a change to the planners that moves them fails here
and the page is updated with it."""

import statistics

import pytest

import approxkit as ak
from robotics import GridMap, NoPathError, astar, load_scen
from robotics.planning.astar import NEIGHBOURS, OPEN_SCAN
from tests.robotics.movingai_data import need_data

ENDORSE = "robotics.astar.astar:endorse"
SCENES = {"warehouse-10-20-10-2-1": "warehouse-10-20-10-2-1-random-1",
          "random-32-32-20": "random-32-32-20-random-1"}


def first_200(name: str):
    data = need_data()
    grid = GridMap.load_movingai(data / f"maps/{name}.map")
    return grid, [(s, g) for s, g, _ in load_scen(data / f"scen/{SCENES[name]}.scen")[:200]]


@pytest.mark.parametrize(("name", "tuned", "textbook"),
                         [("warehouse-10-20-10-2-1", 1.00, 5.37), ("random-32-32-20", 1.31, 2.96)])
def test_median_expansions_per_path_cell_of_each_planner(name, tuned, textbook):
    grid, queries = first_200(name)
    for variant, expected in (("tuned", tuned), ("textbook", textbook)):
        work = [(p := astar(grid, s, g, variant=variant)).expansions / len(p.cells)
                for s, g in queries]
        assert round(statistics.median(work), 2) == expected, variant


@pytest.mark.parametrize(("site", "level", "lost", "longer"), [
    (NEIGHBOURS, "modulo:0.2", 0, 0),  # floor(m * 0.2) = 0 for m <= 4 moves: skips nothing
    (NEIGHBOURS, "modulo:0.5", 143, None),
    (NEIGHBOURS, "modulo:0.75", 192, None),
    (OPEN_SCAN, "modulo:0.75", 0, 5),
    (OPEN_SCAN, "modulo:0.88", 0, 12),
    (OPEN_SCAN, "modulo:0.75:global", 0, 18),
    (OPEN_SCAN, "modulo:0.88:global", 0, 34),
])
def test_what_perforating_the_textbook_planner_loses_on_the_warehouse(site, level, lost, longer):
    grid, queries = first_200("warehouse-10-20-10-2-1")
    exact = [astar(grid, s, g, variant="textbook").cost for s, g in queries]
    costs = []
    with ak.use({site: level}) as run:
        for s, g in queries:
            try:
                costs.append(astar(grid, s, g, variant="textbook").cost)
            except NoPathError:
                costs.append(None)
    assert costs.count(None) == lost
    if longer is not None:
        assert sum(c is not None and c > e for c, e in zip(costs, exact, strict=True)) == longer
    assert all(c is None or c >= e for c, e in zip(costs, exact, strict=True))
    assert run.stats[ENDORSE].fallbacks == 0
