"""Greedy search against the full grid on workloads with three sites, at the same error bounds.

    .venv/bin/python benchmarks/search.py

Workloads: `approxkit.examples.blur` (two perforable offset loops of 7 iterations and a
precision site; 11 x 11 x 4 - 1 = 483 versions with the default levels) and
`approxkit.examples.density` (a perforable sample loop, a memo and a param: 11 x 4 x 4 - 1 =
175 versions). Each grid is measured once; greedy is run separately (its own measurements,
planned from the hotspots as profile plans it) at each error bound; both are planned alike, so
a level that skips the same iterations as another at the real trip count is never the grid's
pick either. The target (issue 12): greedy reaches >= 90 % of the grid's best saving at the
same bound with <= 1/5 of the grid's evaluations.

The grid's best is the best of hundreds of noisy measurements, so its measured saving is biased
upwards (the winner's curse: on a shared machine two measurements of one version differ by
several points). "of grid best" therefore compares the two picks re-measured side by side
(`REMEASURE` repeats of windows of at least 20 ms each, same cases): the grid's pick and greedy's. "greedy's pick in the
grid" is the saving the grid measured for greedy's pick, for reference. Energy is the model
meter's estimate (CPU time x a stated power): the machine is shared.
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from results import record

from approxkit.config import Config
from approxkit.examples import blur, density
from approxkit.explore import explore
from approxkit.explore.model import Goal, Study, VersionResult, decide
from approxkit.explore.space import Space
from approxkit.workload import Workload

#: (workload, its module's prefix dropped from config labels, error bounds)
CASES = (
    (blur.workload, "approxkit.examples.blur.", (0.005, 0.01, 0.02)),
    (density.workload, "approxkit.examples.density.", (0.01, 0.02, 0.04)),
)
SETTINGS = {"repeats": 3, "min_window_s": 0.005, "meter": "model", "report_on": "front"}
REMEASURE = 25


class Given:
    """A strategy measuring the configs it is given, in order (for the re-measurement)."""

    name = "given"

    def __init__(self, configs: list[Config]) -> None:
        self.configs = configs

    def estimate(self, space: Space) -> int:
        return len(self.configs)

    def search(self, space: Space, evaluate: Callable[[Config], object], goal: Goal) -> None:
        for config in self.configs:
            evaluate(config)


def saving(version: VersionResult | None) -> float | None:
    return None if version is None else version.train.energy_saving


def measured(workload: Workload, strategy: str | Given, **options: object) -> Study:
    settings = {**SETTINGS, **options}
    with tempfile.TemporaryDirectory() as tmp:
        return explore(workload, strategy=strategy, store=Path(tmp) / "study.sqlite",
                       **settings)  # type: ignore[arg-type]


def remeasured(workload: Workload, configs: list[Config]) -> list[float | None]:
    """The train savings of ``configs`` measured again, `REMEASURE` repeats each."""
    study = measured(workload, Given(configs), repeats=REMEASURE, min_window_s=0.02)
    return [saving(study.version(c)) for c in configs]


def rows_of(workload: Workload, prefix: str, bounds: tuple[float, ...]) -> list[dict]:
    grid = measured(workload, "grid", min_share=0.0)
    rows = []
    for bound in bounds:
        decide(grid.versions, Goal("energy", bound, 0.0), grid.space)
        best = grid.recommended
        greedy = measured(workload, "greedy", max_error=bound, min_share=0.0)
        pick = greedy.recommended
        pick_in_grid = saving(None if pick is None else grid.version(pick.config))
        picks = [v.config for v in (best, pick) if v is not None]
        again = dict(zip(map(str, picks), remeasured(workload, picks), strict=True))
        best_again = None if best is None else again[str(best.config)]
        pick_again = None if pick is None else again[str(pick.config)]
        share = None if not best_again or pick_again is None else pick_again / best_again
        rows.append({
            "workload": workload.name,
            "max error": bound,
            "grid versions": len(grid.versions),
            "grid best saving": saving(best),
            "grid best": "-" if best is None else str(best.config).replace(prefix, ""),
            "greedy versions": len(greedy.versions),
            "greedy saving": saving(pick),
            "greedy's pick": "-" if pick is None else str(pick.config).replace(prefix, ""),
            "greedy's pick in the grid": pick_in_grid,
            "grid best, re-measured": best_again,
            "greedy's pick, re-measured": pick_again,
            "of grid best": share,
            "evaluations vs grid": len(greedy.versions) / len(grid.versions),
        })
        print(rows[-1], flush=True)
    return rows


def main() -> int:
    rows = [row for workload, prefix, bounds in CASES for row in rows_of(workload, prefix, bounds)]
    ok = all(r["of grid best"] is not None and r["of grid best"] >= 0.9
             and r["evaluations vs grid"] <= 0.2 for r in rows)
    record("search", rows, {
        "workloads": [f"approxkit.examples.{w.name}:workload" for w, _, _ in CASES],
        "settings": SETTINGS, "remeasure_repeats": REMEASURE,
        "formats": {"grid best saving": ".3f", "greedy saving": ".3f",
                    "greedy's pick in the grid": ".3f", "grid best, re-measured": ".3f",
                    "greedy's pick, re-measured": ".3f", "of grid best": ".2f",
                    "evaluations vs grid": ".3f"},
        "target": ">= 0.90 of the grid's best saving with <= 0.2 of its evaluations",
        "met": ok,
    })
    print("target met" if ok else "target NOT met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
