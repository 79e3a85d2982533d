"""A third-party CLI plugin written to disk: a distribution ``fakeplugin`` whose entry points add
commands to ``approxkit`` (found through PYTHONPATH, like any installed plugin).

- ``hello`` prints "hello from fakeplugin".
- ``slowimport``'s module prints "loading slowimport" and then takes a minute to import.
- ``slowrun`` prints "running" and then works for a minute.
- ``slowexit`` returns 0 at once but leaves an atexit handler that prints "exiting" and takes a
  minute (Python shutting down: dask clients, worker threads).
- ``broken`` names a module that does not exist and has no description.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

ENTRY_POINTS = """[approxkit.commands]
hello = fakeplugin.commands.hello:command
slowimport = fakeplugin.commands.slowimport:command
slowrun = fakeplugin.commands.slowrun:command
slowexit = fakeplugin.commands.slowexit:command
broken = fakeplugin.commands.missing:command
"""

DESCRIPTIONS = {
    "hello": "say hello from a plugin",
    "slowimport": "a command whose module is slow to import",
    "slowrun": "a command that works for a minute",
    "slowexit": "a command whose process is slow to exit",
}

COMMAND = """
import sys
import time
from approxkit.cli import Command
{at_import}

def run(args):
{run}
    return 0

command = Command({name!r}, lambda parser: None, run)
"""

BODIES = {
    "hello": ("", "    print('hello from fakeplugin')"),
    "slowimport": ("print('loading slowimport', flush=True)\ntime.sleep(60)", "    pass"),
    "slowrun": ("", "    print('running', flush=True)\n    time.sleep(60)"),
    "slowexit": ("import atexit\n\ndef _slow():\n    print('exiting', flush=True)\n"
                 "    time.sleep(60)\n", "    atexit.register(_slow)"),
}


def install(root: Path) -> dict[str, str]:
    """Write the plugin under ``root``; the environment that makes ``approxkit`` find it."""
    dist = root / "fakeplugin-0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fakeplugin\nVersion: 0\n")
    (dist / "entry_points.txt").write_text(ENTRY_POINTS)
    package = root / "fakeplugin"
    (package / "commands").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "commands" / "__init__.py").write_text(f"DESCRIPTIONS = {DESCRIPTIONS!r}\n")
    for name, (at_import, run) in BODIES.items():
        (package / "commands" / f"{name}.py").write_text(
            COMMAND.format(name=name, at_import=at_import, run=run))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), str(ROOT)]), COLUMNS="200")
    env.pop("APPROXKIT_DEBUG", None)
    return env
