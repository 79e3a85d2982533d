"""The paper's two scenes (a warehouse and a room with a table) and random warehouse-like maps.

The paper names cells ``grid(x, y)``. We read x as the column and y as the row, like MovingAI
files: ``paper_cell(x, y) == (y, x)``, row 0 at the top. So the room's ``grid(27, 21)`` is
column 27, row 21, and the room is 28 columns by 22 rows.
"""

from __future__ import annotations

import numpy as np

from robotics.errors import OptionError
from robotics.planning.grid import Cell, GridMap

WAREHOUSE_ROWS, WAREHOUSE_COLS = 22, 24
ROOM_ROWS, ROOM_COLS = 22, 28
_MAX_SIDE = 10_000


def paper_cell(x: int, y: int) -> Cell:
    """The paper's ``grid(x, y)`` as our ``(row, col)`` cell: x is the column, y the row."""
    return (y, x)


#: The paper's warehouse robots: start and goal (its Figure 7).
PAPER_WAREHOUSE_ROUTES: dict[str, list[Cell]] = {
    "robot1": [paper_cell(5, 4), paper_cell(21, 19)],
    "robot2": [paper_cell(2, 7), paper_cell(14, 19)],
}
#: The paper's room robots: start, meeting cell beside the table, final goal (its Figure 11).
PAPER_ROOM_ROUTES: dict[str, list[Cell]] = {
    "robot1": [paper_cell(0, 0), paper_cell(12, 10), paper_cell(27, 0)],
    "robot2": [paper_cell(0, 21), paper_cell(12, 11), paper_cell(27, 21)],
}


def warehouse() -> GridMap:
    """The paper's warehouse (its Figure 2): four rows of racks, two racks per row.

    22 rows x 24 columns. Racks are 2 cells deep and 8 long (columns 3-10 and 13-20, in
    rows 2-3, 6-7, 10-11 and 14-15); every aisle between them is at least 2 cells wide, so
    two robots fit side by side. Rows 16-21 are an open dock area.
    """
    blocked = np.zeros((WAREHOUSE_ROWS, WAREHOUSE_COLS), dtype=bool)
    for top in (2, 6, 10, 14):
        for left in (3, 13):
            blocked[top:top + 2, left:left + 8] = True
    return GridMap(blocked, name="paper-warehouse")


def room() -> GridMap:
    """The paper's room (its Figure 6): 22 rows x 28 columns with a table in the middle.

    The table covers rows 8-13, columns 13-14 (centred); the meeting cells grid(12, 10) and
    grid(12, 11) are the two cells beside its left edge.
    """
    blocked = np.zeros((ROOM_ROWS, ROOM_COLS), dtype=bool)
    blocked[8:14, 13:15] = True
    return GridMap(blocked, name="paper-room")


def _side(value: object, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not (
        1 <= int(value) <= _MAX_SIDE
    ):
        raise OptionError(f"{what} {value!r} is not allowed; allowed: an integer 1..{_MAX_SIDE}")
    return int(value)


def random_warehouse(rows: int, cols: int, seed: int = 0, *, aisle: int = 2, depth: int = 2,
                     clutter: float = 0.0) -> GridMap:
    """A seeded warehouse-like map: bands of racks ``depth`` deep between ``aisle``-wide aisles.

    Each band is cut into racks 3-12 cells long by cross aisles ``aisle`` or ``aisle + 1``
    wide, and a free border ``aisle`` wide runs round the map, so with ``clutter=0`` every
    free cell is reachable from every other. ``clutter`` blocks that fraction of the free
    cells at random (boxes left on the floor), which can cut the map apart.
    """
    rows, cols = _side(rows, "rows"), _side(cols, "cols")
    aisle, depth = _side(aisle, "aisle"), _side(depth, "depth")
    if not (isinstance(clutter, int | float) and 0 <= clutter < 1):
        raise OptionError(f"clutter {clutter!r} is not allowed; allowed: 0 <= clutter < 1")
    rng = np.random.default_rng(seed)
    blocked = np.zeros((rows, cols), dtype=bool)
    top = aisle
    while top + depth <= rows - aisle:
        left = aisle
        while left < cols - aisle:
            right = min(left + int(rng.integers(3, 13)), cols - aisle)
            blocked[top:top + depth, left:right] = True
            left = right + int(rng.integers(aisle, aisle + 2))
        top += depth + aisle
    if clutter > 0:
        blocked |= (rng.random((rows, cols)) < clutter) & ~blocked
    return GridMap(blocked, name=f"random-warehouse-{rows}x{cols}-seed{seed}")
