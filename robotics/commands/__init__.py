"""The robotics subcommands of the approxkit CLI (registered as ``approxkit.commands`` entry points).

``DESCRIPTIONS`` is what ``approxkit --help`` lists for each of them without importing its
module; keep this file free of imports.
"""

DESCRIPTIONS = {
    "reproduce": "the paper's experiment end to end: tables, cases, figures, report",
    "verify": "fleet-safety verdict for one config (exit 0 accepted, 1 rejected)",
}
