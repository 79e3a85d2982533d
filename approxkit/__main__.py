"""``python -m approxkit`` is the ``approxkit`` command."""

from approxkit.cli import run

run()
