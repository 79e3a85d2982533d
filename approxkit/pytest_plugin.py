"""A pytest plugin (entry point ``pytest11``) so a project's tests run under an approxkit config.

``pytest --approx-config cfg.json``: every test runs with that config in force (``ak.use``), so
the project's own code is tested approximated, exactly as deployed. The ``approx_config``
fixture gives the session's config (None when the tests run exactly), for fixtures that check
something else under the same config (e.g. robotics' ``fleet_verifier``).

The plugin is loaded by every pytest session where approxkit is installed, so loading it costs
nothing: it imports no more of approxkit than this module, and the config machinery only when
``--approx-config`` is given or the fixture is used.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from approxkit.config import Config

OPTION = "--approx-config"


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("approxkit")
    group.addoption(OPTION, metavar="PATH", default=None,
                    help="run every test under this approxkit config (a JSON file {site: knob})")


def session_config(pytestconfig: pytest.Config) -> Config | None:
    """The config given with ``--approx-config`` (None when none was given)."""
    path = pytestconfig.getoption(OPTION)
    if path is None:
        return None
    from approxkit.config import Config

    return Config.from_json(path)


def pytest_configure(config: pytest.Config) -> None:
    if config.getoption(OPTION) is not None:
        config.pluginmanager.register(ConfigInForce(), "approxkit-config-in-force")


def pytest_report_header(config: pytest.Config) -> str | None:
    cfg = session_config(config)
    return None if cfg is None else f"approxkit config: {cfg}"


@pytest.fixture
def approx_config(pytestconfig: pytest.Config) -> Config | None:
    """The session's approxkit config, or None when the tests run exactly."""
    return session_config(pytestconfig)


class ConfigInForce:
    """Registered only with ``--approx-config``: every test runs under the session's config."""

    @pytest.fixture(autouse=True)
    def _approx_config_in_force(self, pytestconfig: pytest.Config) -> Iterator[None]:
        from approxkit.runtime import use

        cfg = session_config(pytestconfig)
        assert cfg is not None  # registered only when the option is given
        with use(cfg):
            yield
