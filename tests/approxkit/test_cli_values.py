"""Every CLI option that takes a value takes a word starting with '-' as that value and
refuses a bad one with its own one-line message naming it (exit 2), as argparse would not:
``--budget -5m`` stopped at "expected one argument". In process (`approxkit.cli.main`), each
refused before any measuring; `test_profile_cli` runs ``--budget -5m`` through a subprocess."""

from __future__ import annotations

import pytest

from approxkit.cli import main

MC = "approxkit.examples.montecarlo:workload"
PROFILE = ["profile", MC, "--no-progress"]


@pytest.mark.parametrize(("args", "message"), [
    ([*PROFILE, "--budget", "-5m"], "budget '-5m' is not allowed; allowed:"),
    ([*PROFILE, "--min-share", "-0.5"], "min share -0.5 is not allowed; allowed:"),
    ([*PROFILE, "--repeat", "-3"], "repeats -3 is not allowed; allowed:"),
    ([*PROFILE, "--min-window", "-1"], "min window -1.0 s is not allowed; allowed:"),
    ([*PROFILE, "--max-error", "-1"], "max error -1.0 is not allowed; allowed:"),
    ([*PROFILE, "--max-failed", "-0.5"], "max failed -0.5 is not allowed; allowed:"),
    ([*PROFILE, "--jobs", "-2"], "--jobs -2 is not allowed; allowed:"),
    ([*PROFILE, "--seed", "-x"], "argument --seed: invalid int value: '-x'"),
    ([*PROFILE, "--sites", "-x"], "site id '-x' is malformed"),
    ([*PROFILE, "--levels", "-x"], "unknown knob '-x'; allowed forms:"),
    ([*PROFILE, "--meter", "-x"], "unknown meter '-x'; choose from"),
    ([*PROFILE, "--strategy", "-x"], "argument --strategy: invalid choice: '-x'"),
    ([*PROFILE, "--objective", "-x"], "argument --objective: invalid choice: '-x'"),
    ([*PROFILE, "--report-on", "-x"], "argument --report-on: invalid choice: '-x'"),
    ([*PROFILE, "--executor", "-x"], "--executor '-x' is not a known executor; allowed:"),
    (["hotspots", MC, "--meter", "-x"], "unknown meter '-x'; choose from"),
    (["hotspots", MC, "--cases", "-x"], "argument --cases: invalid choice: '-x'"),
    (["report", "x.sqlite", "--study", "-x"], "argument --study: invalid int value: '-x'"),
    (["compare", "a.sqlite", "b.sqlite", "--study-a", "-x"], "argument --study-a: invalid int value: '-x'"),
    (["energy", "--cpu-watts", "-x"], "argument --cpu-watts: invalid float value: '-x'"),
    # a value still missing before the next option is argparse's error, naming the option
    ([*PROFILE, "--budget", "--no-progress"], "argument --budget: expected one argument"),
])
def test_a_value_starting_with_a_dash_is_the_options_value(args, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(args)
    except SystemExit as exited:  # argparse's own errors (a type or a choice) exit
        code = exited.code
    err = capsys.readouterr().err
    assert code == 2 and message in err, err
    assert len(err.strip().splitlines()) == 1
