"""The study as a rich table: the paper's Table 1 columns plus energy, error and verdicts."""

from __future__ import annotations

from collections.abc import Callable

from rich.markup import escape
from rich.table import Table

from approxkit.explore.model import Study, VersionResult
from approxkit.explore.summary import Metrics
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
    degraded, % failed, fallbacks, verdict, notes; ★ marks the recommended version, • the front.
    With separate train cases every cell shows the train figure (what the search and the ★
    decided on) over the test figure."""
    both = any(v.test is not None for v in study.versions)
    s = study.settings
    cases = (f"train cases ({s.get('n_train', '?')}) over test cases ({s.get('n_test', '?')})"
             if both else f"{report_split(study)} cases ({s.get('n_train', '?')})")
    title = (
        f"{study.workload}: {study.strategy} search, {len(study.versions)} "
        f"version{'' if len(study.versions) == 1 else 's'}, {cases}"
        + ("" if study.complete else " [yellow](incomplete)[/]")
    )
    table = Table(title=title, caption=escape(caption(study)), caption_justify="left")
    table.add_column("", no_wrap=True)
    table.add_column("version", overflow="fold")
    if both:
        table.add_column("cases", no_wrap=True)
    table.add_column("speedup\n[95 %]", justify="right", no_wrap=True)
    table.add_column("energy saving\n[95 %]", justify="right", no_wrap=True)
    table.add_column("mean\nerror", justify="right", no_wrap=True)
    table.add_column("%\ndegraded", justify="right")
    table.add_column("%\nfailed", justify="right")
    table.add_column("fall-\nbacks", justify="right")
    table.add_column("verdict", overflow="fold", min_width=40 if any(v.verdicts for v in study.versions) else 8)
    noted = any(v.notes for v in study.versions)
    if noted:
        table.add_column("cannot pay", overflow="fold", min_width=20, max_width=30)
    for v in study.versions:
        splits = [m for m in (v.train, v.test) if m is not None] if both else [v.metrics]

        def cell(text: Callable[[Metrics], str], splits: list[Metrics] = splits) -> str:
            return "\n".join(text(m) for m in splits)

        row = [
            "★" if v.recommended else "•" if v.on_front else "",
            escape(version_label(study, v)),
            *(["\n".join(m.split for m in splits)] if both else []),
            cell(lambda m: fmt_speedup(m.speedup, m.speedup_interval)),
            cell(lambda m: fmt_saving(m.energy_saving, m.energy_saving_interval)),
            cell(lambda m: fmt_error(m.mean_error)),
            cell(lambda m: f"{m.pct_degraded:.0f}"),
            cell(lambda m: f"{m.pct_failed:.0f}"),
            cell(lambda m: str(m.fallbacks)),
            verdict_text(v),
            *([escape("; ".join(note.partition(": ")[2] for note in v.notes))] if noted else []),
        ]
        style = "red" if v.rejected else "dim" if v.notes else None
        table.add_row(*row, style=style, end_section=both)
    return table


def verdict_text(version: VersionResult) -> str:
    rejected = [v for v in version.verdicts if not v.accepted]
    if rejected:
        return "REJECTED " + "; ".join(
            escape(f"{v.name}: {_short(v.evidence)}") for v in rejected
        )
    return "accepted" if version.verdicts else "-"


def _objective(study: Study) -> str:
    """The objective as minimised: the one asked for, or time with the reason."""
    if study.measure == study.goal.objective:
        return study.goal.objective
    return f"{study.measure}: no energy measured"


def caption(study: Study) -> str:
    s = study.settings
    lines = [
        f"speedup = exact/approx time summed over the cases (each the median of "
        f"{s.get('repeats')} interleaved repeats, windows >= {s.get('min_window_s')} s); "
        "[..] = 95 % bootstrap interval over repeats",
        energy_provenance(study),
        f"★ recommended (objective {_objective(study)}, "
        f"{'no max error' if study.goal.max_error is None else f'max error {study.goal.max_error:g}'}, "
        f"max failed {100 * study.goal.max_failed:.0f} %), • Pareto front; both decided on the "
        "train cases",
    ]
    if any(v.notes for v in study.versions):
        lines.append("cannot pay: a level that skips nothing at the loop's real trip count, a site "
                     "that never ran, or a level that alone costs more than exact; such versions "
                     "are never recommended")
    return "\n".join(lines)


def recommendation_text(study: Study) -> str:
    """Why nothing is recommended, or the recommended version with its train and test figures."""
    best = study.recommended
    budget = study.goal.max_error
    if budget is None:
        return ("no version is recommended: no error bound was given; give --max-error E "
                "(or the workload's max_error) to choose one")
    under = f"under max error {budget:g}"
    if best is None:
        return (f"no version is recommended {under}: none saves within the budgets and "
                "constraints (and without a reason it cannot pay)")
    n_train = study.settings.get("n_train", "?")
    text = (
        f"recommended {under} (chosen on the {n_train} train cases): {version_label(study, best)} "
        f"({best.config.to_json(indent=None)}); train: {_figures(best.train)}"
    )
    if best.test is not None:
        text += f"; test ({study.settings.get('n_test', '?')} cases): {_figures(best.test)}"
        if (best.test.mean_error or 0) > budget:
            text += f" (note: on the test cases its mean error {best.test.mean_error:.4g} exceeds the budget)"
    return text


def _figures(m: Metrics) -> str:
    return (f"speedup {fmt_speedup(m.speedup, m.speedup_interval)}, "
            f"energy saving {fmt_saving(m.energy_saving, m.energy_saving_interval)}, "
            f"mean error {fmt_error(m.mean_error)}")


def _short(evidence: object) -> str:
    """Evidence in a table cell: its ``summary`` when it is a mapping that has one."""
    if isinstance(evidence, dict) and isinstance(evidence.get("summary"), str):
        evidence = evidence["summary"]
    text = evidence if isinstance(evidence, str) else str(evidence)
    return text if len(text) <= EVIDENCE_CHARS else text[: EVIDENCE_CHARS - 1] + "…"
