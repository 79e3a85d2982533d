"""The explorer: measure time, energy and quality of approximate versions; store; decide.

    from approxkit.explore import explore, load_study
    study = explore("pkg.mod:workload", levels=["modulo:0.5"], max_error=0.01, store="r.sqlite")

See docs/profiling.md. Renderers of the result live in `approxkit.render`.
"""

from approxkit.executors import ExecutorError, ExecutorSpec, open_executor
from approxkit.executors import describe as describe_executor
from approxkit.explore.errors import ExploreError, StoreError
from approxkit.explore.explorer import Progress, ProgressEvent
from approxkit.explore.model import Goal, Study, VersionResult
from approxkit.explore.pareto import pareto_front
from approxkit.explore.records import MeterInfo, VerdictRecord
from approxkit.explore.space import Dimension, Space, build_space
from approxkit.explore.store import Store
from approxkit.explore.strategies import STRATEGIES, Greedy, Grid, Strategy
from approxkit.explore.study import explore, load_study, machine
from approxkit.explore.summary import Metrics
from approxkit.explore.target import load_workload

__all__ = [
    "ExploreError", "StoreError", "Goal", "Study", "VersionResult", "pareto_front", "MeterInfo",
    "VerdictRecord", "Dimension", "Space", "build_space", "Store", "STRATEGIES", "Greedy", "Grid",
    "Strategy", "Progress", "ProgressEvent", "explore", "load_study", "machine", "Metrics",
    "load_workload", "ExecutorError", "ExecutorSpec", "open_executor", "describe_executor",
]
