"""The ``approxkit`` console script and ``python -m approxkit``.

The CLI is imported inside the guard, so Ctrl-C while Python is still loading it (or a command's
modules) ends like Ctrl-C at any other moment: one line on stderr and exit 130, no traceback.
"""

import contextlib
import os
import signal
import sys
from typing import NoReturn

EXIT_INTERRUPTED = 130  # approxkit.cli.EXIT_INTERRUPTED; not imported: the guard covers that import
INTERRUPTED = "approxkit: interrupted\n"


def run() -> NoReturn:
    """Run the CLI with the command line's arguments and exit with its code."""
    try:
        from approxkit.cli import main

        code = main()
        signal.signal(signal.SIGINT, _interrupted_at_exit)
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C does not break the exit
        _exit_interrupted()
    sys.exit(code)


def _interrupted_at_exit(signum: int, frame: object) -> None:
    """Ctrl-C while Python shuts down (atexit handlers, worker threads): stop now, one line."""
    _exit_interrupted()


def _exit_interrupted() -> NoReturn:
    """One line and exit 130 at once. The command's own cleanup (stores committed, executors
    shut down) ran while the KeyboardInterrupt unwound it; Python's shutdown is skipped, since
    it could otherwise end by the signal itself (a clean-clone CI run once saw exit -2 after
    this line was written)."""
    with contextlib.suppress(Exception):
        sys.stdout.flush()  # what the command printed is kept
    sys.stderr.write(INTERRUPTED)
    sys.stderr.flush()
    os._exit(EXIT_INTERRUPTED)


if __name__ == "__main__":
    run()
