"""approxkit: mark code that may be approximated, measure every version, reject unsafe ones."""

from approxkit.errors import ApproxkitError, ConfigError, SourceError, TargetError
from approxkit.knobs import Bits, Exact, Knob, Memo, Modulo, Random, Truncate, Value
from approxkit.workload import Quality, Verdict, Workload

__all__ = [
    "ApproxkitError", "ConfigError", "SourceError", "TargetError",
    "Bits", "Exact", "Knob", "Memo", "Modulo", "Random", "Truncate", "Value",
    "Quality", "Verdict", "Workload",
]
