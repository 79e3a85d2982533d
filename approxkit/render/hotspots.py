"""`Hotspots` as a rich table: share of time and energy per site, counts, potential."""

from __future__ import annotations

from rich.markup import escape
from rich.table import Table

from approxkit.explore.hotspots import Hotspots, SiteHotspot


def fmt_seconds(seconds: float | None) -> str:
    """A duration with a unit that keeps three significant digits (ns to s)."""
    if seconds is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f} %"


def hotspots_table(report: Hotspots, max_rows: int | None = None) -> Table:
    """One row per site, largest share first; sites that never ran last."""
    table = Table(
        title=f"{report.workload}: where an exact run of its {report.n_cases} {report.split} cases "
              "spends its time, per site",
        caption=escape(hotspots_caption(report)), caption_justify="left",
    )
    table.add_column("site", no_wrap=True, style="bold")
    table.add_column("kind")
    for name in ("share of\ntime", "energy\n(J/sweep)", "entries", "iterations", "per\niteration",
                 "potential"):
        table.add_column(name, justify="right", no_wrap=True)
    table.add_column("where", overflow="fold")
    rows = report.sites if max_rows is None else report.sites[:max_rows]
    for s in rows:
        table.add_row(
            escape(s.site), s.kind, _share_text(s),
            "-" if s.joules is None or not s.ran else f"{s.joules:.3g}",
            f"{s.entries:,}" if s.entries else "-",
            f"{s.iterations:,}" if s.kind == "loop" and s.entries else "-",
            fmt_seconds(s.seconds_per_iteration), _pct(s.potential), escape(s.where),
            style=None if s.ran else "dim",
        )
    return table


def _share_text(s: SiteHotspot) -> str:
    if not s.ran:
        return "never ran"
    if s.share is None:
        return "not timed"
    return _pct(s.share)


def hotspots_caption(report: Hotspots) -> str:
    energy = (
        ["energy: not measured (time-only meter)"] if report.joules is None else
        [f"energy: {report.energy_source}",
         f"a site's joules: the sweep's {report.joules:.3g} J times its share of the time "
         "(attributed, not metered per site)"]
    )
    return "\n".join([
        f"exact sweep over the cases: {fmt_seconds(report.seconds)} plain, "
        f"{fmt_seconds(report.seconds_instrumented)} instrumented (fastest of interleaved sweeps)",
        f"instrumentation overhead {100 * report.overhead:+.0f} %; shares are of the instrumented sweep",
        *energy,
        "times are inclusive: a loop's time contains the sites nested in it, so shares overlap",
        "memo and precision sites: the time inside their calls; a param: the time of the function "
        "that reads it (its value may change work elsewhere too); native sites: from their "
        "ak.active look-up to their ak.record",
        "potential = share x the largest fraction of its iterations a level skips at the real "
        "trip counts (memo: the whole share)",
    ])


def left_out_text(left: list[tuple[str, str]]) -> str:
    """``site (reason), ...`` for the sites a study leaves out."""
    return "; ".join(f"{site} ({reason})" for site, reason in left)
