"""The pytest plugin: --approx-config puts a config in force; fleet_verifier checks fleets."""

import json

pytest_plugins = ["pytester"]

PROJECT_TEST = '''
import approxkit as ak
from robotics.planning.astar import OPEN_SCAN
from robotics.fleets.scenarios import family

def test_config_in_force(request):
    expected = request.config.getoption("--approx-config")
    assert (ak.active(OPEN_SCAN) == ak.Modulo(0.75)) == (expected is not None)

def test_fleet_is_safe(fleet_verifier):
    report = fleet_verifier.verify(family("room", 40, seed=5).scenarios, variant="textbook")
    assert report.accepted, report.summary()

def test_assert_safe_names_the_conflict(fleet_verifier):
    try:
        fleet_verifier.assert_safe({"a": [(0, 0), (0, 1)], "b": [(0, 2), (0, 1)]})
    except AssertionError as exc:
        assert "'a'" in str(exc) and "'b'" in str(exc) and "t=1" in str(exc)
    else:
        raise AssertionError("a vertex conflict was not reported")
'''


def test_plugin_runs_a_projects_tests_exactly_and_approximated(pytester):
    pytester.makepyfile(test_project=PROJECT_TEST)
    exact = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    exact.assert_outcomes(passed=3)
    config = pytester.path / "cfg.json"
    config.write_text(json.dumps({"robotics.astar.astar:open_scan": "modulo:0.75"}))
    approx = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--approx-config", str(config))
    # the room family collides under this config: the project's safety test catches it
    approx.assert_outcomes(passed=2, failed=1)
    assert "REJECTED" in approx.stdout.str() and "approxkit config:" in approx.stdout.str()


def test_fleet_verifier_loads_the_planners_only_when_a_test_uses_it(pytester):
    pytester.makeconftest(
        "import json, sys\n"
        "def pytest_sessionfinish(session):\n"
        "    json.dump(sorted(sys.modules), open('modules.json', 'w'))\n")
    pytester.makepyfile(test_plain="def test_plain(approx_config):\n    assert approx_config is None\n",
                        test_fleet="def test_fleet(fleet_verifier):\n"
                                   "    fleet_verifier.assert_safe({'a': [(0, 0)], 'b': [(0, 1)]})\n")
    pytester.runpytest_subprocess("-p", "no:cacheprovider", "test_plain.py").assert_outcomes(passed=1)
    plain = json.loads((pytester.path / "modules.json").read_text())
    assert [m for m in plain if m.startswith("robotics")] == ["robotics", "robotics.pytest_plugin"]
    pytester.runpytest_subprocess("-p", "no:cacheprovider", "test_fleet.py").assert_outcomes(passed=1)
    fleet = json.loads((pytester.path / "modules.json").read_text())
    assert "robotics.testing" in fleet and "approxkit.config" in fleet
