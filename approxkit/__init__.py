"""approxkit: mark code that may be approximated, measure every version, reject unsafe ones.

>>> import approxkit as ak
>>> @ak.approximable
... def total(xs):
...     s = 0
...     for x in xs:          # discovered site "<module>.total:for_x"
...         s += x
...     return s

The names below are imported on first use (`approxkit.lazy`): ``import approxkit`` costs
almost nothing, so the CLI and the pytest plugin start fast.
"""

from approxkit.lazy import lazy_exports

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (mypy knows the idiom)
if TYPE_CHECKING:
    from approxkit.approximable import EndorseFailure, approximable, endorse, loop, param
    from approxkit.config import Config
    from approxkit.errors import ApproxkitError, ConfigError, SourceError, TargetError
    from approxkit.explore import Study, load_study
    from approxkit.explore import explore as profile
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

lazy_exports(__name__, __file__)
