"""robotics: grids, A*, assignment, fleets, conflicts and fleet safety for approxkit.

`robotics.planning` plans one robot (grids, maps, A*); `robotics.fleets` plans and checks many
(assignment, conflicts, space-time A*, fleet planning, repair, scenarios, safety). Every name of
the public contract is importable from here, and imported on first use (`approxkit.lazy`):
``import robotics`` loads none of numpy, scipy or numba, so approxkit's CLI and pytest plugins
can import robotics' light modules without paying for the planners.
"""

from approxkit.lazy import lazy_exports

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (mypy knows the idiom)
if TYPE_CHECKING:
    from robotics.errors import (
        FleetError,
        InvalidCellError,
        MapFormatError,
        NoPathError,
        OptionError,
        RepairError,
        RoboticsError,
        TaskError,
    )
    from robotics.fleets.assign import Assignment, assign, cost_matrix
    from robotics.fleets.conflicts import Conflict, find_conflicts
    from robotics.fleets.fleet import FleetPlan, Robot, Scenario, plan_fleet
    from robotics.fleets.safety import FleetSafety, SafetyReport, verify
    from robotics.fleets.tasks import TaskPlan, plan_tasks
    from robotics.planning import maps
    from robotics.planning.astar import Path, astar, is_valid_path
    from robotics.planning.fields import distance_field
    from robotics.planning.grid import Cell, GridMap, Query, load_scen

__all__ = [
    "maps",
    "Cell", "GridMap", "Query", "load_scen",
    "Path", "astar", "distance_field", "is_valid_path",
    "Assignment", "assign", "cost_matrix",
    "Robot", "Scenario", "FleetPlan", "plan_fleet", "Conflict", "find_conflicts",
    "TaskPlan", "plan_tasks",
    "FleetError", "RepairError", "TaskError",
    "verify", "SafetyReport", "FleetSafety",
    "InvalidCellError", "MapFormatError", "NoPathError", "OptionError", "RoboticsError",
]

lazy_exports(__name__, __file__)
