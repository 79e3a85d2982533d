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
