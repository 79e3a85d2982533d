"""robotics: grids, A*, assignment, fleets, conflicts and fleet safety for approxkit."""

from robotics import maps
from robotics.assign import Assignment, assign, cost_matrix
from robotics.astar import Path, astar, distance_field, is_valid_path
from robotics.conflicts import Conflict, FleetError, find_conflicts
from robotics.errors import (
    InvalidCellError,
    MapFormatError,
    NoPathError,
    OptionError,
    RoboticsError,
)
from robotics.fleet import FleetPlan, RepairError, Robot, Scenario, plan_fleet
from robotics.grid import Cell, GridMap, Query, load_scen
from robotics.safety import FleetSafety, SafetyReport, verify

__all__ = [
    "maps",
    "Cell", "GridMap", "Query", "load_scen",
    "Path", "astar", "distance_field", "is_valid_path",
    "Assignment", "assign", "cost_matrix",
    "Robot", "Scenario", "FleetPlan", "plan_fleet", "Conflict", "find_conflicts",
    "FleetError", "RepairError",
    "verify", "SafetyReport", "FleetSafety",
    "InvalidCellError", "MapFormatError", "NoPathError", "OptionError", "RoboticsError",
]
