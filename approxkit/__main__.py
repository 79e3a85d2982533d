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
        sys.stderr.write(INTERRUPTED)
        code = EXIT_INTERRUPTED
    sys.exit(code)


def _interrupted_at_exit(signum: int, frame: object) -> None:
    """Ctrl-C while Python shuts down (atexit handlers, worker threads): stop now, one line."""
    with contextlib.suppress(Exception):
        sys.stdout.flush()  # what the command printed is kept
    sys.stderr.write(INTERRUPTED)
    sys.stderr.flush()
    os._exit(EXIT_INTERRUPTED)


if __name__ == "__main__":
    run()
