"""A pytest plugin (entry point ``pytest11``): the ``fleet_verifier`` fixture checks fleets under
the session's approxkit config (``pytest --approx-config cfg.json``, from approxkit's plugin)::

      def test_fleet_is_safe(fleet_verifier):
          report = fleet_verifier.verify(my_scenarios)      # exact vs approximate plans
          assert report.accepted, report.summary()
          fleet_verifier.assert_safe(my_planner_paths)      # any timed paths, every conflict named

Every pytest session where approxkit is installed loads this plugin, so it imports robotics'
planners (numpy, scipy, numba, hypothesis) only when a test uses the fixture.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    import approxkit as ak
    from robotics.fleets.fleet import Scenario
    from robotics.fleets.safety import SafetyReport
    from robotics.planning.grid import Cell


@dataclass(frozen=True)
class FleetVerifier:
    """Fleet-safety checks under the session's config (exact when none was given)."""

    config: ak.Config

    def verify(self, scenarios: Iterable[Scenario], **options: Any) -> SafetyReport:
        """`robotics.verify` of the session's config over ``scenarios``."""
        from robotics.fleets.safety import verify

        return verify(self.config, scenarios, **options)

    def assert_safe(self, paths: Mapping[str, Sequence[Cell]], **options: Any) -> None:
        """Fail with every conflict (robots, time, cells, kind) found in ``paths``."""
        __tracebackhide__ = True
        from robotics.testing import assert_fleet_safe

        assert_fleet_safe(paths, **options)


@pytest.fixture
def fleet_verifier(approx_config: ak.Config | None) -> FleetVerifier:
    import approxkit as ak

    return FleetVerifier(approx_config or ak.Config({}))
