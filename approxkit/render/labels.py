"""Short, readable names and numbers shared by the table and the plots."""

from __future__ import annotations

from approxkit.explore.model import Study, VersionResult
from approxkit.explore.summary import Interval


def version_label(study: Study, version: VersionResult) -> str:
    """The knob alone when the space has one site, else ``label=knob`` per site."""
    if len(study.space.dimensions) == 1:
        return ", ".join(str(k) for k in version.config.values()) or "exact"
    labels = [site.rpartition(":")[2] for site in study.space.sites]
    unique = len(set(labels)) == len(labels)
    return ", ".join(
        f"{site.rpartition(':')[2] if unique else site}={knob}" for site, knob in version.config.items()
    )


def fmt_speedup(value: float | None, interval: Interval | None) -> str:
    if value is None:
        return "-"
    text = f"{value:.2f}×"
    return text if interval is None else f"{text} [{interval[0]:.2f}–{interval[1]:.2f}]"


def fmt_saving(value: float | None, interval: Interval | None) -> str:
    if value is None:
        return "-"
    text = f"{100 * value:.1f} %"
    return text if interval is None else f"{text} [{100 * interval[0]:.1f}–{100 * interval[1]:.1f}]"


def fmt_error(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def energy_provenance(study: Study) -> str:
    m = study.meter
    if not m.source:
        return f"energy: meter {m.name!r}, none measured yet"
    if m.name == "none":
        return "energy: not measured (time-only meter 'none')"
    return f"energy: {m.source}"


def report_split(study: Study) -> str:
    """Which cases the shown numbers come from: test when any version was measured on them."""
    return "test" if any(v.test is not None for v in study.versions) else "train"
