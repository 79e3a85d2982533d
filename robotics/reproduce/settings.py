"""How big a reproduction is: the quick run (<= 60 s on 2 cores) and the full run (<= 5 min)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from robotics.planning.astar import PAPER_RATES

TABLE2_RATES = (0.6, 0.75, 0.8)
CASE_RATE = 0.75
WEIGHTS = (1.25, 1.5, 2.0)


@dataclass(frozen=True)
class Settings:
    """Sizes and measurement effort of one reproduction."""

    name: str
    n_test: int  # A* queries of Table 1 (every rate is reported, so no separate search set)
    repeats: int  # interleaved timing sweeps per version
    min_window_s: float  # each timing window at least this long
    n_warehouse: int  # fleet scenarios per family for Table 2 and controlled approximation
    n_room: int
    n_large: int  # scenarios on the large warehouse (controlled approximation with savings)
    # planners the repair stage runs: the tuned A*'s perforated neighbour loop loses most paths,
    # so repairing it measures mostly the exact re-planning of the lost robots
    repair_variants: tuple[str, ...] = ("textbook",)
    rates: tuple[float, ...] = PAPER_RATES
    weights: tuple[float, ...] = WEIGHTS  # heuristic weights tried beyond the paper
    large_rates: tuple[float, ...] = (0.5, 0.75)  # perforation rates tried on the large warehouse
    table2_rates: tuple[float, ...] = TABLE2_RATES
    pipeline_robots: tuple[int, ...] = (50, 200, 1000)  # fleet sizes of the task pipeline
    pipeline_repeats: int = 3  # interleaved runs per version and size
    pipeline_fleets: int = 5  # seeded test fleets per size (the first gets the per-stage table)
    pipeline_safety: int = 4  # fleets per map in the recommended config's safety check
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


QUICK = Settings("quick", n_test=24, repeats=3, min_window_s=0.002, n_warehouse=120, n_room=30,
                 n_large=50, pipeline_repeats=1, pipeline_fleets=3, pipeline_safety=2)
FULL = Settings("full", n_test=60, repeats=4, min_window_s=0.003, n_warehouse=600, n_room=150,
                n_large=200)
