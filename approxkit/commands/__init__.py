"""Built-in subcommands of the approxkit CLI (each registered as an entry point)."""
