"""The study as a rich table: the paper's Table 1 columns plus energy, error and verdicts."""

from __future__ import annotations

from rich.markup import escape
from rich.table import Table

from approxkit.explore.model import Study, VersionResult
from approxkit.render.labels import (
    energy_provenance,
    fmt_error,
    fmt_saving,
    fmt_speedup,
    report_split,
    version_label,
)

EVIDENCE_CHARS = 160


def study_table(study: Study) -> Table:
    """One row per version: speedup and energy saving (95 % interval), mean error, % of cases
    degraded, % failed, fallbacks, verdict; ★ marks the recommended version, • the front."""
    split = report_split(study)
    n = study.settings.get("n_test" if split == "test" else "n_train", "?")
    title = (
        f"{study.workload}: {study.strategy} search, {len(study.versions)} version{'' if len(study.versions) == 1 else 's'}, "
        f"{split} cases ({n})" + ("" if study.complete else " [yellow](incomplete)[/]")
    )
    table = Table(title=title, caption=escape(caption(study)), caption_justify="left")
    table.add_column("", no_wrap=True)
    table.add_column("version", no_wrap=True)
    table.add_column("speedup\n[95 %]", justify="right", no_wrap=True)
    table.add_column("energy saving\n[95 %]", justify="right", no_wrap=True)
    table.add_column("mean\nerror", justify="right", no_wrap=True)
    table.add_column("%\ndegraded", justify="right")
    table.add_column("%\nfailed", justify="right")
    table.add_column("fall-\nbacks", justify="right")
    table.add_column("verdict", overflow="fold", min_width=8)
    for v in study.versions:
        m = v.metrics
        table.add_row(
            "★" if v.recommended else "•" if v.on_front else "",
            escape(version_label(study, v)),
            fmt_speedup(m.speedup, m.speedup_interval).replace(" [", "\n["),
            fmt_saving(m.energy_saving, m.energy_saving_interval).replace(" [", "\n["),
            fmt_error(m.mean_error),
            f"{m.pct_degraded:.0f}",
            f"{m.pct_failed:.0f}",
            str(m.fallbacks),
            verdict_text(v),
            style="red" if v.rejected else None,
        )
    return table


def verdict_text(version: VersionResult) -> str:
    rejected = [v for v in version.verdicts if not v.accepted]
    if rejected:
        return "REJECTED " + "; ".join(
            escape(f"{v.name}: {_short(v.evidence)}") for v in rejected
        )
    return "accepted" if version.verdicts else "-"


def caption(study: Study) -> str:
    s = study.settings
    lines = [
        f"speedup = exact/approx time summed over the cases (each the median of "
        f"{s.get('repeats')} interleaved repeats, windows >= {s.get('min_window_s')} s); "
        "[..] = 95 % bootstrap interval over repeats",
        energy_provenance(study),
        f"★ recommended (objective {study.goal.objective}, max error {study.goal.max_error}, "
        f"max failed {100 * study.goal.max_failed:.0f} %), • Pareto front; both decided on the "
        "train cases",
    ]
    return "\n".join(lines)


def recommendation_text(study: Study) -> str:
    """One line naming the recommended version (or why there is none)."""
    best = study.recommended
    budget = study.goal.max_error
    under = "with no error budget" if budget is None else f"under max error {budget:g}"
    if best is None:
        return f"no version is recommended {under}: none saves within the budgets and constraints"
    m = best.metrics
    text = (
        f"recommended {under}: {version_label(study, best)} ({best.config.to_json(indent=None)}) "
        f"speedup {fmt_speedup(m.speedup, m.speedup_interval)}, "
        f"energy saving {fmt_saving(m.energy_saving, m.energy_saving_interval)}, "
        f"mean error {fmt_error(m.mean_error)}"
    )
    if budget is not None and best.test is not None and (best.test.mean_error or 0) > budget:
        text += f" (note: on the test cases its mean error {best.test.mean_error:.4g} exceeds the budget)"
    return text


def _short(evidence: object) -> str:
    """Evidence in a table cell: its ``summary`` when it is a mapping that has one."""
    if isinstance(evidence, dict) and isinstance(evidence.get("summary"), str):
        evidence = evidence["summary"]
    text = evidence if isinstance(evidence, str) else str(evidence)
    return text if len(text) <= EVIDENCE_CHARS else text[: EVIDENCE_CHARS - 1] + "…"
