"""A pytest plugin (entry point ``pytest11``) so a project's safety tests run under a config.

- ``pytest --approx-config cfg.json``: every test runs with that approxkit config in force
  (``ak.use``), so the project's own planners are tested approximated, exactly as deployed.
- the ``fleet_verifier`` fixture checks fleets against the same config::

      def test_fleet_is_safe(fleet_verifier):
          report = fleet_verifier.verify(my_scenarios)      # exact vs approximate plans
          assert report.accepted, report.summary()
          fleet_verifier.assert_safe(my_planner_paths)      # any timed paths, every conflict named
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pytest

import approxkit as ak
from robotics.fleets.fleet import Scenario
from robotics.fleets.safety import SafetyReport, verify
from robotics.planning.grid import Cell
from robotics.testing import assert_fleet_safe

OPTION = "--approx-config"


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("approxkit")
    group.addoption(OPTION, metavar="PATH", default=None,
                    help="run every test under this approxkit config (a JSON file {site: knob})")


def _config(pytestconfig: pytest.Config) -> ak.Config | None:
    path = pytestconfig.getoption(OPTION)
    return None if path is None else ak.Config.from_json(path)


def pytest_report_header(config: pytest.Config) -> str | None:
    cfg = _config(config)
    return None if cfg is None else f"approxkit config: {cfg}"


@pytest.fixture(autouse=True)
def _approx_config_in_force(pytestconfig: pytest.Config) -> Iterator[None]:
    cfg = _config(pytestconfig)
    if cfg is None:
        yield
        return
    with ak.use(cfg):
        yield


@dataclass(frozen=True)
class FleetVerifier:
    """Fleet-safety checks under the session's config (exact when none was given)."""

    config: ak.Config

    def verify(self, scenarios: Iterable[Scenario], **options: Any) -> SafetyReport:
        """`robotics.verify` of the session's config over ``scenarios``."""
        return verify(self.config, scenarios, **options)

    def assert_safe(self, paths: Mapping[str, Sequence[Cell]], **options: Any) -> None:
        """Fail with every conflict (robots, time, cells, kind) found in ``paths``."""
        assert_fleet_safe(paths, **options)


@pytest.fixture
def fleet_verifier(pytestconfig: pytest.Config) -> FleetVerifier:
    return FleetVerifier(_config(pytestconfig) or ak.Config({}))
