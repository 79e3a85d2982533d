"""The plotting conventions of every reproduction figure (matplotlib, Agg): one look, one place.

- Versions are categories (a perforation rate, a config), so they are bars side by side or
  labelled points, never lines that suggest a trend between them.
- One colour per series everywhere: the paper in hatched grey, the textbook A* blue, the tuned
  A* orange; lighter shades for a second view of the same planner.
- Every bar, line and marker is in a legend, and the legend sits below the axes, outside the
  data. Titles say what is plotted; where a number came from (the energy meter, the repeats)
  goes in a caption under the figure.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.font_manager import FontProperties  # noqa: E402

PAPER = "#8c8c8c"
COLOURS = {"textbook": "#1f77b4", "tuned": "#ff7f0e"}
LIGHT = {"textbook": "#9ecae1", "tuned": "#fdd0a2"}
OTHERS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
ROBOTS = ("#1f77b4", "#ff7f0e", *OTHERS)
COLLISION = "#d62728"
DPI = 110

RC: dict[str, Any] = {
    "font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.spines.top": False,
    "axes.spines.right": False, "axes.grid": True, "axes.grid.axis": "y", "grid.alpha": 0.35,
    "axes.axisbelow": True, "legend.frameon": False, "hatch.linewidth": 0.6,
}


def colour(name: str, index: int = 0) -> str:
    """The colour of a planner's series (``textbook``, ``tuned``), else one of the others."""
    return COLOURS.get(name, OTHERS[index % len(OTHERS)])


@contextmanager
def styled(**overrides: Any) -> Iterator[None]:
    """Draw inside this block to get the conventions' fonts, grid and spines (``overrides``:
    rc settings for one kind of figure, e.g. ``{"axes.grid": False}`` for maps)."""
    settings: Any = {**RC, **overrides}
    with plt.rc_context(settings):
        yield


@dataclass(frozen=True)
class Series:
    """One series of bars: a value per category (None: nothing measured there)."""

    label: str
    values: Sequence[float | None]
    colour: str
    hatch: str | None = None
    upper: Sequence[float | None] | None = None  # whisker tops (e.g. a 95 % bound)
    interval: Sequence[tuple[float, float] | None] | None = None  # (low, high) whiskers
    options: dict[str, Any] = field(default_factory=dict)


def grouped_bars(ax: Axes, categories: Sequence[str], series: Sequence[Series]) -> list[Any]:
    """Bars of every series side by side at each category, ticks at the categories."""
    x = np.arange(len(categories), dtype=float)
    width = 0.8 / max(1, len(series))
    drawn = []
    for i, s in enumerate(series):
        at = x - 0.4 + width * (i + 0.5)
        heights = [np.nan if v is None else v for v in s.values]
        bars = ax.bar(at, heights, width * 0.92, label=s.label, color=s.colour, hatch=s.hatch,
                      edgecolor="white" if s.hatch is None else "#4d4d4d", linewidth=0.5,
                      **s.options)
        low, high = _whiskers(heights, s)
        if low is not None and high is not None:
            ax.errorbar(at, heights, yerr=[low, high], fmt="none", ecolor="#333333",
                        elinewidth=0.8, capsize=2)
        drawn.append(bars)
    ax.set_xticks(x, list(categories))
    return drawn


def _whiskers(heights: list[float], s: Series) -> tuple[list[float], list[float]] | tuple[None, None]:
    if s.interval is not None:
        ivs = list(s.interval)
        low = [0.0 if iv is None or np.isnan(h) else max(0.0, h - iv[0]) for h, iv in zip(heights, ivs, strict=True)]
        high = [0.0 if iv is None or np.isnan(h) else max(0.0, iv[1] - h) for h, iv in zip(heights, ivs, strict=True)]
        return low, high
    if s.upper is not None:
        high = [0.0 if u is None or np.isnan(h) else max(0.0, u - h) for h, u in zip(heights, s.upper, strict=True)]
        return [0.0] * len(heights), high
    return None, None


def reference_line(ax: Axes, y: float, label: str) -> None:
    """A horizontal reference (e.g. exact speed, 1×), in the legend like any series."""
    ax.axhline(y, color="#333333", lw=0.9, ls="--", label=label, zorder=1)


def legend_below(owner: Figure | Axes, handles: Sequence[Any] | None = None,
                 ncol: int = 3) -> None:
    """The legend under the axes (or under all the panels of a figure), never over the data."""
    if isinstance(owner, Figure):
        if handles is None:
            handles = owner.axes[0].get_legend_handles_labels()[0]
        owner.legend(handles=list(handles), loc="outside lower center", ncol=ncol)
        return
    kwargs: dict[str, Any] = {} if handles is None else {"handles": list(handles)}
    owner.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=ncol, **kwargs)


def mark(ax: Axes, bar: Any, text: str, y: float = 0.0) -> None:
    """A word on one bar (``0``, ``no plan``) so that an empty bar does not read as missing."""
    ax.annotate(text, (bar.get_x() + bar.get_width() / 2, y), xytext=(0, 2),
                textcoords="offset points", ha="center", va="bottom", fontsize=7,
                color="#4d4d4d", rotation=90 if len(text) > 2 else 0)


def caption(fig: Figure, text: str) -> None:
    """Where the numbers came from, in small type under the figure (with a figure-level legend
    at the bottom: as that legend's title, so the two never overlap)."""
    if fig.legends:
        fig.legends[0].set_title(text, prop=FontProperties(size=7))
        fig.legends[0].get_title().set_color("#4d4d4d")
        return
    fig.text(0.01, -0.01, text, fontsize=7, color="#4d4d4d", ha="left", va="top", wrap=True)


def save(fig: Figure, path: Path) -> Path:
    """Write the PNG (legends and captions outside the axes included) and free the figure."""
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)
    return path


def new_figure(ncols: int = 1, width: float = 7.0, height: float = 4.0,
               **options: Any) -> tuple[Figure, list[Axes]]:
    """A figure with ``ncols`` axes in a row (constrained layout, so nothing overlaps)."""
    fig, axes = plt.subplots(1, ncols, figsize=(width, height), squeeze=False,
                             layout="constrained", **options)
    return fig, list(axes[0])


