"""The ``approxkit`` command line: subcommands are plugins found through entry points.

Every subcommand is an `approxkit.cli.Command` registered in the entry-point group
``approxkit.commands`` (see pyproject.toml); robotics adds its commands the same way, so this
package never imports robotics. Exit codes: 0 ok / accepted, 1 rejected by a check,
2 bad usage or input, 3 internal error, 130 interrupted (`approxkit.__main__`).

A command's module is imported only when that command runs. ``approxkit --help`` lists the
commands from their entry-point names and a one-line description each, taken from the dict
``DESCRIPTIONS`` (command name -> text) of the package holding the command's module, e.g.
``approxkit/commands/__init__.py`` for ``approxkit.commands.sites:command``. Those registries
import nothing, so listing the commands costs no more than starting Python.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from typing import NoReturn

from approxkit import __version__
from approxkit.errors import ApproxkitError

EXIT_OK = 0
EXIT_REJECTED = 1
EXIT_USAGE = 2
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130
ENTRY_POINT_GROUP = "approxkit.commands"


@dataclass(frozen=True)
class Command:
    """One subcommand: `configure` adds its arguments, `run` does the work and returns the exit code.

    Its one-line description lives in ``DESCRIPTIONS`` of the command module's package.
    """

    name: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line and exits 2, and that takes the word
    after an option that needs a value as that value even when it starts with '-' (argparse
    would stop at ``--budget -5m`` with "expected one argument", which names neither the
    value nor what is allowed; the option's own check can)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")

    def parse_known_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                         namespace: argparse.Namespace | None = None,
                         ) -> tuple[argparse.Namespace, list[str]]:
        return super().parse_known_args(self._dash_values(sys.argv[1:] if args is None else args),
                                        namespace)

    def _dash_values(self, args: Sequence[str]) -> list[str]:
        """``--opt -x`` as ``--opt=-x`` when ``--opt`` takes one value and ``-x`` is not an
        option of this parser (a missing value before another option is still an error)."""
        options = self._option_string_actions
        out: list[str] = []
        for arg in args:
            action = options.get(out[-1]) if out else None
            if (action is not None and action.nargs is None and action.option_strings
                    and arg.startswith("-") and arg.partition("=")[0] not in options and arg != "--"):
                out[-1] = f"{out[-1]}={arg}"
            else:
                out.append(arg)
        return out


def output_path(text: str) -> Path:
    """An argparse ``type=`` for ``--json``/``--csv``/``--plot`` PATH: refuses, before any work
    is done, a path that is a folder or that cannot be created or written (its folders are made)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; allowed: a file path")
    existed = path.exists()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("a"):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{text!r} cannot be written ({exc.strerror or exc}); allowed: a file in a writable folder"
        ) from None
    if not existed:
        path.unlink()  # only probed: the command writes it when its results are ready
    return path


def _user_error_types() -> tuple[type[BaseException], ...]:
    types: list[type[BaseException]] = [ApproxkitError]
    try:
        from energy.errors import EnergyError
    except ImportError:  # energy not installed yet
        pass
    else:
        types.append(EnergyError)
    return tuple(types)


def registered() -> dict[str, EntryPoint]:
    """Every registered subcommand's entry point, by command name (not loaded)."""
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def describe(ep: EntryPoint) -> str:
    """The one-line description of a command, from its package's ``DESCRIPTIONS``."""
    package = ep.module.rpartition(".")[0]
    try:
        return str(importlib.import_module(package).DESCRIPTIONS[ep.name])
    except Exception as exc:  # noqa: BLE001 - one broken plugin must not take the listing down
        return f"(no description in {package}.DESCRIPTIONS: {type(exc).__name__}: {exc})"


def load(ep: EntryPoint) -> Command:
    """The command an entry point names (imports its module), or a stand-in explaining why not."""
    try:
        command = ep.load()
    except Exception as exc:  # noqa: BLE001 - a broken plugin is reported when it is run
        return _broken(ep, exc)
    if not isinstance(command, Command):
        return _broken(ep, TypeError("not an approxkit.cli.Command"))
    return command


def _broken(ep: EntryPoint, exc: BaseException) -> Command:
    """A stand-in for a plugin that cannot be loaded: running it explains why (exit 3)."""

    def run(_: argparse.Namespace) -> int:
        print(f"approxkit: command {ep.name!r} ({ep.value}) cannot be loaded: {exc}",
              file=sys.stderr)
        return EXIT_INTERNAL

    return Command(ep.name, lambda parser: None, run)


def _chosen(argv: Sequence[str]) -> str | None:
    """The command named on the command line: the first argument not an option (the top level
    has no options that take a value)."""
    return next((arg for arg in argv if not arg.startswith("-")), None)


def build_parser(commands: dict[str, EntryPoint], chosen: str | None) -> argparse.ArgumentParser:
    """The parser: every command listed with its description; only ``chosen`` is loaded and
    gets its arguments."""
    parser = _Parser(prog="approxkit", description="Energy-aware approximate computing.")
    parser.add_argument("--version", action="version", version=f"approxkit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in sorted(commands):
        description = describe(commands[name])
        child = sub.add_parser(name, help=description, description=description)
        if name == chosen:
            command = load(commands[name])
            command.configure(child)
            child.set_defaults(_run=command.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code. Ctrl-C raises KeyboardInterrupt, which the console
    script (`approxkit.__main__.run`) turns into one line and exit 130."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(registered(), _chosen(argv))
    args = parser.parse_args(argv)
    try:
        return int(args._run(args))
    except _user_error_types() as exc:
        print(f"approxkit: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 - the last line of defence: exit 3, not a traceback
        if os.environ.get("APPROXKIT_DEBUG"):
            traceback.print_exc()
        print(
            f"approxkit: internal error: {type(exc).__name__}: {exc} "
            "(set APPROXKIT_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
