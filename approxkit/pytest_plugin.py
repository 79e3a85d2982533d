"""A pytest plugin (entry point ``pytest11``) so a project's tests run under an approxkit config.

``pytest --approx-config cfg.json``: every test runs with that config in force (``ak.use``), so
the project's own code is tested approximated, exactly as deployed. The ``approx_config``
fixture gives the session's config (None when the tests run exactly), for fixtures that check
something else under the same config (e.g. robotics' ``fleet_verifier``).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from approxkit.config import Config
from approxkit.runtime import use

OPTION = "--approx-config"


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("approxkit")
    group.addoption(OPTION, metavar="PATH", default=None,
                    help="run every test under this approxkit config (a JSON file {site: knob})")


def session_config(pytestconfig: pytest.Config) -> Config | None:
    """The config given with ``--approx-config`` (None when none was given)."""
    path = pytestconfig.getoption(OPTION)
    return None if path is None else Config.from_json(path)


def pytest_report_header(config: pytest.Config) -> str | None:
    cfg = session_config(config)
    return None if cfg is None else f"approxkit config: {cfg}"


@pytest.fixture
def approx_config(pytestconfig: pytest.Config) -> Config | None:
    """The session's approxkit config, or None when the tests run exactly."""
    return session_config(pytestconfig)


@pytest.fixture(autouse=True)
def _approx_config_in_force(pytestconfig: pytest.Config) -> Iterator[None]:
    cfg = session_config(pytestconfig)
    if cfg is None:
        yield
        return
    with use(cfg):
        yield
