"""Typed errors of the robotics package. All are `ApproxkitError`s, so the CLI reports them in one line."""

from __future__ import annotations

from approxkit import ApproxkitError


class RoboticsError(ApproxkitError):
    """Base class of the errors a user of `robotics` can cause."""


class InvalidCellError(RoboticsError, ValueError):
    """A cell is not a (row, col) pair of integers, lies off the map, or is blocked."""


class NoPathError(RoboticsError):
    """No path joins the start and the goal (or an approximate planner lost it)."""


class MapFormatError(RoboticsError, ValueError):
    """A map or scenario file (or ASCII text) is malformed; the message names file, line, problem."""

    def __init__(self, source: str, line: int | None, problem: str) -> None:
        self.source = source
        self.line = line
        self.problem = problem
        where = f"{source}, line {line}" if line is not None else source
        super().__init__(f"{where}: {problem}")


class OptionError(RoboticsError, ValueError):
    """An option of a planner (variant, heuristic weight, ...) has a value that is not allowed."""


class FleetError(RoboticsError, ValueError):
    """A fleet's paths, robots or options are malformed; the message names the bad value."""


class RepairError(RoboticsError):
    """No conflict-free plan was found (e.g. two robots start on, or stay on, the same cell)."""


class TaskError(RoboticsError, ValueError):
    """Robots and tasks cannot be planned as given (two robots or two tasks on one cell, more
    robots than tasks, a robot that can reach no task left); the message names them and the cell."""
