"""Grid maps: a boolean `blocked` array, ASCII in and out, MovingAI `.map` and `.scen` readers.

Cells are ``(row, col)`` with row 0 at the top, like numpy indexing. MovingAI files use
x = column, y = row, (0, 0) top left; the readers convert, so ``grid.blocked[row, col]``.
"""

from __future__ import annotations

import math
import textwrap
import threading
from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from itertools import chain
from os import PathLike
from pathlib import Path as FilePath
from typing import NamedTuple

import numpy as np

from robotics.errors import InvalidCellError, MapFormatError

Cell = tuple[int, int]

FREE_CHARS = frozenset(".G")
BLOCKED_CHARS = frozenset("@OTSW")
ASCII_FREE = frozenset(".G")
ASCII_BLOCKED = frozenset("#@OTSW")


class Query(NamedTuple):
    """One scenario query: start and goal cells and the file's stated optimal length."""

    start: Cell
    goal: Cell
    optimal_length: float


class GridMap:
    """A 2-D occupancy grid: ``blocked[row, col]`` is True for racks, walls and tables.

    The array is copied and made read-only, so derived data (the padded free mask the
    compiled planners use) can be cached on the map safely.
    """

    def __init__(self, blocked: np.ndarray | Iterable[Iterable[bool]], name: str = "") -> None:
        arr = _as_blocked(blocked)
        if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
            raise InvalidCellError(
                f"a grid needs a non-empty 2-D array of booleans, got shape {arr.shape}"
            )
        arr.setflags(write=False)
        self.blocked: np.ndarray = arr
        self.name = name
        self._local = threading.local()  # per-thread scratch space for the compiled planners

    def __reduce__(self) -> tuple[type[GridMap], tuple[np.ndarray, str]]:
        """Pickle (for worker processes, Dask) as the array and the name; caches are rebuilt."""
        return (GridMap, (self.blocked, self.name))

    # --- shape and cells -------------------------------------------------------------------
    @property
    def rows(self) -> int:
        return int(self.blocked.shape[0])

    @property
    def cols(self) -> int:
        return int(self.blocked.shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        return (self.rows, self.cols)

    def in_bounds(self, cell: Cell) -> bool:
        r, c = cell
        return 0 <= r < self.rows and 0 <= c < self.cols

    def is_free(self, cell: Cell) -> bool:
        """True when ``cell`` is on the map and not blocked."""
        return self.in_bounds(cell) and not self.blocked[cell[0], cell[1]]

    def free_cells(self) -> list[Cell]:
        """All free cells in row-major order."""
        return [(int(r), int(c)) for r, c in np.argwhere(~self.blocked)]

    def check_cell(self, cell: object, what: str = "cell") -> Cell:
        """Return ``cell`` as a ``(row, col)`` tuple of ints, or raise `InvalidCellError`.

        The error names the cell, says whether it is malformed, off the map or blocked, and
        what is allowed.
        """
        pair: tuple[object, ...] = tuple(cell) if isinstance(cell, Iterable) else ()
        if len(pair) != 2:
            raise InvalidCellError(f"{what} {cell!r} is not a (row, col) pair")
        r, c = pair
        if not (_is_int(r) and _is_int(c)):
            raise InvalidCellError(f"{what} {cell!r} is not a (row, col) pair of integers")
        r, c = int(r), int(c)  # type: ignore[call-overload]
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            raise InvalidCellError(
                f"{what} {cell!r} is off the map; allowed: 0 <= row < {self.rows}, "
                f"0 <= col < {self.cols}"
            )
        if self.blocked[r, c]:
            raise InvalidCellError(f"{what} {cell!r} is blocked; allowed: a free cell")
        return (r, c)

    def check_cells(self, cells: Sequence[object] | np.ndarray, what: str = "cell") -> np.ndarray:
        """``cells`` as an ``(n, 2)`` int64 array of (row, col), or the `InvalidCellError`
        `check_cell` gives the first bad one, named ``f"{what} {i}"``.

        One vectorised check for a fleet's starts or tasks (`check_cell` per cell costs more
        than a whole approximate assignment of 1,000 robots)."""
        if len(cells) == 0:
            return np.empty((0, 2), dtype=np.int64)
        kinds: set[type]
        integer = isinstance(cells, np.ndarray) and cells.dtype.kind in "iu"
        if integer:
            kinds, arr = set(), np.asarray(cells)  # no bools or floats in it to look for
        else:
            try:  # numpy would read (True, 0) among integer pairs as (1, 0): look at the types
                kinds = set(map(type, chain.from_iterable(cells)))  # type: ignore[arg-type]
                arr = np.asarray(cells)
            except (TypeError, ValueError):  # not all pairs
                kinds, arr = {object}, np.empty(0)
        if (arr.ndim == 2 and arr.shape[1] == 2 and arr.dtype.kind in "iu"
                and all(_is_int_type(k) for k in kinds)):
            r, c = arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64)
            ok = (r >= 0) & (r < self.rows) & (c >= 0) & (c < self.cols)
            ok[ok] = ~self.blocked[r[ok], c[ok]]
            if ok.all():
                return np.stack([r, c], axis=1)
        # cell by cell: names the first bad one (or accepts what numpy could not type, e.g.
        # an object array of valid pairs); an integer array's rows named as (row, col) tuples
        rows = map(tuple, arr.tolist()) if integer and arr.ndim == 2 else cells
        return np.array([self.check_cell(cell, f"{what} {i}") for i, cell in enumerate(rows)],
                        dtype=np.int64)

    # --- data for the compiled kernels ---------------------------------------------------------
    @cached_property
    def padded_free(self) -> np.ndarray:
        """Flat uint8 free mask of the map with a blocked 1-cell border (width ``cols + 2``).

        Cell ``(r, c)`` is index ``(r + 1) * (cols + 2) + c + 1``; the border makes every
        neighbour index valid, so the kernels need no bounds checks.
        """
        pad = np.zeros((self.rows + 2, self.cols + 2), dtype=np.uint8)
        pad[1:-1, 1:-1] = ~self.blocked
        flat = pad.ravel()
        flat.setflags(write=False)
        return flat

    @cached_property
    def _free_bytes(self) -> bytes:
        return self.padded_free.tobytes()

    def index_of(self, cell: object, what: str = "cell") -> int:
        """The `padded_free` index of a valid free ``cell``; else `InvalidCellError` (see
        `check_cell`). The fast path for planners: no tuple or numpy work on good input."""
        if type(cell) is tuple and len(cell) == 2:
            r, c = cell
            if (type(r) is int and type(c) is int and 0 <= r < self.blocked.shape[0]
                    and 0 <= c < self.blocked.shape[1]):
                i = (r + 1) * (self.blocked.shape[1] + 2) + c + 1
                if self._free_bytes[i]:
                    return i
        return self.cell_index(self.check_cell(cell, what))

    @property
    def padded_width(self) -> int:
        return self.cols + 2

    def cell_index(self, cell: Cell) -> int:
        """Index of ``cell`` in `padded_free`."""
        return (cell[0] + 1) * (self.cols + 2) + cell[1] + 1

    # --- ASCII ---------------------------------------------------------------------------------
    @classmethod
    def from_ascii(cls, text: str, name: str = "") -> GridMap:
        """Parse a picture: ``.`` (or ``G``) free, ``#`` (or MovingAI ``@ O T S W``) blocked.

        Common indentation and blank lines around the picture are ignored; every row must
        have the same length.
        """
        source = name or "<ascii>"
        lines = [ln.rstrip("\r") for ln in textwrap.dedent(text).split("\n")]
        while lines and not lines[0].strip():
            lines.pop(0)
        while lines and not lines[-1].strip():
            lines.pop()
        if not lines:
            raise MapFormatError(source, None, "the picture is empty; expected rows of '.' and '#'")
        width = len(lines[0])
        blocked = np.zeros((len(lines), width), dtype=bool)
        for i, line in enumerate(lines):
            if len(line) != width:
                raise MapFormatError(
                    source, i + 1, f"row has {len(line)} characters, expected {width} like row 1"
                )
            for j, ch in enumerate(line):
                if ch in ASCII_BLOCKED:
                    blocked[i, j] = True
                elif ch not in ASCII_FREE:
                    raise MapFormatError(
                        source, i + 1,
                        f"unknown character {ch!r} in column {j + 1}; allowed: '.', 'G' free, "
                        "'#', '@', 'O', 'T', 'S', 'W' blocked",
                    )
        return cls(blocked, name=name)

    def to_ascii(self, marks: Mapping[Cell, str] | None = None) -> str:
        """Draw the map: ``.`` free, ``#`` blocked, and ``marks[cell]`` (one character) on top."""
        canvas = np.where(self.blocked, "#", ".").astype("<U1")
        for (r, c), ch in (marks or {}).items():
            if len(ch) != 1:
                raise ValueError(f"mark {ch!r} for cell {(r, c)} is not one character")
            canvas[r, c] = ch
        return "\n".join("".join(row) for row in canvas)

    def to_movingai(self) -> str:
        """The map in MovingAI ``.map`` format (``@`` for blocked cells)."""
        body = "\n".join("".join("@" if b else "." for b in row) for row in self.blocked)
        return f"type octile\nheight {self.rows}\nwidth {self.cols}\nmap\n{body}\n"

    # --- MovingAI ------------------------------------------------------------------------------
    @classmethod
    def load_movingai(cls, path: str | PathLike[str]) -> GridMap:
        """Read a MovingAI ``.map`` file (header ``type``, ``height``, ``width``, ``map``; CRLF ok)."""
        p = FilePath(path)
        return cls.parse_movingai(_read_ascii(p, "map"), source=str(p), name=p.stem)

    @classmethod
    def parse_movingai(cls, text: str, source: str = "<text>", name: str = "") -> GridMap:
        """Parse the text of a MovingAI ``.map`` file; errors name ``source``, line and problem."""
        lines = [ln.rstrip("\r") for ln in text.split("\n")]
        if lines[-1] == "":  # the newline that ends the last line
            lines.pop()
        if _peek(lines, 0).split()[:1] != ["type"]:
            raise MapFormatError(source, 1, f"expected 'type octile', found {_peek(lines, 0)!r}")
        height = _header_int(lines, 1, "height", source)
        width = _header_int(lines, 2, "width", source)
        if len(lines) < 4 or lines[3].strip() != "map":
            raise MapFormatError(source, 4, f"expected 'map', found {_peek(lines, 3)!r}")
        body = lines[4:]
        while body and not body[-1].strip():
            body.pop()
        if len(body) != height:
            raise MapFormatError(
                source, 5 + min(len(body), height),
                f"expected {height} map rows (header 'height {height}'), found {len(body)}",
            )
        blocked = np.zeros((height, width), dtype=bool)
        for i, row in enumerate(body):
            lineno = i + 5
            if len(row) != width:
                raise MapFormatError(
                    source, lineno,
                    f"map row has {len(row)} characters, expected {width} (header 'width {width}')",
                )
            for j, ch in enumerate(row):
                if ch in BLOCKED_CHARS:
                    blocked[i, j] = True
                elif ch not in FREE_CHARS:
                    raise MapFormatError(
                        source, lineno,
                        f"unknown character {ch!r} at x={j}; allowed: '.', 'G' free, "
                        "'@', 'O', 'T', 'S', 'W' blocked",
                    )
        return cls(blocked, name=name)

    # --- comparisons ---------------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        return isinstance(other, GridMap) and np.array_equal(self.blocked, other.blocked)

    def __hash__(self) -> int:
        return hash((self.shape, self.blocked.tobytes()))

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        return f"<GridMap{label} {self.rows}x{self.cols}, {int(self.blocked.sum())} blocked>"


def _as_blocked(blocked: object) -> np.ndarray:
    """``blocked`` as a new bool array, or `InvalidCellError` for values that are not
    booleans or 0/1 (text such as ``"a"`` would otherwise read as blocked)."""
    try:
        raw = np.asarray(blocked)
    except ValueError:  # ragged rows
        raise InvalidCellError(
            "a grid needs rows of equal length; got rows of different lengths"
        ) from None
    if raw.dtype.kind not in "biuf" or (raw.dtype.kind != "b" and raw.size and not bool(
            np.isin(raw, (0, 1)).all())):
        bad = next((v for v in raw.ravel().tolist() if not (
            isinstance(v, bool | int | float) and v in (0, 1))), raw.dtype)
        raise InvalidCellError(
            f"grid cell value {bad!r} is not allowed; allowed: booleans (True = blocked) or 0/1"
        )
    return np.array(raw, dtype=bool, copy=True)


def _is_int(v: object) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


def _is_int_type(kind: type) -> bool:
    return issubclass(kind, int | np.integer) and not issubclass(kind, bool)


def _peek(lines: list[str], i: int) -> str:
    return lines[i] if i < len(lines) else "<end of file>"


def _header_int(lines: list[str], i: int, key: str, source: str) -> int:
    parts = _peek(lines, i).split()
    if len(parts) != 2 or parts[0] != key or not parts[1].isdigit() or int(parts[1]) == 0:
        raise MapFormatError(
            source, i + 1, f"expected '{key} N' with N a positive integer, found {_peek(lines, i)!r}"
        )
    return int(parts[1])


def load_scen(path: str | PathLike[str], grid: GridMap | None = None) -> list[Query]:
    """Read a MovingAI ``.scen`` file into `Query` tuples of ``(row, col)`` cells.

    Lines are ``bucket map width height start_x start_y goal_x goal_y optimal_length``
    (tab separated, x = column). The stated optimum is the 8-connected octile length.
    With ``grid`` (the scenario's map) every line is checked against it: its declared size
    and free start and goal cells; a mismatch is a `MapFormatError` naming file and line.
    """
    p = FilePath(path)
    return parse_scen(_read_ascii(p, "scenario"), source=str(p), grid=grid)


def _read_ascii(p: FilePath, what: str) -> str:
    """The text of a MovingAI file; unreadable or non-ASCII files are a `MapFormatError`."""
    try:
        return p.read_text(encoding="ascii")
    except UnicodeDecodeError as exc:
        raise MapFormatError(str(p), None, f"not an ASCII {what} file ({exc.reason})") from None
    except OSError as exc:
        raise MapFormatError(str(p), None, f"cannot read the file: {exc.strerror}") from None


def parse_scen(text: str, source: str = "<text>", grid: GridMap | None = None) -> list[Query]:
    """Parse the text of a MovingAI ``.scen`` file; errors name ``source``, line and problem
    (checked against ``grid`` when given, see `load_scen`)."""
    lines = [ln.rstrip("\r") for ln in text.split("\n")]
    head = lines[0].split() if lines else []
    if len(head) != 2 or head[0] != "version":
        raise MapFormatError(source, 1, f"expected 'version 1', found {_peek(lines, 0)!r}")
    queries: list[Query] = []
    for i, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 9:
            raise MapFormatError(
                source, i,
                f"expected 9 fields (bucket map width height start_x start_y goal_x goal_y "
                f"optimal_length), found {len(fields)}",
            )
        try:
            w, h, sx, sy, gx, gy = (int(f) for f in fields[2:8])
            optimal = float(fields[8])
        except ValueError:
            raise MapFormatError(
                source, i, f"width, height and coordinates must be integers, found {fields[2:9]!r}"
            ) from None
        if not (math.isfinite(optimal) and optimal >= 0):
            raise MapFormatError(
                source, i, f"optimal length {fields[8]!r} is not allowed; allowed: a number >= 0"
            )
        if grid is not None and (w, h) != (grid.cols, grid.rows):
            raise MapFormatError(
                source, i, f"the line declares a {w}x{h} map (width x height), but the map "
                f"{grid.name or 'given'} is {grid.cols}x{grid.rows}"
            )
        for label, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < w and 0 <= y < h):
                raise MapFormatError(
                    source, i, f"{label} x={x}, y={y} is outside the {w}x{h} map the line declares"
                )
            if grid is not None and grid.blocked[y, x]:
                raise MapFormatError(
                    source, i, f"{label} x={x}, y={y} is a blocked cell of the map; allowed: a free cell"
                )
        queries.append(Query((sy, sx), (gy, gx), optimal))
    return queries
