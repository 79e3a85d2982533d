"""Small example workloads for docs, tests and trying the CLI (``approxkit profile``)."""
