"""A module whose function marks its sites explicitly under ``discover=False`` (for the tests)."""

import approxkit as ak


@ak.approximable(discover=False)
def explicit(xs):
    total = 0
    for x in ak.loop(xs, "items"):
        total += x
    for _ in xs:  # a plain loop: not a site without discovery
        pass
    return total * ak.param("scale", 1)
