"""The paper's scenes and the random warehouse generator."""

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import ndimage

from robotics import OptionError, maps


def components(blocked: np.ndarray) -> int:
    """Number of 4-connected free regions (scipy's labelling, independent of our planners)."""
    return int(ndimage.label(~blocked)[1])


def test_paper_cell_reads_x_as_column_and_y_as_row():
    assert maps.paper_cell(27, 21) == (21, 27)
    assert maps.paper_cell(0, 5) == (5, 0)


def test_warehouse_contains_the_papers_cells_and_is_one_region():
    grid = maps.warehouse()
    for x, y in ((5, 4), (21, 19), (2, 7), (14, 19)):
        assert grid.is_free(maps.paper_cell(x, y)), (x, y)
    for cells in maps.PAPER_WAREHOUSE_ROUTES.values():
        assert all(grid.is_free(c) for c in cells)
    assert grid.blocked.sum() == 4 * 2 * 2 * 8  # four rows of two racks, 2 x 8 each
    assert components(grid.blocked) == 1


def test_warehouse_aisles_fit_two_robots_side_by_side():
    """Every free cell lies in a free 2x2 square: two robots can pass anywhere."""
    free = ~maps.warehouse().blocked
    squares = free[:-1, :-1] & free[1:, :-1] & free[:-1, 1:] & free[1:, 1:]
    covered = np.zeros_like(free)
    for dr in (0, 1):
        for dc in (0, 1):
            covered[dr:dr + squares.shape[0], dc:dc + squares.shape[1]] |= squares
    assert np.array_equal(covered, free)


def test_room_has_the_papers_corners_and_the_meeting_cells_beside_the_table():
    grid = maps.room()
    assert grid.shape == (22, 28)
    for x, y in ((0, 0), (12, 10), (27, 0), (0, 21), (12, 11), (27, 21)):
        assert grid.is_free(maps.paper_cell(x, y)), (x, y)
    table = np.argwhere(grid.blocked)
    centre = table.mean(axis=0)
    assert np.allclose(centre, [(grid.rows - 1) / 2, (grid.cols - 1) / 2])  # in the middle
    for meet in (maps.paper_cell(12, 10), maps.paper_cell(12, 11)):
        r, c = meet
        assert grid.blocked[r, c + 1], "a meeting cell touches the table"
    assert components(grid.blocked) == 1


@given(st.integers(1, 60), st.integers(1, 60), st.integers(0, 2**32 - 1))
def test_random_warehouse_is_seeded_and_fully_connected(rows, cols, seed):
    grid = maps.random_warehouse(rows, cols, seed=seed)
    assert grid.shape == (rows, cols)
    assert grid == maps.random_warehouse(rows, cols, seed=seed)
    assert components(grid.blocked) == 1
    assert not grid.blocked[:2].any() and not grid.blocked[-2:].any()  # border aisles
    assert not grid.blocked[:, :2].any() and not grid.blocked[:, -2:].any()


def test_random_warehouse_looks_like_a_warehouse_and_seeds_differ():
    a = maps.random_warehouse(100, 120, seed=1)
    b = maps.random_warehouse(100, 120, seed=2)
    assert a != b
    density = a.blocked.mean()
    assert 0.3 < density < 0.6
    # racks come in bands: a rack row is cut into many racks of at most 12 cells
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, a.blocked[2], 0])))[::2]
    assert len(runs) >= 5 and np.median(runs) >= 3 and runs.max() <= 12


def test_clutter_blocks_about_that_fraction_of_the_floor():
    clean = maps.random_warehouse(200, 200, seed=3)
    cluttered = maps.random_warehouse(200, 200, seed=3, clutter=0.1)
    assert (clean.blocked <= cluttered.blocked).all()
    extra = (cluttered.blocked & ~clean.blocked).sum() / (~clean.blocked).sum()
    assert 0.08 < extra < 0.12


@pytest.mark.parametrize("kwargs, words", [
    ({"rows": 0, "cols": 5}, "rows 0"),
    ({"rows": 5, "cols": 2.5}, "cols 2.5"),
    ({"rows": 5, "cols": 5, "clutter": 1.0}, "clutter 1.0"),
    ({"rows": 5, "cols": 5, "aisle": 0}, "aisle 0"),
])
def test_random_warehouse_rejects_bad_options(kwargs, words):
    with pytest.raises(OptionError, match=words):
        maps.random_warehouse(**kwargs)


def draw_scene(grid, routes) -> str:
    """A scene as docs/robotics.md draws it: exact paths as digits, '+' where two meet, starts
    A/B, goals a/b, waypoints '*'."""
    from robotics import astar

    marks: dict = {}
    for k, cells in enumerate(routes.values()):
        digit = str(k + 1)
        for a, b in zip(cells, cells[1:], strict=False):
            for c in astar(grid, a, b).cells:
                marks[c] = "+" if marks.get(c, digit) != digit else digit
    for k, cells in enumerate(routes.values()):
        marks[cells[0]], marks[cells[-1]] = "AB"[k], "ab"[k]
        for c in cells[1:-1]:
            marks[c] = "*"
    return grid.to_ascii(marks)


def test_the_scenes_in_the_docs_are_the_maps_and_their_exact_paths():
    text = (Path(__file__).resolve().parents[2] / "docs/robotics.md").read_text()
    pictures = re.findall(r"```text\n(.*?)\n```", text, re.S)
    assert draw_scene(maps.warehouse(), maps.PAPER_WAREHOUSE_ROUTES) in pictures
    assert draw_scene(maps.room(), maps.PAPER_ROOM_ROUTES) in pictures
    assert maps.random_warehouse(12, 40, seed=7).to_ascii() in pictures
