"""The robotics subcommands of the approxkit CLI (registered as ``approxkit.commands`` entry points)."""
