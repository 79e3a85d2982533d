"""Shared test configuration: hypothesis profiles sized for CI."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
# mutation runs (tools/mutate.py): fewer examples, the same ones every run, so a mutant's
# verdict does not depend on luck
settings.register_profile(
    "mutate", max_examples=30, deadline=None, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
