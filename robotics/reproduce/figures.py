"""The reproduction's figures (PNG, matplotlib Agg), after the paper's Figures 5, 9-10 and 14."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from robotics.planning.grid import GridMap  # noqa: E402
from robotics.reproduce import paper  # noqa: E402
from robotics.reproduce.results import CaseRun, Table1, Table2Row  # noqa: E402

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def speedup_figure(tables: Sequence[Table1], path: Path) -> Path:
    """Speedup vs perforation rate: the paper's, ours against own exact and against the fastest."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    rates = sorted(paper.TABLE1)
    ax.plot(rates, [paper.TABLE1[r][0] for r in rates], "k--o", label="paper (its A*)")
    for colour, t in zip(COLOURS, tables, strict=False):
        measured = [(row.rate, row.speedup, row.speedup_vs_fastest) for row in t.rows
                    if row.rate is not None and row.speedup is not None
                    and row.speedup_vs_fastest is not None]
        xs = [m[0] for m in measured]
        ax.plot(xs, [m[1] for m in measured], "-o", color=colour, label=f"{t.variant} A*, vs its own exact")
        if t.variant != "tuned":
            ax.plot(xs, [m[2] for m in measured], ":s", color=colour,
                    label=f"{t.variant} A*, vs the fastest exact A*")
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xlabel("perforation rate")
    ax.set_ylabel("speedup (x, median over repeats)")
    ax.set_title(f"Speedup vs perforation rate (energy: {tables[0].energy_source})", fontsize=9)
    ax.legend(fontsize=8)
    return _save(fig, path)


def error_figure(tables: Sequence[Table1], path: Path) -> Path:
    """% cases with a longer path and % failures vs rate (the paper's Figures 5b and 14a)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    rates = sorted(paper.TABLE1)
    for ax, index, what in ((axes[0], 1, "% cases with a longer path"), (axes[1], 2, "% cases where A* fails")):
        ax.plot(rates, [paper.TABLE1[r][index] for r in rates], "k--o", label="paper")
        for colour, t in zip(COLOURS, tables, strict=False):
            rows = [row for row in t.rows if row.rate is not None]
            ys = [row.pct_longer if index == 1 else row.pct_failed for row in rows]
            ax.plot([row.rate for row in rows], ys, "-o", color=colour, label=f"{t.variant} A*")
        ax.set_xlabel("perforation rate")
        ax.set_ylabel(what)
        ax.legend(fontsize=8)
    fig.suptitle("Quality of perforated A* (test queries)", fontsize=10)
    return _save(fig, path)


def collision_figure(rows: Sequence[Table2Row], path: Path) -> Path:
    """% fleet scenarios with a collision vs rate (the paper's Table 2 / Figure 14b)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    rates = sorted(paper.TABLE2)
    ax.plot(rates, [paper.TABLE2[r] for r in rates], "k--o", label="paper (warehouse)")
    series = sorted({(r.variant, r.scene) for r in rows})
    for colour, (variant, scene) in zip(COLOURS, series, strict=False):
        mine = sorted((r for r in rows if (r.variant, r.scene) == (variant, scene)), key=lambda r: r.rate)
        above = np.array([[0.0] * len(mine), [100 * r.upper95 - r.pct_colliding for r in mine]])
        ax.errorbar([r.rate for r in mine], [r.pct_colliding for r in mine], yerr=above,
                    fmt="-o", color=colour, capsize=3, label=f"{variant} A*, {scene}")
    ax.set_xlabel("perforation rate")
    ax.set_ylabel("% scenarios with a collision (bar: 95% upper bound)")
    ax.set_title("Collisions induced by perforated A* (exact plans collision-free)", fontsize=10)
    ax.legend(fontsize=8)
    return _save(fig, path)


def case_figure(grid: GridMap, runs: Sequence[CaseRun], path: Path) -> Path:
    """Each run's paths on the map, the first collision circled (the paper's Figures 9-10)."""
    fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 4.2), squeeze=False)
    for ax, run in zip(axes[0], runs, strict=True):
        ax.imshow(grid.blocked, cmap="Greys", origin="upper", vmin=0, vmax=1.6)
        for colour, robot in zip(COLOURS, run.paths, strict=False):
            rows = [c[0] for c in robot.cells]
            cols = [c[1] for c in robot.cells]
            ax.plot(cols, rows, "-", color=colour, lw=2, label=f"{robot.name} ({run.lengths[robot.name]} steps)")
            ax.plot([w[1] for w in robot.waypoints], [w[0] for w in robot.waypoints], "o",
                    color=colour, ms=5)
        if run.first_collision_cell is not None:
            r, c = run.first_collision_cell
            ax.plot([c], [r], "o", ms=16, mfc="none", mec="red", mew=2.5)
            ax.annotate(f"collision t={run.first_collision_t}", (c, r), xytext=(c + 1.5, r - 1.5),
                        color="red", fontsize=8)
        label = "exact" if run.rate == 0 else f"perforation {run.rate}"
        ax.set_title(f"{run.case}, {run.variant} A*, {label}" + (f"\n{run.error}" if run.error else ""),
                     fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
        if run.paths:
            ax.legend(fontsize=7, loc="lower left")
    return _save(fig, path)


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
