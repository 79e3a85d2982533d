"""robotics: grids, A*, assignment, fleets, conflicts and fleet safety for approxkit."""

from robotics import maps
from robotics.assign import Assignment, assign, cost_matrix
from robotics.astar import Path, astar, distance_field, is_valid_path
from robotics.errors import (
    InvalidCellError,
    MapFormatError,
    NoPathError,
    OptionError,
    RoboticsError,
)
from robotics.grid import Cell, GridMap, Query, load_scen

__all__ = [
    "maps",
    "Cell", "GridMap", "Query", "load_scen",
    "Path", "astar", "distance_field", "is_valid_path",
    "Assignment", "assign", "cost_matrix",
    "InvalidCellError", "MapFormatError", "NoPathError", "OptionError", "RoboticsError",
]
