"""Built-in subcommands of the approxkit CLI (each registered as an entry point).

``DESCRIPTIONS`` is what ``approxkit --help`` lists for each of them without importing its
module; keep this file free of imports.
"""

DESCRIPTIONS = {
    "compare": "two stored studies side by side, matched by config",
    "energy": "which energy meters work here, and why not",
    "hotspots": "where an exact run spends time and energy, per site",
    "profile": "explore approximate versions: time, energy, quality",
    "report": "re-render a stored study: table, JSON, plots",
    "sites": "list the approximation sites of a module or function",
}
