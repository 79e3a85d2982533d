"""Planning a study before measuring: which sites matter, which levels cannot pay, how long
it will take, and which strategy fits the budget.

All of it comes from one `Hotspots` measurement of the exact run: a site's share of the time
decides whether it is explored; its real trip counts show a loop level that would skip
nothing; its never running rules it out; the exact case times estimate a version's cost.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import energy
from approxkit.explore.errors import ExploreError
from approxkit.explore.hotspots import Hotspots, hotspots
from approxkit.explore.judging import cases_of
from approxkit.explore.records import TRAIN
from approxkit.explore.space import SAME_AS, Dimension, Space
from approxkit.explore.strategies import Greedy, Grid, Strategy
from approxkit.knobs import LOOP, MEMO, Modulo, Truncate
from approxkit.runtime import exact
from approxkit.workload import Workload

#: Sites below this share of the exact run's time are left out unless named (--min-share).
DEFAULT_MIN_SHARE = 0.02
#: The default budget of a search (--budget): above it the default strategy is greedy.
DEFAULT_BUDGET = "15m"
_UNITS = {"s": 1.0, "m": 60.0, "h": 3600.0}


@dataclass(frozen=True)
class Budget:
    """How much a search may spend: a number of versions, or seconds (estimated up front,
    enforced while searching)."""

    versions: int | None = None
    seconds: float | None = None

    @classmethod
    def parse(cls, text: str) -> Budget:
        """``"200"`` (versions), ``"90s"``, ``"15m"``, ``"2h"``; else `ExploreError`."""
        value = str(text).strip().lower()
        match = re.fullmatch(r"(\d+(?:\.\d+)?)\s*([smh]?)", value)
        if match is None:
            raise ExploreError(
                f"budget {text!r} is not allowed; allowed: a number of versions (e.g. 200) or a "
                "time with unit s, m or h (e.g. 90s, 15m, 2h)"
            )
        number, unit = float(match.group(1)), match.group(2)
        if unit:
            if number <= 0:
                raise ExploreError(f"budget {text!r} is not allowed; allowed: a time > 0")
            return cls(seconds=number * _UNITS[unit])
        if number != int(number) or number < 1:
            raise ExploreError(f"budget {text!r} is not allowed; allowed: a whole number of versions >= 1")
        return cls(versions=int(number))

    def cap(self, versions: int, seconds_per_version: float) -> int:
        """How many of ``versions`` a search stopped at this budget measures at most (a time
        budget lets a version start until it is spent)."""
        if self.versions is not None:
            return min(versions, self.versions)
        if self.seconds is None or seconds_per_version <= 0:
            return versions
        return min(versions, math.ceil(self.seconds / seconds_per_version))

    def fits(self, versions: int, seconds: float | None) -> bool:
        if self.versions is not None:
            return versions <= self.versions
        return seconds is None or self.seconds is None or seconds <= self.seconds

    def __str__(self) -> str:
        if self.versions is not None:
            return f"{self.versions} version{'' if self.versions == 1 else 's'}"
        seconds = self.seconds or 0.0  # as given, not rounded as an estimate is
        for unit, size in (("h", 3600), ("min", 60)):
            if seconds >= size and seconds % size == 0:
                return f"{seconds / size:g} {unit}"
        return f"{seconds:g} s"


def fmt_duration(seconds: float) -> str:
    """``"45 s"``, ``"12 min"``, ``"3 h 20 min"``, ``"2 d 4 h"``."""
    if seconds < 90:
        return f"{max(seconds, 0.0):.0f} s"
    minutes = seconds / 60
    if minutes < 90:
        return f"{minutes:.0f} min"
    hours = int(minutes // 60)
    if hours < 48:
        return f"{hours} h {int(minutes % 60)} min"
    return f"{hours // 24} d {hours % 24} h"


#: The kinds of site whose time share bounds what approximating them can save.
SHARE_BOUNDS = frozenset({LOOP, MEMO})


def check_min_share(value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value < 1:
        raise ExploreError(f"min share {value!r} is not allowed; allowed: a fraction 0 <= s < 1 (e.g. 0.02)")
    return float(value)


def select_sites(space: Space, report: Hotspots, min_share: float, named: Sequence[str] = (),
                 ) -> tuple[Space, list[tuple[str, str]]]:
    """The space without the sites that never ran or take less than ``min_share`` of the
    time, where that time bounds what the site can save (loops and memos: `SHARE_BOUNDS`;
    param and precision sites stay, since the values they change can change work elsewhere;
    so do ``named`` sites, the workload's own choice, unless they never ran: a site's own time
    can be small while approximating it saves work done elsewhere): the kept space and
    (site, reason) left out."""
    kept: list[Dimension] = []
    left: list[tuple[str, str]] = []
    for dim in space.dimensions:
        row = report.site(dim.site)
        if row is not None and not row.ran:
            left.append((dim.site, "never ran"))
        elif (row is not None and row.share is not None and row.share < min_share
              and row.kind in SHARE_BOUNDS and dim.site not in named):
            left.append((dim.site, f"{100 * row.share:.1f} % of the time < {100 * min_share:g} %"))
        else:
            kept.append(dim)
    if not kept:
        raise ExploreError(
            "no site takes at least "
            f"{100 * min_share:g} % of the exact run's time ({'; '.join(f'{s}: {r}' for s, r in left)}); "
            "lower --min-share or name sites with --sites"
        )
    return Space(tuple(kept)), left


def flag_levels(space: Space, report: Hotspots) -> Space:
    """The space with its levels that cannot pay noted: every level of a site that never ran,
    a loop-scope modulo or truncate level that skips no iteration at the real trip counts (a
    short loop: the ``:global`` scope counts across entries), and a level that skips exactly
    the iterations of an earlier level of the site (the same version: modulo:0.2 and 0.25 both
    skip 1 of 7), which would only repeat a measurement."""
    dims = []
    for dim in space.dimensions:
        row = report.site(dim.site)
        notes: dict[str, str] = dict(dim.notes)
        seen: dict[tuple[str, int], str] = {}  # (knob kind, iterations skipped) -> first level
        for level in dim.levels:
            if row is None:
                continue
            skipped = row.skipped_by(level) if isinstance(level, Modulo | Truncate) else None
            trip = _trip_text(row.trips, row.mean_trip)
            if not row.ran:
                notes[str(level)] = "site never ran"
            elif skipped == 0:
                hint = f"; try modulo:{level.rate:g}:global" if isinstance(level, Modulo) else ""
                notes[str(level)] = f"skips nothing at {trip}{hint}"
            elif skipped is not None and isinstance(level, Modulo | Truncate):
                twin = seen.setdefault((_shape(level), skipped), str(level))
                if twin != str(level):
                    notes[str(level)] = f"{SAME_AS} {twin} at {trip}"
        dims.append(Dimension(dim.site, dim.levels, tuple(sorted(notes.items()))))
    return Space(tuple(dims))


def _shape(level: Modulo | Truncate) -> str:
    """What besides the count decides which iterations a level skips (its kind and scope)."""
    return f"modulo:{level.scope}" if isinstance(level, Modulo) else f"truncate:{level.keep}"


def _trip_text(trips: dict[int, int] | object, mean: float | None) -> str:
    keys = sorted(trips) if isinstance(trips, dict) and trips else []
    if keys and len(keys) <= 3:
        return "trip count " + "/".join(map(str, keys))
    if keys:
        return f"trip counts {keys[0]}..{keys[-1]}"
    return f"about {mean:.1f} iterations per entry" if mean else "its trip count"


#: A repeated case's measured window over ``min_window_s`` (calls calibrated with 20 %
#: headroom; on this 2-core shared machine the stored windows averaged 1.5x at load ~6).
WINDOW_OVERSHOOT = 1.3
#: Calibrating a repeated case's calls per window, in ``min_window_s`` (growing tries, the
#: last one at least a window long).
CALIBRATION_WINDOWS = 1.5


@dataclass(frozen=True)
class Estimate:
    """What a search will cost before it starts: versions and seconds (timing and quality;
    constraint checks are not included)."""

    versions: int
    seconds_per_version: float

    @property
    def seconds(self) -> float:
        return self.versions * self.seconds_per_version


def short_case_windows(workload: Workload, report: Hotspots, meter: energy.Meter,
                       min_window_s: float) -> tuple[float | None, ...]:
    """Per train case, the wall time of one window measured as the study will measure it
    (calibrated, then timed, under the machine's load now) when the case is shorter than
    ``min_window_s``; None for a longer case (one call per window). Under load such windows
    come out longer than on an idle machine, the more so the shorter they are (at load ~4 on 2
    cores, 2.3x a 10 ms minimum but 1.3x a 100 ms one): measured, not modelled."""
    cases = cases_of(workload, TRAIN)

    def exact_call(case: Any) -> Any:
        with exact():
            return workload.run(case)

    windows: list[float | None] = []
    for case, t in zip(cases, report.case_seconds, strict=True):
        if t >= min_window_s:
            windows.append(None)
            continue
        m = energy.measure(exact_call, case, meter=meter, min_window_s=min_window_s, repeats=1, warmup=0)
        # its calibrated calls, or more when it came out short and was extended to the minimum
        windows.append(max(m.seconds * m.calls_per_window, min_window_s))
    return tuple(windows)


def seconds_per_version(
    report: Hotspots, repeats: int, min_window_s: float, test_cases: int = 0,
    windows: Sequence[float | None] | None = None,
) -> float:
    """One version's cost from the exact case times: judging (one run per case), warm-up (an
    exact and an approximate run), calibrating the calls per window of each role and
    ``repeats`` sweeps of an exact and an approximate window per case; test cases, when they
    are measured too, at the train cases' mean time. Approximate runs are counted as long as
    exact ones. A case shorter than ``min_window_s`` is repeated: its windows come out longer
    than the minimum (``windows``, per train case, as `short_case_windows` measured them; else
    `WINDOW_OVERSHOOT` times it) and calibrating costs about `CALIBRATION_WINDOWS` minimum
    windows (as much more as the windows are); a longer case is one call per window and per
    calibration.

    A case's run in the study takes its CPU time times the machine's contention as the hotspot
    sweeps measured it (`Hotspots.contention`, wall per CPU second): when other processes
    share the cores a case runs longer than its short timing windows show (they often fall
    between two of the other processes' turns)."""
    contention = report.contention
    default = WINDOW_OVERSHOOT * min_window_s
    measured = list(windows) if windows is not None else [None] * len(report.case_cpu_seconds)

    def cost(cases: Sequence[tuple[float, float | None]]) -> float:
        total = 0.0
        for cpu, measured_window in cases:
            t = cpu * contention
            short = t < min_window_s
            window = (measured_window or default) if short else t
            calibration = CALIBRATION_WINDOWS / WINDOW_OVERSHOOT * window if short else t
            total += 3 * t + 2 * calibration + 2 * repeats * window
        return total

    train = list(zip(report.case_cpu_seconds, measured, strict=True))
    mean_cpu = sum(report.case_cpu_seconds) / max(1, len(train))
    known = [w for w in measured if w is not None]
    mean_window = sum(known) / len(known) if known else None
    return cost(train) + cost([(mean_cpu, mean_window)] * test_cases)


def choose_strategy(
    requested: str | Strategy, space: Space, budget: Budget, per_version: float,
) -> tuple[Strategy, Estimate, str | None]:
    """The strategy to run: ``"auto"`` is grid when the grid fits ``budget`` and greedy when it
    does not; the estimate, and a message saying why when the default changed."""
    grid = Grid()
    if requested != "auto":
        from approxkit.explore.strategies import get_strategy

        chosen = get_strategy(requested)
        return chosen, Estimate(chosen.estimate(space), per_version), None
    grid_estimate = Estimate(grid.estimate(space), per_version)
    if budget.fits(grid_estimate.versions, grid_estimate.seconds):
        return grid, grid_estimate, None
    greedy = Greedy()
    estimate = Estimate(greedy.estimate(space), per_version)
    message = (
        f"the grid has {grid_estimate.versions:,} versions (estimated {fmt_duration(grid_estimate.seconds)}), "
        f"above the budget of {budget}: searching greedily instead "
        f"(--strategy grid to insist, --budget to change)"
    )
    return greedy, estimate, message



@dataclass(frozen=True)
class Plan:
    """A study planned from one hotspots measurement: the space to explore (sites that
    matter, levels that cannot pay noted), the strategy, its estimate, the budget to enforce
    (None: none), the sites left out and why, and why the default strategy changed."""

    space: Space
    strategy: Strategy
    estimate: Estimate
    budget: Budget | None
    hotspots: Hotspots
    left_out: tuple[tuple[str, str], ...]
    switched: str | None


def plan_study(
    workload: Workload, space: Space, *, meter: energy.Meter, strategy: str | Strategy = "auto",
    budget: Budget | None = None, min_share: float | None = DEFAULT_MIN_SHARE,
    repeats: int = 5, min_window_s: float = 0.1, report_on: str = "all",
) -> Plan:
    """Measure the exact run's hotspots and plan the study of ``space`` from them.

    ``min_share`` None keeps every site (the user named them); else sites below it (unless the
    workload names them in ``Workload.sites``) or never run are left out. ``"auto"`` picks grid when the grid fits ``budget`` (default
    `DEFAULT_BUDGET`) and greedy otherwise; the budget is enforced when given or when the
    strategy is ``"auto"``.
    """
    report = hotspots(workload, meter=meter, levels={d.site: d.levels for d in space.dimensions})
    left: list[tuple[str, str]] = []
    if min_share is not None:
        space, left = select_sites(space, report, check_min_share(min_share), workload.sites or ())
    space = flag_levels(space, report)
    test_cases = len(workload.cases) if workload.has_separate_train and report_on == "all" else 0
    windows = short_case_windows(workload, report, meter, min_window_s)
    per_version = seconds_per_version(report, repeats, min_window_s, test_cases, windows)
    limit = budget if budget is not None else Budget.parse(DEFAULT_BUDGET)
    chosen, estimate, switched = choose_strategy(strategy, space, limit, per_version)
    enforced = limit if budget is not None or strategy == "auto" else None
    if enforced is not None:
        estimate = Estimate(enforced.cap(estimate.versions, per_version), per_version)
    return Plan(space, chosen, estimate, enforced, report, tuple(left), switched)
