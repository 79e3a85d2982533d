"""Where an exact run spends its time and energy, per site (``approxkit hotspots``).

The workload's cases run exactly, first plainly (timed and metered: the baseline), then
instrumented: a `Run` whose every knob is exact, so the program computes what it computes
exactly, but each loop entry is timed and its iterations counted. A memo or precision site's
time is the time inside its calls (``Run.call``), which is all a memo can save (a hit skips a
call); a param's is the time of the approximable function that reads it: what the value can
change there (it may change work elsewhere too, through what the function returns). A native
site (compiled code behind ``ak.declare``) reports through the public native-site API: the time
from its ``ak.active(site)`` look-up to its ``ak.record(site, ...)`` is its time, and what it
records are its entries and iterations. Times are inclusive (a loop's time contains the sites nested
in it), so shares of nested sites overlap. A site's energy is the metered exact sweep's joules
times its time share (attributed, not separately metered). The instrumentation's own cost is
measured: plain and instrumented sweeps alternate, and the fastest of each are compared.
"""

from __future__ import annotations

import statistics
import time
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import energy
from approxkit.config import Config
from approxkit.explore.judging import cases_of, run_exact
from approxkit.explore.records import TRAIN
from approxkit.explore.space import workload_sites
from approxkit.knobs import ENDORSE, LOOP, MEMO, PARAM, PRECISION, Knob, Modulo, RateKnob, Truncate
from approxkit.perforation import skipped_of
from approxkit.runtime import CURRENT, Loops, Run, SiteStats
from approxkit.sites import REGISTRY, Site
from approxkit.workload import Workload

T = TypeVar("T")

#: Instrumented sweeps are repeated until they have run this long in total (then averaged).
INSTRUMENTED_WINDOW_S = 0.2


@dataclass(frozen=True)
class SiteHotspot:
    """One site in an exact run: its inclusive time and share, how often it ran, and what
    approximating it could save at most (``potential``, a fraction of the run)."""

    site: str
    kind: str
    where: str
    seconds: float | None  # per sweep over the cases; None when the site is not timed
    share: float | None
    joules: float | None
    entries: int
    iterations: int
    trips: Mapping[int, int] = field(default_factory=dict)  # iterations per entry -> entries
    potential: float | None = None
    in_workload: bool = True

    @property
    def ran(self) -> bool:
        """A loop ran when its body ran (entering it with nothing to iterate is not running)."""
        return self.iterations > 0 or (self.kind != LOOP and self.entries > 0)

    @property
    def seconds_per_iteration(self) -> float | None:
        if self.seconds is None or not self.iterations:
            return None
        return self.seconds / self.iterations

    @property
    def mean_trip(self) -> float | None:
        return self.iterations / self.entries if self.entries else None

    def skipped_by(self, knob: Knob) -> int | None:
        """How many iterations of this run ``knob`` would skip (None: not a counting knob).

        Loop-scope modulo and truncate skip ``floor(m * rate)`` of each entry's m iterations;
        a global modulo counts across entries; random skips a share ``rate`` on average."""
        if self.kind != LOOP or not isinstance(knob, RateKnob):
            return None
        if isinstance(knob, Modulo | Truncate) and not (isinstance(knob, Modulo) and knob.scope == "global"):
            trips = self.trips or ({round(self.mean_trip): self.entries} if self.mean_trip else {})
            return sum(skipped_of(m, knob.rate) * n for m, n in trips.items())
        if isinstance(knob, Modulo):
            return skipped_of(self.iterations, knob.rate)
        return round(self.iterations * knob.rate)

    def to_dict(self) -> dict[str, Any]:
        return {
            "site": self.site, "kind": self.kind, "where": self.where, "seconds": self.seconds,
            "share": self.share, "joules": self.joules, "entries": self.entries,
            "iterations": self.iterations, "seconds_per_iteration": self.seconds_per_iteration,
            "trips": {str(k): v for k, v in sorted(self.trips.items())},
            "potential": self.potential, "ran": self.ran, "in_workload": self.in_workload,
        }


@dataclass(frozen=True)
class Hotspots:
    """An exact run of a workload's cases, per site, with the baseline it was measured against."""

    workload: str
    split: str
    n_cases: int
    seconds: float  # one plain exact sweep over the cases (fastest, interleaved with ...)
    seconds_instrumented: float  # ... the instrumented sweeps (fastest)
    case_seconds: tuple[float, ...]  # each case alone, plain exact (wall time)
    case_cpu_seconds: tuple[float, ...]  # the same runs' CPU time (of this process)
    #: wall time per CPU second over the sweeps (>= 1; about 1 on an idle machine, more when
    #: other processes share the cores): what the study's runs will take per CPU second
    contention: float
    joules: float | None
    energy_source: str
    estimated: bool | None
    sites: tuple[SiteHotspot, ...]

    @property
    def overhead(self) -> float:
        """The instrumentation's cost: instrumented over plain sweep, minus 1."""
        return self.seconds_instrumented / self.seconds - 1.0 if self.seconds > 0 else 0.0

    def site(self, site_id: str) -> SiteHotspot | None:
        return next((s for s in self.sites if s.site == site_id), None)

    @property
    def never_ran(self) -> list[SiteHotspot]:
        return [s for s in self.sites if not s.ran]

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": "approxkit.hotspots", "schema_version": 1, "workload": self.workload,
            "split": self.split, "n_cases": self.n_cases, "seconds": self.seconds,
            "seconds_instrumented": self.seconds_instrumented, "overhead": self.overhead,
            "case_seconds": list(self.case_seconds), "case_cpu_seconds": list(self.case_cpu_seconds),
            "contention": self.contention, "joules": self.joules,
            "energy_source": self.energy_source, "estimated": self.estimated,
            "sites": [s.to_dict() for s in self.sites],
        }


# --- instrumentation -----------------------------------------------------------------------

class _Tally:
    """What one site did in instrumented sweeps: time, entries, iterations per entry."""

    __slots__ = ("seconds", "entries", "iterations", "trips", "depth", "since")

    def __init__(self) -> None:
        self.seconds = 0.0
        self.entries = 0
        self.iterations = 0
        self.trips: Counter[int] = Counter()
        self.depth = 0  # active entries (a recursive loop is timed once, at the outermost)
        self.since: float | None = None  # a native site's last ak.active look-up


class _Watched(Mapping[str, Knob]):
    """The knobs of an instrumented run: none (every site exact), but each look-up is noted,
    which is when a native site (``ak.active``) or a memo/precision call begins."""

    def __init__(self, tallies: dict[str, _Tally], calls: frozenset[str]) -> None:
        self._tallies = tallies
        self._calls = calls  # sites whose every look-up is one call (memo, precision, param)

    def __getitem__(self, site_id: str) -> Knob:
        raise KeyError(site_id)

    def get(self, site_id: str, default: Any = None) -> Any:
        tally = self._tallies.get(site_id)
        if tally is None:
            tally = self._tallies[site_id] = _Tally()
        tally.since = time.perf_counter()
        if site_id in self._calls:
            tally.entries += 1
        return default

    def __iter__(self) -> Iterator[str]:
        return iter(())

    def __len__(self) -> int:
        return 0


class _TimedLoop:
    """A loop site's stand-in for its perforation state: runs every iteration, timing the entry."""

    __slots__ = ("_tally",)

    def __init__(self, tally: _Tally) -> None:
        self._tally = tally

    def apply(self, iterable: Iterable[Any], permit: bool = False) -> Iterator[Any]:
        return self._timed(iterable)

    def enter(self, iterable: Iterable[Any]) -> tuple[Iterator[Any], int, None]:
        """A for statement's entry: every iteration, timed; its loop needs nothing more."""
        return self._timed(iterable), -1, None

    def _timed(self, iterable: Iterable[Any]) -> Iterator[Any]:
        tally = self._tally
        tally.depth += 1
        n = 0
        start = time.perf_counter()
        try:
            for item in iterable:
                n += 1
                yield item
        finally:  # also when the loop leaves early (the generator is closed)
            elapsed = time.perf_counter() - start
            tally.depth -= 1
            if tally.depth == 0:
                tally.seconds += elapsed
            tally.entries += 1
            tally.iterations += n
            tally.trips[n] += 1


class _TimedLoops(Loops):
    """The loop states of an instrumented run: each entry timed (none stored, none counted
    as a run's statistics)."""

    __slots__ = ("tally",)
    tally: Callable[[str], _Tally]

    def __missing__(self, site_id: str) -> _TimedLoop:  # type: ignore[override]
        return _TimedLoop(self.tally(site_id))


class _InstrumentedRun(Run):
    """A `Run` with no approximation whose loop sites are timed and native sites observed."""

    __slots__ = ("tallies",)

    def __init__(self) -> None:
        super().__init__(Config({}))
        self.tallies: dict[str, _Tally] = {}
        calls = frozenset(s.id for s in REGISTRY.all() if s.kind in (MEMO, PRECISION, PARAM))
        self.knobs = _Watched(self.tallies, calls)
        self.loops = _TimedLoops()
        self.loops.tally = self._tally

    def _tally(self, site_id: str) -> _Tally:
        tally = self.tallies.get(site_id)
        if tally is None:
            tally = self.tallies[site_id] = _Tally()
        return tally


    def call(self, site_id: str, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> T:
        """A memo or precision site's call, or an approximable function's body: timed
        inclusively (a recursive call once, at the outermost)."""
        tally = self._tally(site_id)
        tally.depth += 1
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            tally.depth -= 1
            if tally.depth == 0:
                tally.seconds += time.perf_counter() - start

    def counts(self, site_id: str) -> SiteStats:
        """Called by ``ak.record``: a native site's call ends here (timed since its look-up)."""
        tally = self._tally(site_id)
        if tally.since is not None:
            tally.seconds += time.perf_counter() - tally.since
            tally.since = None
        return _Recorder(tally)  # type: ignore[return-value]


class _Recorder:
    """What ``ak.record`` adds to: a native site's entries and iterations (run + skipped)."""

    __slots__ = ("_tally",)

    def __init__(self, tally: _Tally) -> None:
        self._tally = tally

    def __getattr__(self, name: str) -> int:
        return 0

    def __setattr__(self, name: str, value: int) -> None:
        if name == "_tally":
            object.__setattr__(self, name, value)
        elif name == "entries":
            self._tally.entries += value
        elif name in ("executed", "skipped"):
            self._tally.iterations += value


# --- the measurement -----------------------------------------------------------------------

def hotspots(
    workload: Workload, *, meter: energy.Meter | None = None, repeats: int = 3,
    min_window_s: float = 0.05, split: str = TRAIN, levels: Mapping[str, Sequence[Knob]] | None = None,
) -> Hotspots:
    """Measure where an exact run of ``workload``'s ``split`` cases spends its time, per site.

    ``levels`` (site -> levels a study would try; default each site's own) set the potential:
    the site's share times the largest fraction of its iterations one of them skips.
    """
    meter = meter if meter is not None else energy.auto()
    cases = cases_of(workload, split)
    for i in range(len(cases)):  # warm-up (caches, JIT) and a clear error if exact fails
        run_exact(workload, split, i)

    def sweep() -> None:
        for case in cases:
            workload.run(case)

    baseline = energy.measure(sweep, meter=meter, repeats=repeats, min_window_s=min_window_s)
    case_seconds, case_cpu_seconds = zip(*(_case_seconds(workload, case) for case in cases), strict=True)
    run, sweeps, elapsed, plain, instrumented, contention = _interleaved(workload, cases)
    known = {s.id: s for s in workload_sites_or_none(workload)}
    ids = list(known) + sorted(set(run.tallies) - set(known))
    per_sweep = elapsed / sweeps
    rows = []
    for site_id in ids:
        site = known.get(site_id) or _registered(site_id)
        if site is None or site.kind == ENDORSE:
            continue
        tally = run.tallies.get(site_id) or _Tally()
        timer = run.tallies.get(_timed_as(site)) or _Tally()
        timed = site.kind == LOOP or timer.seconds > 0
        seconds = timer.seconds / sweeps if timed else None
        share = None if seconds is None or per_sweep <= 0 else min(1.0, seconds / per_sweep)
        row = SiteHotspot(
            site=site_id, kind=site.kind, where=site.where, seconds=seconds, share=share,
            joules=None if share is None or baseline.joules is None else share * baseline.joules,
            entries=tally.entries // sweeps, iterations=tally.iterations // sweeps,
            trips={m: n // sweeps for m, n in tally.trips.items()}, in_workload=site_id in known,
        )
        site_levels = (levels or {}).get(site_id, site.levels)
        rows.append(_with_potential(row, site_levels))
    rows.sort(key=lambda r: (not r.ran, -(r.share if r.share is not None else -1.0), r.site))
    return Hotspots(
        workload=workload.name, split=split, n_cases=len(cases), seconds=plain,
        seconds_instrumented=instrumented, case_seconds=case_seconds,
        case_cpu_seconds=case_cpu_seconds, contention=contention, joules=baseline.joules,
        energy_source=baseline.source, estimated=baseline.estimated, sites=tuple(rows),
    )


def _timed_as(site: Site) -> str:
    """Whose time is a site's: a param's is the time of the approximable function that reads
    it (the site id without its label); every other site's is its own."""
    return site.id.rpartition(":")[0] if site.kind == PARAM else site.id


def workload_sites_or_none(workload: Workload) -> list[Site]:
    """The workload's own sites (empty when it names none and its module defines none)."""
    from approxkit.explore.errors import ExploreError

    try:
        return workload_sites(workload)
    except ExploreError:
        return []


def _registered(site_id: str) -> Site | None:
    try:
        return REGISTRY.get(site_id)
    except Exception:  # noqa: BLE001 - a look-up of an id nobody declared: not a site
        return None


def _interleaved(workload: Workload, cases: Sequence[Any]
                 ) -> tuple[_InstrumentedRun, int, float, float, float, float]:
    """Plain and instrumented sweeps, alternating, until both have run `INSTRUMENTED_WINDOW_S`
    (at least three of each): the run, the instrumented sweeps, their total seconds, the
    fastest plain and instrumented sweep (the least disturbed by other load on the machine),
    and the contention: wall time per CPU second over all the sweeps (at least 1: a workload
    that computes on several threads uses more CPU than wall time, and is not scaled)."""
    run = _InstrumentedRun()
    plain: list[float] = []
    timed: list[float] = []
    cpu_start = time.process_time()
    while len(timed) < 3 or sum(timed) < INSTRUMENTED_WINDOW_S or sum(plain) < INSTRUMENTED_WINDOW_S:
        start = time.perf_counter()
        for case in cases:
            workload.run(case)
        plain.append(time.perf_counter() - start)
        token = CURRENT.set(run)
        try:
            start = time.perf_counter()
            for case in cases:
                workload.run(case)
            timed.append(time.perf_counter() - start)
        finally:
            CURRENT.reset(token)
    cpu = time.process_time() - cpu_start
    wall = sum(plain) + sum(timed)
    contention = max(1.0, wall / cpu) if cpu > 0 else 1.0
    return run, len(timed), sum(timed), min(plain), min(timed), contention


def _case_seconds(workload: Workload, case: Any, window: float = 0.01) -> tuple[float, float]:
    """One case's exact run time, wall and CPU: the medians of five short windows."""
    walls, cpus = [], []
    for _ in range(5):
        calls, start, cpu_start = 0, time.perf_counter(), time.process_time()
        while True:
            workload.run(case)
            calls += 1
            elapsed = time.perf_counter() - start
            if elapsed >= window:
                break
        walls.append(elapsed / calls)
        cpus.append((time.process_time() - cpu_start) / calls)
    return statistics.median(walls), statistics.median(cpus)


def _with_potential(row: SiteHotspot, levels: Sequence[Knob]) -> SiteHotspot:
    """The row with its potential: share x the largest fraction of iterations a level skips
    (memo: its whole share, a hit skips the call)."""
    if row.share is None or not row.ran:
        return row
    if row.kind == MEMO:
        return _replace(row, potential=row.share)
    fractions = [
        skipped / row.iterations for knob in levels
        if (skipped := row.skipped_by(knob)) is not None and row.iterations
    ]
    return _replace(row, potential=row.share * max(fractions)) if fractions else row


def _replace(row: SiteHotspot, **changes: Any) -> SiteHotspot:
    import dataclasses

    return dataclasses.replace(row, **changes)
