"""robotics: grids, A*, assignment, fleets, conflicts and fleet safety for approxkit."""

from robotics.errors import InvalidCellError, MapFormatError, NoPathError, RoboticsError
from robotics.grid import Cell, GridMap, Query, load_scen

__all__ = [
    "Cell", "GridMap", "Query", "load_scen",
    "InvalidCellError", "MapFormatError", "NoPathError", "RoboticsError",
]
