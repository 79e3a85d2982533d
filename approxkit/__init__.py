"""approxkit: mark code that may be approximated, measure every version, reject unsafe ones.

>>> import approxkit as ak
>>> @ak.approximable
... def total(xs):
...     s = 0
...     for x in xs:          # discovered site "<module>.total:for_x"
...         s += x
...     return s
"""

from approxkit.approximable import EndorseFailure, approximable, endorse, loop, param
from approxkit.config import Config
from approxkit.errors import ApproxkitError, ConfigError, SourceError, TargetError
from approxkit.knobs import Bits, Exact, Knob, Memo, Modulo, Random, RateKnob, Truncate, Value
from approxkit.memo import memoize
from approxkit.precision import precision, scale
from approxkit.runtime import Run, SiteStats, active, counted, current_run, exact, record, use
from approxkit.sites import DEFAULT_LOOP_RATES, Site, declare, sites
from approxkit.workload import Quality, Verdict, Workload

__all__ = [
    "ApproxkitError", "ConfigError", "SourceError", "TargetError", "EndorseFailure",
    "Knob", "Exact", "RateKnob", "Modulo", "Truncate", "Random", "Memo", "Bits", "Value",
    "approximable", "loop", "param", "endorse", "memoize", "precision", "scale",
    "Config", "use", "exact", "Run", "SiteStats", "active", "record", "counted", "current_run",
    "declare", "DEFAULT_LOOP_RATES",
    "Site", "sites", "Workload", "Quality", "Verdict", "profile", "Study", "load_study",
]
__version__ = "0.1.0"

# The explorer pulls in energy, scipy and matplotlib-free rendering; load it on first use.
_EXPLORER = {"profile": "explore", "Study": "Study", "load_study": "load_study"}


def __getattr__(name: str) -> object:
    if name in _EXPLORER:
        from approxkit import explore

        return getattr(explore, _EXPLORER[name])
    raise AttributeError(f"module 'approxkit' has no attribute {name!r}")
