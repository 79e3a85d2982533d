"""The study as a PNG: speedup and energy saving vs level, error vs level, the Pareto front."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from approxkit.explore.model import Study
from approxkit.render.labels import energy_provenance, report_split, single_rate, version_label

if TYPE_CHECKING:
    from matplotlib.axes import Axes


def plot_study(study: Study, path: str | Path) -> Path:
    """Write the three panels to ``path`` (PNG, matplotlib's Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    versions = study.versions
    rates = [single_rate(study, v) for v in versions]
    numeric = bool(versions) and all(r is not None for r in rates)
    xs: list[float] = [float(r) if numeric and r is not None else float(i) for i, r in enumerate(rates)]
    xlabel = "approximation rate" if numeric else "version"
    fig, (ax_gain, ax_err, ax_front) = plt.subplots(1, 3, figsize=(16, 5), constrained_layout=True)
    fig.suptitle(f"{study.workload} ({study.strategy} search) — {energy_provenance(study)}", fontsize=10)

    speed = [v.speedup for v in versions]
    ax_gain.errorbar(*_with_bars(xs, speed, [v.speedup_interval for v in versions]),
                     fmt="o-", color="tab:blue", capsize=3, label="speedup")
    ax_gain.axhline(1.0, color="grey", lw=0.8, ls=":")
    ax_gain.set_xlabel(xlabel)
    ax_gain.set_ylabel("speedup vs exact (×)", color="tab:blue")
    ax_save = ax_gain.twinx()
    saving = [None if v.energy_saving is None else 100 * v.energy_saving for v in versions]
    iv = [None if v.energy_saving_interval is None else
          (100 * v.energy_saving_interval[0], 100 * v.energy_saving_interval[1]) for v in versions]
    ax_save.errorbar(*_with_bars(xs, saving, iv), fmt="s--", color="tab:green", capsize=3,
                     label="energy saving")
    ax_save.set_ylabel("energy saving vs exact (%)", color="tab:green")
    ax_gain.set_title(f"speedup and energy saving, {report_split(study)} cases (95 % interval)")

    errors = [v.mean_error for v in versions]
    ax_err.plot(*_present(xs, errors), "o-", color="tab:red", label="mean error")
    ax_err.set_xlabel(xlabel)
    ax_err.set_ylabel("mean error (workload quality)")
    ax_deg = ax_err.twinx()
    ax_deg.plot(xs, [v.pct_degraded for v in versions], "^:", color="tab:orange", label="% degraded")
    ax_deg.plot(xs, [v.pct_failed for v in versions], "x:", color="black", label="% failed")
    ax_deg.set_ylabel("% of cases")
    ax_deg.legend(loc="upper left", fontsize=8)
    ax_err.set_title(f"error vs level, {report_split(study)} cases")

    _front_panel(ax_front, study)
    if not numeric:
        for ax in (ax_gain, ax_err):
            ax.set_xticks(xs, [version_label(study, v) for v in versions], rotation=60,
                          ha="right", fontsize=7)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _front_panel(ax: Axes, study: Study) -> None:
    goal = study.goal
    cost_name = "energy" if goal.objective == "energy" and any(
        v.train.energy_saving is not None for v in study.versions) else "time"
    groups: dict[str, list[tuple[float, float]]] = {"front": [], "other": [], "rejected": []}
    best: tuple[float, float] | None = None
    for v in study.versions:
        point = _point(goal.cost(v.train), v.train.mean_error)
        if point is None:
            continue
        groups["rejected" if v.rejected else "front" if v.on_front else "other"].append(point)
        if v.recommended:
            best = point
    ax.scatter(*_xy(groups["other"]), color="grey", label="dominated")
    front = sorted(groups["front"] + [(1.0, 0.0)])
    ax.plot(*_xy(front), "o-", color="tab:blue", label="Pareto front (with exact)")
    if groups["rejected"]:
        ax.scatter(*_xy(groups["rejected"]), marker="x", color="red", s=60,
                   label="rejected by a constraint")
    if best is not None:
        ax.scatter([best[0]], [best[1]], marker="*", s=250, color="gold", edgecolor="black",
                   zorder=5, label="recommended")
    ax.set_xlabel(f"{cost_name} relative to exact (lower is better)")
    ax.set_ylabel("mean error (train cases)")
    ax.set_title("Pareto front (train cases)")
    ax.legend(fontsize=8)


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
