"""A fleet's timed paths in one flat array: what the compiled stages hand to each other.

`TimedPaths` is a read-only mapping of robot name -> (steps, 2) int64 array (row, col per time
step from t = 0), like the mappings `robotics.find_conflicts` takes, but stored as one array
of cells and the offsets where each robot's path starts. A planner that produces all paths
in one compiled call, the conflict search and the reservations of repair then pass them on
without a Python loop over robots, and a few replaced paths cost a copy, not a conversion.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from itertools import chain

import numpy as np

from robotics.errors import FleetError
from robotics.planning.grid import Cell


class TimedPaths(Mapping[str, np.ndarray]):
    """Robot ``names[i]``'s path is ``cells[offsets[i]:offsets[i + 1]]`` (at least one cell)."""

    __slots__ = ("names", "cells", "offsets", "_index", "_sorted")

    def __init__(self, names: Sequence[str], cells: np.ndarray, offsets: np.ndarray) -> None:
        self.names = tuple(names)
        self.cells = np.ascontiguousarray(cells, dtype=np.int64).reshape(-1, 2)
        self.offsets = np.ascontiguousarray(offsets, dtype=np.int64)
        self._index = {name: i for i, name in enumerate(self.names)}
        self._sorted: bool | None = None  # whether the names are sorted (`by_name`), once asked
        for name in self.names:
            if not isinstance(name, str):
                raise FleetError(f"robot name {name!r} is not allowed; allowed: a string")
        if len(self._index) < len(self.names):
            raise FleetError("two paths have one robot name; names must be unique")
        off = self.offsets
        if (off.shape != (len(self.names) + 1,) or off[0] != 0 or off[-1] != len(self.cells)
                or (len(off) > 1 and not (np.diff(off) > 0).all())):
            raise FleetError(f"offsets {off.tolist()[:8]} do not split {len(self.cells)} cells "
                             f"into {len(self.names)} non-empty paths")

    @classmethod
    def of(cls, paths: Mapping[str, Sequence[Cell] | np.ndarray]) -> TimedPaths:
        """The paths of a mapping, validated (a `FleetError` names the robot whose name or path
        is not allowed), in the order of the names; a `TimedPaths` is taken as it is."""
        if isinstance(paths, TimedPaths):
            return paths
        if isinstance(paths, PathLists):
            return paths.timed()
        if not isinstance(paths, Mapping):
            raise FleetError(f"paths {paths!r} are not a mapping of robot name to cells")
        for name in paths:
            if not isinstance(name, str):
                raise FleetError(f"robot name {name!r} is not allowed; allowed: a string")
        names = sorted(paths)
        arrays = [_as_array(name, paths[name]) for name in names]
        lengths = np.array([len(a) for a in arrays], dtype=np.int64)
        cells = np.concatenate(arrays) if arrays else np.zeros((0, 2), dtype=np.int64)
        return cls(names, cells, np.concatenate([[0], np.cumsum(lengths)]))

    def __getitem__(self, name: str) -> np.ndarray:
        i = self._index[name]
        return self.cells[self.offsets[i]:self.offsets[i + 1]]

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    @property
    def lengths(self) -> np.ndarray:
        """The number of cells of each path, in the order of `names`."""
        return np.diff(self.offsets)

    @property
    def positions(self) -> Mapping[str, int]:
        """Robot name -> its place i in ``names`` (its path: ``offsets[i]:offsets[i + 1]``)."""
        return self._index

    def by_name(self) -> TimedPaths:
        """The same paths with the names sorted (itself when they are: asked once per set of
        names, which `replaced` copies share, so detection and verification of one fleet's
        paths look once)."""
        if self._sorted is None:
            self._sorted = all(a < b for a, b in zip(self.names, self.names[1:], strict=False))
        if self._sorted:
            return self
        order = np.array(sorted(range(len(self.names)), key=self.names.__getitem__),
                         dtype=np.int64)
        lengths = self.lengths[order]
        starts = np.repeat(self.offsets[order], lengths)
        within = np.arange(len(self.cells)) - np.repeat(np.cumsum(lengths) - lengths, lengths)
        return TimedPaths([self.names[i] for i in order], self.cells[starts + within],
                          np.concatenate([[0], np.cumsum(lengths)]))

    def replaced(self, new: Mapping[str, Sequence[Cell] | np.ndarray]) -> TimedPaths:
        """These paths with the robots of ``new`` (known names) given those paths instead:
        the runs of paths between the replaced ones are copied whole (one copy each, not robot
        by robot) and nothing is validated again but the new paths."""
        arrays = {}
        for name, path in new.items():
            if name not in self._index:
                raise FleetError(f"robot {name!r} has no path to replace")
            arrays[self._index[name]] = _as_array(name, path)
        bounds = self.offsets.tolist()
        parts, lengths, start = [], self.lengths, 0
        if arrays:
            lengths = lengths.copy()
        for i in sorted(arrays):
            parts += [self.cells[bounds[start]:bounds[i]], arrays[i]]
            lengths[i] = len(arrays[i])
            start = i + 1
        parts.append(self.cells[bounds[start]:])
        out = TimedPaths.__new__(TimedPaths)  # the same names: their checks and index stand
        out.names, out._index, out._sorted = self.names, self._index, self._sorted
        out.cells = np.concatenate(parts) if len(parts) > 1 else self.cells
        out.offsets = np.concatenate([[0], np.cumsum(lengths)])
        return out


class PathLists(Mapping[str, list[Cell]]):
    """Robot name -> its path as a list of ``(row, col)`` tuples (`robotics.FleetPlan.paths`'
    form), each list made from a `TimedPaths` when it is first read: a fleet planned in one
    compiled call and handed on flat (conflicts, reservations, verification) is never turned
    into tuples cell by cell (about 0.1 us a cell, and the garbage collections the tuples cause)
    unless someone reads its paths. Paths in ``changed`` (a few replanned robots) replace the
    flat ones. Equal to any mapping of the same names to the same lists."""

    __slots__ = ("_flat", "_changed", "_made", "_timed")

    def __init__(self, flat: TimedPaths, changed: Mapping[str, list[Cell]] | None = None) -> None:
        self._flat = flat
        self._changed = dict(changed or {})
        for name in self._changed:
            if name not in flat._index:
                raise FleetError(f"robot {name!r} has no path to replace")
        self._made: dict[str, list[Cell]] = {}
        self._timed: TimedPaths | None = None if self._changed else flat

    def __getitem__(self, name: str) -> list[Cell]:
        path = self._changed.get(name) or self._made.get(name)
        if path is None:
            arr = self._flat[name]
            path = self._made[name] = list(zip(arr[:, 0].tolist(), arr[:, 1].tolist(),
                                               strict=True))
        return path

    def __contains__(self, name: object) -> bool:
        return name in self._flat._index

    def __iter__(self) -> Iterator[str]:
        return iter(self._flat.names)

    def __len__(self) -> int:
        return len(self._flat)

    def __repr__(self) -> str:
        return repr(dict(self.items()))

    def replaced(self, new: Mapping[str, list[Cell]]) -> PathLists:
        """These paths with the robots of ``new`` (known names) given those instead."""
        return PathLists(self._flat, {**self._changed, **new}) if new else self

    def steps(self) -> dict[str, int]:
        """Each robot's number of steps (cells - 1), without making its list."""
        out = dict(zip(self._flat.names, (self._flat.lengths - 1).tolist(), strict=True))
        out.update((name, len(path) - 1) for name, path in self._changed.items())
        return out

    def timed(self) -> TimedPaths:
        """The same paths flat (the replaced ones copied in once)."""
        if self._timed is None:
            self._timed = self._flat.replaced(self._changed)
        return self._timed


def path_steps(paths: Mapping[str, Sequence[Cell]]) -> dict[str, int]:
    """Each robot's number of steps (cells - 1); a `PathLists` says without making its lists."""
    if isinstance(paths, PathLists):
        return paths.steps()
    return {name: len(path) - 1 for name, path in paths.items()}


def replaced_paths(paths: Mapping[str, list[Cell]],
                   new: Mapping[str, list[Cell]]) -> Mapping[str, list[Cell]]:
    """``paths`` with the robots of ``new`` given those instead: a copy (a `PathLists` stays
    one, its flat paths shared, not converted)."""
    return paths.replaced(new) if isinstance(paths, PathLists) else {**paths, **new}


def _as_array(name: str, path: Sequence[Cell] | np.ndarray) -> np.ndarray:
    """A path as an int64 array of shape (steps, 2), or `FleetError` naming the robot."""
    if isinstance(path, np.ndarray):
        arr = path
        if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.integer):
            raise FleetError(
                f"path of robot {name!r} is an array of shape {arr.shape} and dtype {arr.dtype}; "
                "expected integers of shape (steps, 2)"
            )
        arr = arr.astype(np.int64, copy=False)
    else:
        try:
            flat = np.fromiter(chain.from_iterable(path), dtype=np.float64)
        except (TypeError, ValueError):
            raise FleetError(
                f"path of robot {name!r} is not a sequence of (row, col) cells"
            ) from None
        if flat.size != 2 * len(path) or not np.array_equal(flat, np.floor(flat)):
            raise FleetError(
                f"path of robot {name!r} is not a sequence of (row, col) pairs of integers"
            )
        arr = flat.astype(np.int64).reshape(-1, 2)
    if arr.shape[0] == 0:
        raise FleetError(f"path of robot {name!r} is empty; expected at least its start cell")
    return arr
