"""robotics: grids, A*, assignment, fleets, conflicts and fleet safety for approxkit."""

from robotics.astar import Path, astar, is_valid_path
from robotics.errors import (
    InvalidCellError,
    MapFormatError,
    NoPathError,
    OptionError,
    RoboticsError,
)
from robotics.grid import Cell, GridMap, Query, load_scen

__all__ = [
    "Cell", "GridMap", "Query", "load_scen",
    "Path", "astar", "is_valid_path",
    "InvalidCellError", "MapFormatError", "NoPathError", "OptionError", "RoboticsError",
]
