"""Exact distances to a space-time search's waypoints, searched only towards where it starts.

`ReverseDistances` is the heuristic of `robotics.fleets.spacetime` on 4-connected grids: one
reverse resumable A* per waypoint (`robotics.fleets.reverse_kernels`), each aimed at the cell
the robot sets out from towards it. A robot whose path is d cells long costs its heuristic
about d cells, where a breadth-first field costs the d^2 cells around the goal; the distances
are the same integers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robotics.fleets import reverse_kernels as k
from robotics.planning.grid import GridMap


class ReverseDistances:
    """Distances from padded ``sources[i]`` (searched towards padded ``towards[i]``); a context
    manager: on exit its record is reset (the cells touched only) and kept for the next
    search on this grid and thread. ``record`` is what compiled code passes to
    `robotics.fleets.reverse_kernels.distance`."""

    def __init__(self, grid: GridMap, sources: np.ndarray, towards: np.ndarray) -> None:
        self.grid = grid
        pool: dict[int, list[tuple[np.ndarray, ...]]] | None = getattr(grid._local, "reverse",
                                                                       None)
        if pool is None:
            pool = grid._local.reverse = {}
        self._free = pool.setdefault(len(sources), [])
        self.record: tuple[Any, ...] = (self._free.pop() if self._free
                                        else k.record(grid.padded_free.size, grid.padded_width,
                                                     len(sources)))
        k.start(self.record, grid.padded_width, np.asarray(sources, dtype=np.int64),
                np.asarray(towards, dtype=np.int64))

    def __enter__(self) -> ReverseDistances:
        return self

    def __exit__(self, *exc: object) -> None:
        k.reset(self.record, self.grid.padded_width)
        self._free.append(self.record)

    def distance(self, source: int, index: int) -> float:
        """The distance from ``sources[source]`` to padded index ``index``."""
        return float(k.distance(self.grid.padded_free, self.grid.padded_width, self.record,
                                source, index))
