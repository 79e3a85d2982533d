"""approxkit's pytest plugin: --approx-config puts a config in force in every test and in the
``approx_config`` fixture, with no robotics involved."""

import json

pytest_plugins = ["pytester"]

PROJECT_TEST = '''
import approxkit as ak

SITE = "project.kernel:inner"
ak.declare(SITE, "loop")

def test_the_config_is_in_force(request):
    given = request.config.getoption("--approx-config") is not None
    assert (ak.active(SITE) == ak.Modulo(0.5)) == given
    assert (ak.current_run() is not None) == given

def test_the_fixture_is_the_session_config(approx_config, request):
    if request.config.getoption("--approx-config") is None:
        assert approx_config is None
    else:
        assert approx_config == ak.Config({SITE: "modulo:0.5"})
'''


def test_the_plugin_runs_tests_exactly_and_under_a_config(pytester):
    pytester.makepyfile(test_project=PROJECT_TEST)
    exact = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    exact.assert_outcomes(passed=2)
    assert "approxkit config:" not in exact.stdout.str()
    config = pytester.path / "cfg.json"
    config.write_text(json.dumps({"project.kernel:inner": "modulo:0.5"}))
    approx = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--approx-config", str(config))
    approx.assert_outcomes(passed=2)
    assert "approxkit config: " in approx.stdout.str()


# A project's conftest that records, when the session ends, which modules the session loaded.
MODULES_CONFTEST = '''
import json, sys

def pytest_sessionfinish(session):
    with open("modules.json", "w") as out:
        json.dump(sorted(sys.modules), out)
'''

HEAVY = {"numpy", "scipy", "numba", "matplotlib", "rich", "psutil", "energy"}


def session_modules(pytester, test: str, *args: str) -> list[str]:
    pytester.makeconftest(MODULES_CONFTEST)
    pytester.makepyfile(test_project=test)
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", *args)
    result.assert_outcomes(passed=1)
    return json.loads((pytester.path / "modules.json").read_text())


def test_a_session_not_using_the_plugins_loads_nothing_of_approxkit_or_robotics(pytester):
    modules = session_modules(pytester, "def test_plain():\n    assert True\n")
    ours = [m for m in modules if m.split(".")[0] in {"approxkit", "robotics"}]
    assert ours == ["approxkit", "approxkit.lazy", "approxkit.pytest_plugin",
                    "robotics", "robotics.pytest_plugin"]
    assert not {m.split(".")[0] for m in modules} & HEAVY


def test_a_session_under_a_config_loads_approxkit_but_not_robotics(pytester):
    config = pytester.path / "cfg.json"
    config.write_text(json.dumps({"project.kernel:inner": "modulo:0.5"}))
    test = ("import approxkit as ak\nak.declare('project.kernel:inner', 'loop')\n"
            "def test_in_force(approx_config):\n"
            "    assert ak.active('project.kernel:inner') == approx_config['project.kernel:inner']\n")
    modules = session_modules(pytester, test, "--approx-config", str(config))
    assert "approxkit.runtime" in modules
    assert [m for m in modules if m.startswith("robotics")] == ["robotics", "robotics.pytest_plugin"]
