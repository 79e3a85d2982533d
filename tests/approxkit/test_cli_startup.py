"""The CLI loads a command's module only when that command runs; ``--help`` lists every command
from entry-point names and the packages' ``DESCRIPTIONS``; ``--version``. Real subprocesses,
with a third-party plugin on disk (`cli_plugins_fixture`)."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import approxkit.commands
import robotics.commands
from tests.approxkit import cli_plugins_fixture

# Runs the CLI in-process in a fresh interpreter and reports which modules that loaded.
PROBE = """
import contextlib, io, json, sys
from approxkit.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    try:
        code = main(sys.argv[1:])
    except SystemExit as exc:
        code = exc.code
print(json.dumps({"code": code, "stdout": out.getvalue(), "modules": sorted(sys.modules)}))
"""

HEAVY = ("numpy", "scipy", "numba", "matplotlib", "rich", "hypothesis", "psutil", "energy")


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    return cli_plugins_fixture.install(tmp_path / "plugin")


def probe(env: dict[str, str], *args: str) -> dict:
    done = subprocess.run([sys.executable, "-c", PROBE, *args], env=env, capture_output=True,
                          text=True, timeout=120, check=True)
    return json.loads(done.stdout)


def cli(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "approxkit", *args], env=env,
                          capture_output=True, text=True, timeout=300)


def top_packages(modules: list[str]) -> set[str]:
    return {m.split(".")[0] for m in modules}


def test_help_lists_every_command_with_its_description_and_imports_none(env):
    result = probe(env, "--help")
    assert result["code"] == 0
    listing = " ".join(result["stdout"].split())  # argparse wraps long descriptions
    expected = {**approxkit.commands.DESCRIPTIONS, **robotics.commands.DESCRIPTIONS,
                **cli_plugins_fixture.DESCRIPTIONS}
    for name, description in expected.items():
        assert f"{name} {description}" in listing, name
    assert "broken (no description in fakeplugin.commands.DESCRIPTIONS" in listing
    modules = result["modules"]
    assert not top_packages(modules) & set(HEAVY)
    assert [m for m in modules if m.startswith("robotics")] == ["robotics", "robotics.commands"]
    assert not [m for m in modules if m.startswith(("approxkit.commands.", "fakeplugin.commands."))]


def test_running_a_command_imports_that_command_only(env):
    result = probe(env, "hello")
    assert result["code"] == 0 and result["stdout"] == "hello from fakeplugin\n"
    commands = [m for m in result["modules"]
                if m.startswith(("approxkit.commands.", "fakeplugin.commands.", "robotics."))]
    assert commands == ["fakeplugin.commands.hello", "robotics.commands"]


def test_a_command_has_its_description_on_its_own_help_page(env):
    done = cli(env, "hello", "--help")
    assert done.returncode == 0
    assert "say hello from a plugin" in done.stdout and "usage: approxkit hello" in done.stdout


def test_a_command_that_cannot_be_loaded_is_listed_and_explains_itself_when_run(env):
    done = cli(env, "broken")
    assert done.returncode == 3
    assert done.stderr.splitlines() == [done.stderr.strip()]
    assert "'broken'" in done.stderr and "fakeplugin.commands.missing:command" in done.stderr
    assert "No module named 'fakeplugin.commands.missing'" in done.stderr
    assert cli(env, "hello").returncode == 0  # the others still work


def test_an_unknown_command_is_one_line_and_exit_2(env):
    done = cli(env, "bogus")
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1
    assert "invalid choice: 'bogus'" in done.stderr and "'hello'" in done.stderr


@pytest.mark.parametrize("entry", [["-m", "approxkit"], [str(Path(sys.executable).parent / "approxkit")]])
def test_version_is_the_installed_distributions(env, entry):
    done = subprocess.run([sys.executable, *entry, "--version"], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0 and done.stderr == ""
    assert done.stdout == f"approxkit {version('approxkit')}\n"
