"""The ``approxkit`` command line: subcommands are plugins found through entry points.

Every subcommand is an `approxkit.cli.Command` registered in the entry-point group
``approxkit.commands`` (see pyproject.toml); robotics adds its commands the same way, so this
package never imports robotics. Exit codes: 0 ok / accepted, 1 rejected by a check,
2 bad usage or input, 3 internal error, 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import NoReturn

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

    Keep module-level imports of a command light: every command is loaded for ``--help``.
    """

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line and exits 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _user_error_types() -> tuple[type[BaseException], ...]:
    types: list[type[BaseException]] = [ApproxkitError]
    try:
        from energy.errors import EnergyError
    except ImportError:  # energy not installed yet
        pass
    else:
        types.append(EnergyError)
    return tuple(types)


def load_commands() -> list[Command]:
    """Every registered subcommand, sorted by name."""
    commands: dict[str, Command] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            command = ep.load()
        except Exception as exc:  # noqa: BLE001 - one broken plugin must not take the CLI down
            command = _broken(ep.name, ep.value, exc)
        if not isinstance(command, Command):
            command = _broken(ep.name, ep.value, TypeError("not an approxkit.cli.Command"))
        commands[command.name] = command
    return [commands[name] for name in sorted(commands)]


def _broken(name: str, value: str, exc: BaseException) -> Command:
    """A stand-in for a plugin that cannot be loaded: running it explains why (exit 3)."""

    def run(_: argparse.Namespace) -> int:
        print(f"approxkit: command {name!r} ({value}) cannot be loaded: {exc}", file=sys.stderr)
        return EXIT_INTERNAL

    return Command(name, f"(unavailable: {exc})", lambda parser: None, run)


def build_parser(commands: Sequence[Command]) -> argparse.ArgumentParser:
    parser = _Parser(prog="approxkit", description="Energy-aware approximate computing.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for command in commands:
        child = sub.add_parser(command.name, help=command.help, description=command.help)
        command.configure(child)
        child.set_defaults(_run=command.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (the console script passes it to `sys.exit`)."""
    parser = build_parser(load_commands())
    args = parser.parse_args(argv)
    try:
        return int(args._run(args))
    except _user_error_types() as exc:
        print(f"approxkit: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("approxkit: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - the last line of defence: exit 3, not a traceback
        if os.environ.get("APPROXKIT_DEBUG"):
            traceback.print_exc()
        print(
            f"approxkit: internal error: {type(exc).__name__}: {exc} "
            "(set APPROXKIT_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def run() -> NoReturn:
    sys.exit(main())
