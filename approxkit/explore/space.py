"""The search space: which sites a study varies and the levels each may take.

A version of the program is a `Config` giving some sites a non-exact level; the exact program
is the baseline every version is measured against and is not itself a point of the space.
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from approxkit.config import Config
from approxkit.errors import ConfigError
from approxkit.explore.errors import ExploreError
from approxkit.knobs import Knob
from approxkit.sites import REGISTRY, Site
from approxkit.workload import Workload

#: How a `Dimension` note starts for a level that skips exactly what an earlier level skips.
SAME_AS = "skips the same iterations as"


@dataclass(frozen=True)
class Dimension:
    """One site and its non-exact levels, in the order a search climbs them. ``notes`` are
    (level text, reason) pairs for levels known before measuring not to pay (a loop level that
    skips nothing at the real trip count, a site that never runs): they are measured and shown
    but not combined with other sites nor recommended."""

    site: str
    levels: tuple[Knob, ...]
    notes: tuple[tuple[str, str], ...] = ()

    def note(self, level: Knob) -> str | None:
        text = str(level)
        return next((reason for lv, reason in self.notes if lv == text), None)

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {"site": self.site, "levels": [str(level) for level in self.levels]}
        if self.notes:
            data["notes"] = {level: reason for level, reason in self.notes}
        return data


@dataclass(frozen=True)
class Space:
    """The sites a study varies. `grid` enumerates every combination (each site exact or at
    one of its levels), leaving out the all-exact baseline."""

    dimensions: tuple[Dimension, ...]

    def __post_init__(self) -> None:
        if not self.dimensions:
            raise ExploreError("the search space is empty; name at least one site with levels")

    @property
    def sites(self) -> tuple[str, ...]:
        return tuple(d.site for d in self.dimensions)

    @property
    def grid_size(self) -> int:
        size = 1
        for d in self.dimensions:
            size *= len(d.levels) + 1
        return size - 1

    def grid(self) -> Iterator[Config]:
        """Every version: the product of (exact, level...) over the sites, baseline excluded."""
        choices = [[None, *d.levels] for d in self.dimensions]
        for combo in itertools.product(*choices):
            knobs = {d.site: k for d, k in zip(self.dimensions, combo, strict=True) if k is not None}
            if knobs:
                yield Config(knobs)

    def to_dict(self) -> dict[str, Any]:
        return {"dimensions": [d.to_dict() for d in self.dimensions]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Space:
        return cls(tuple(
            Dimension(d["site"], tuple(Knob.parse(k) for k in d["levels"]),
                      tuple(sorted(d.get("notes", {}).items())))
            for d in data["dimensions"]
        ))

    def notes_of(self, config: Config) -> tuple[str, ...]:
        """The reasons, known before measuring, that ``config`` cannot pay (see `Dimension`)."""
        out = []
        for dim in self.dimensions:
            knob = config.knobs.get(dim.site)
            reason = None if knob is None else dim.note(knob)
            if reason is not None:
                out.append(f"{dim.site.rpartition(':')[2]}={knob}: {reason}")
        return tuple(out)

    @classmethod
    def of(cls, levels: dict[str, Sequence[Knob | str]]) -> Space:
        """A space from ``{site id: [level, ...]}``, checked against the registered sites."""
        dims = []
        for site_id, site_levels in levels.items():
            site = lookup_site(site_id)
            dims.append(Dimension(site.id, _checked_levels(site, site_levels)))
        return cls(tuple(dims))


def lookup_site(site_id: str) -> Site:
    """The registered site ``site_id``, importing the module that defines it when needed."""
    try:
        return REGISTRY.get(site_id)
    except ConfigError:
        _import_owner(site_id)
        return REGISTRY.get(site_id)  # raises the registry's error (with suggestions)


def _import_owner(site_id: str) -> None:
    import importlib

    parts = site_id.rpartition(":")[0].split(".")
    for end in range(len(parts), 0, -1):
        name = ".".join(parts[:end])
        if name in sys.modules:
            return
        try:
            importlib.import_module(name)
        except ImportError:
            continue
        return


def _checked_levels(site: Site, levels: Sequence[Knob | str]) -> tuple[Knob, ...]:
    parsed: list[Knob] = []
    for level in levels:
        knob = Knob.parse(level)
        site.check(knob)
        if not knob.is_exact and knob not in parsed:
            parsed.append(knob)
    if not parsed:
        raise ExploreError(
            f"site {site.id!r} has no non-exact levels to try; give them with --levels "
            "(e.g. --levels modulo:0.2,modulo:0.5)"
        )
    return tuple(parsed)


def workload_sites(workload: Workload) -> list[Site]:
    """The sites a workload varies: its declared ``sites``, else the unblocked sites of the
    module that defines its ``run`` function."""
    if workload.sites is not None:
        return [lookup_site(s) for s in workload.sites]
    module = getattr(workload.run, "__module__", None)
    found = [s for s in REGISTRY.under(module) if not s.blockers] if module else []
    if not found:
        raise ExploreError(
            f"workload {workload.name!r} names no sites and module {module!r} of its run function "
            "defines none; give Workload(sites=[...]) or --sites ID,.."
        )
    return found


def build_space(
    workload: Workload,
    sites: Sequence[str] | None = None,
    levels: Sequence[Knob | str] | None = None,
) -> Space:
    """The space of a study: ``sites`` (default: the workload's) each with ``levels`` (default:
    each site's own levels). Named sites must take every level given (else `ConfigError`);
    the workload's own sites take those of the levels that fit their kind, and a site that
    fits none is left out (``--levels modulo:0.5`` varies the loops, not a param site)."""
    if sites:
        chosen = [lookup_site(s) for s in sites]
        dims = {site.id: Dimension(site.id, _checked_levels(site, levels or site.levels))
                for site in chosen}
        return Space(tuple(dims.values()))
    if not levels:
        return Space(tuple(
            Dimension(site.id, _checked_levels(site, site.levels)) for site in workload_sites(workload)
        ))
    knobs = [Knob.parse(level) for level in levels]
    fitting = []
    for site in workload_sites(workload):
        fit = [k for k in knobs if site.kind in k.site_kinds]
        if fit:
            fitting.append(Dimension(site.id, _checked_levels(site, fit)))
    if not fitting:
        raise ExploreError(
            f"no site of workload {workload.name!r} takes the levels {', '.join(map(str, knobs))}"
        )
    return Space(tuple(fitting))


def parse_list(text: str | None, option: str = "list") -> list[str] | None:
    """``"a,b"`` -> ``["a", "b"]`` (for --sites/--levels); None -> None. Text that names
    nothing (``""``, ``","``) is a `ConfigError`, not the default."""
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise ConfigError(f"{option} {text!r} names nothing; allowed: one or more items "
                          "separated by commas (leave the option out for the default)")
    return items
