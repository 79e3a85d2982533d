"""The study as a PNG: speedup and energy saving per version, error per version, the Pareto front."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from approxkit.explore.model import Study
from approxkit.render.labels import energy_provenance, report_split, version_label

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def plot_study(study: Study, path: str | Path) -> Path:
    """Write the three panels to ``path`` (PNG, matplotlib's Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = study_figure(study)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def study_figure(study: Study) -> Figure:
    """The study's three panels: speedup and energy saving per version (bars and points, one
    category per version, never a line between versions), error per version, and the Pareto
    front with each point labelled by its version. One legend, below the panels, holds every
    series; the energy meter's provenance is its title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    versions = study.versions
    labels = [version_label(study, v) for v in versions]
    xs = [float(i) for i in range(len(versions))]
    fig, (ax_gain, ax_err, ax_front) = plt.subplots(1, 3, figsize=(16, 5.4), layout="constrained")
    fig.suptitle(f"{study.workload} ({study.strategy} search)", fontsize=11)

    speed = [v.speedup for v in versions]
    ax_gain.bar(*_present(xs, speed), width=0.6, color="tab:blue", label="speedup (bar: 95 % interval)")
    ax_gain.errorbar(*_with_bars(xs, speed, [v.speedup_interval for v in versions]),
                     fmt="none", ecolor="#333333", capsize=3)
    ax_gain.axhline(1.0, color="#333333", lw=0.9, ls="--", label="exact speed (1×)")
    ax_gain.set_ylabel("speedup vs exact (×)")
    ax_save = ax_gain.twinx()
    saving = [None if v.energy_saving is None else 100 * v.energy_saving for v in versions]
    iv = [None if v.energy_saving_interval is None else
          (100 * v.energy_saving_interval[0], 100 * v.energy_saving_interval[1]) for v in versions]
    ax_save.errorbar(*_with_bars(xs, saving, iv), fmt="D", color="tab:green", capsize=3,
                     label="energy saving (%)")
    ax_save.set_ylabel("energy saving vs exact (%)")
    ax_gain.set_title(f"Speedup and energy saving, {report_split(study)} cases")

    ax_err.plot(*_present(xs, [v.mean_error for v in versions]), "o", color="tab:red",
                label="mean error")
    ax_err.set_ylabel("mean error (workload quality)")
    ax_deg = ax_err.twinx()
    ax_deg.plot(xs, [v.pct_degraded for v in versions], "^", color="tab:orange", label="% degraded")
    ax_deg.plot(xs, [v.pct_failed for v in versions], "x", color="black", label="% failed")
    ax_deg.set_ylabel("% of cases")
    ax_err.set_title(f"Error per version, {report_split(study)} cases")
    for ax in (ax_gain, ax_err):
        ax.set_xticks(xs, labels, rotation=45 if len(versions) > 4 else 0,
                      ha="right" if len(versions) > 4 else "center", fontsize=8)
        ax.set_xlabel("version")

    _front_panel(ax_front, study)
    handles = [h for ax in (ax_gain, ax_save, ax_err, ax_deg, ax_front)
               for h in ax.get_legend_handles_labels()[0]]
    fig.legend(handles=handles, loc="outside lower center", ncol=6, fontsize=8, frameon=False,
               title=f"Energy: {energy_provenance(study).removeprefix('energy: ')}",
               title_fontsize=8)
    return fig


def _front_panel(ax: Axes, study: Study) -> None:
    goal = study.goal
    cost_name = study.measure
    groups: dict[str, list[tuple[float, float]]] = {"front": [], "other": [], "rejected": []}
    best: tuple[float, float] | None = None
    for v in study.versions:
        point = _point(goal.cost(v.train), v.train.mean_error)
        if point is None:
            continue
        groups["rejected" if v.rejected else "front" if v.on_front else "other"].append(point)
        ax.annotate(version_label(study, v), point, xytext=(4, 4), textcoords="offset points",
                    fontsize=7, color="#333333")
        if v.recommended:
            best = point
    ax.scatter(*_xy(groups["other"]), color="grey", label="dominated")
    front = sorted(groups["front"] + [(1.0, 0.0)])
    ax.plot(*_xy(front), "o-", color="tab:blue", label="Pareto front (with exact)")
    ax.annotate("exact", (1.0, 0.0), xytext=(4, 4), textcoords="offset points", fontsize=7)
    if groups["rejected"]:
        ax.scatter(*_xy(groups["rejected"]), marker="x", color="red", s=60,
                   label="rejected by a constraint")
    if best is not None:
        ax.scatter([best[0]], [best[1]], marker="*", s=250, color="gold", edgecolor="black",
                   zorder=5, label="recommended")
    ax.set_xlabel(f"{cost_name} relative to exact (lower is better)")
    ax.set_ylabel("mean error (train cases)")
    ax.set_title("Pareto front (train cases), points labelled by version")


def _point(cost: float | None, error: float | None) -> tuple[float, float] | None:
    return None if cost is None or error is None else (cost, error)


def _xy(points: list[tuple[float, float]]) -> tuple[list[float], list[float]]:
    return [p[0] for p in points], [p[1] for p in points]


def _present(xs: list[float], ys: list[float | None]) -> tuple[list[float], list[float]]:
    pairs = [(x, y) for x, y in zip(xs, ys, strict=True) if y is not None]
    return [p[0] for p in pairs], [p[1] for p in pairs]


def _with_bars(
    xs: list[float], ys: list[float | None], intervals: list[tuple[float, float] | None]
) -> tuple[list[float], list[float], list[list[float]]]:
    keep = [(x, y, iv) for x, y, iv in zip(xs, ys, intervals, strict=True) if y is not None]
    lows = [y - (iv[0] if iv else y) for _, y, iv in keep]
    highs = [(iv[1] if iv else y) - y for _, y, iv in keep]
    return [k[0] for k in keep], [k[1] for k in keep], [lows, highs]
