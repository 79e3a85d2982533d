"""The active approximation: which config is in force for this thread or task, and its statistics.

`use` puts a config in force in the current context only (contextvars): a config active in one
thread never reaches another, and asyncio tasks inherit the config of the task that made them.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any, TypeVar

from approxkit.config import Config
from approxkit.knobs import Exact, Knob
from approxkit.perforation import UNPERFORATED, LoopPerforation, Unperforated

_EXACT = Exact()
T = TypeVar("T")


@dataclass(slots=True)
class SiteStats:
    """What one site did during a run (`Run.stats` hands out copies: changing one changes nothing)."""

    executed: int = 0
    skipped: int = 0
    hits: int = 0
    misses: int = 0
    fallbacks: int = 0
    entries: int = 0


_NOTHING = SiteStats()


class Stats(dict[str, SiteStats]):
    """Site id -> `SiteStats`; a site that did nothing reads as all zeros."""

    def __missing__(self, site_id: str) -> SiteStats:
        return SiteStats()


class Loops(dict[str, LoopPerforation]):
    """A run's perforation state per loop site, made on first use (``loops[site_id]``); a site
    its knobs do not name is `UNPERFORATED` (not stored). A perforated for statement looks its
    site up here itself (see `approxkit.discovery`), so a loop entry costs one call."""

    __slots__ = ("knobs",)
    knobs: Mapping[str, Knob]

    def __missing__(self, site_id: str) -> LoopPerforation | Unperforated:
        knob = self.knobs.get(site_id)
        if knob is None:
            return UNPERFORATED
        loop = self[site_id] = LoopPerforation(site_id, knob)
        return loop


class Run:
    """One activation of a config: its knobs, per-site state (perforation, memo caches), counts.

    Per-site state is made on first use, so activating a config costs little. ``exact`` is
    True when every knob is exact: such a run still counts, but endorse checks are skipped
    (an exact value needs no check) and params are their defaults. ``observed`` is True for
    an all-exact run of a subclass that watches every site (`approxkit.explore.hotspots`):
    only then do the calls of approximable functions, memo and precision sites go through
    `call` and params through ``knobs``; a plain run makes them directly."""

    __slots__ = ("config", "knobs", "exact", "observed", "loops", "_counts", "_memo")

    def __init__(self, config: Config) -> None:
        self.config = config
        self.knobs: Mapping[str, Knob] = config.knobs
        self.exact = config.is_exact
        self.observed = self.exact and type(self) is not Run
        self.loops = loops = Loops()
        loops.knobs = self.knobs
        self._counts: dict[str, SiteStats] = {}
        self._memo: dict[str, OrderedDict[Any, Any]] = {}

    def call(self, site_id: str, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> T:
        """``fn(*args, **kwargs)``, run exactly for ``site_id`` in an observed run (see
        `observed`): the call of a memo or precision site, or the body of an approximable
        function (site id: the function's id). A hook: `approxkit.explore.hotspots` times
        these. Other runs call such functions directly (no cost added to them)."""
        return fn(*args, **kwargs)

    def counts(self, site_id: str) -> SiteStats:
        counts = self._counts.get(site_id)
        if counts is None:
            counts = self._counts[site_id] = SiteStats()
        return counts

    def memo_cache(self, site_id: str) -> OrderedDict[Any, Any]:
        cache = self._memo.get(site_id)
        if cache is None:
            cache = self._memo[site_id] = OrderedDict()
        return cache

    def counted(self, site_id: str) -> SiteStats:
        """A snapshot of what ``site_id`` has done so far in this run (zeros before its first use)."""
        c = self._counts.get(site_id, _NOTHING)
        loop = self.loops.get(site_id)
        if loop is None:
            return SiteStats(c.executed, c.skipped, c.hits, c.misses, c.fallbacks, c.entries)
        return SiteStats(
            executed=c.executed + loop.executed,
            skipped=c.skipped + loop.skipped,
            hits=c.hits,
            misses=c.misses,
            fallbacks=c.fallbacks,
            entries=c.entries + loop.entries,
        )

    @property
    def stats(self) -> Stats:
        """A snapshot of every site's statistics so far."""
        out = Stats()
        for site_id in sorted(set(self._counts) | set(self.loops)):
            out[site_id] = self.counted(site_id)
        return out


CURRENT: ContextVar[Run | None] = ContextVar("approxkit_run", default=None)
_get = CURRENT.get  # bound once: the native-site API below runs on every call of a kernel


class use:  # noqa: N801 - a context manager used like a function: ``with ak.use(cfg) as run``
    """Put ``config`` in force for the current thread or task; ``as`` gives the `Run` (its stats).

    A plain class rather than a generator-based context manager: it is entered once per
    approximate call in measurements, so it must be cheap.
    """

    __slots__ = ("run", "_token")

    def __init__(self, config: Config | Mapping[str, Knob | str]) -> None:
        cfg = config if isinstance(config, Config) else Config(config)
        self.run = Run(cfg.validate())

    def __enter__(self) -> Run:
        self._token = CURRENT.set(self.run)
        return self.run

    def __exit__(self, exc_type: object, exc: object, traceback: object) -> None:
        CURRENT.reset(self._token)
        for loop in self.run.loops.values():  # the run's loops hold their last kept items
            loop.release()


@contextmanager
def exact() -> Iterator[None]:
    """Force exact execution in the current context, whatever config an outer block set."""
    token = CURRENT.set(None)
    try:
        yield
    finally:
        CURRENT.reset(token)


def active(site_id: str) -> Knob:
    """The knob in force for ``site_id`` in this context (``Exact()`` when none)."""
    run = _get()
    if run is None:
        return _EXACT
    return run.knobs.get(site_id, _EXACT)


def current_run() -> Run | None:
    """The `Run` in force in this context (its knobs and counts so far), or None when exact."""
    return CURRENT.get()


def counted(site_id: str) -> SiteStats:
    """What the active run has counted for ``site_id`` so far (a copy; zeros when no config is
    active). A native site whose count continues across calls (global modulo, random streams)
    starts from here."""
    run = CURRENT.get()
    return SiteStats() if run is None else run.counted(site_id)


def record(
    site_id: str,
    *,
    executed: int = 0,
    skipped: int = 0,
    hits: int = 0,
    misses: int = 0,
    entries: int = 1,
) -> None:
    """Add to a site's statistics; native sites call this. A no-op when no config is active."""
    run = _get()
    if run is None:
        return
    c = run._counts.get(site_id)
    if c is None:
        c = run.counts(site_id)
    c.executed += executed
    c.skipped += skipped
    if hits or misses:  # a loop site records neither: two additions saved on every call
        c.hits += hits
        c.misses += misses
    c.entries += entries


class _NoRun:
    """Where a perforated for statement looks its site up when no config is in force (an
    approximate version's loop inside ``with ak.exact():``): every site unperforated."""

    __slots__ = ()
    loops = Loops()
    loops.knobs = {}


#: See `_NoRun`: ``(CURRENT.get() or NO_RUN).loops[site_id]``.
NO_RUN = _NoRun()


def perforate(iterable: Iterable[Any], site_id: str, permit: bool = False) -> Iterable[Any]:
    """The iterations of a loop site that run under the active config, as one iterable."""
    run = _get()
    if run is None:
        return iterable
    return run.loops[site_id].apply(iterable, permit)
