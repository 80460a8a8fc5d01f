"""Test-suite settings: Hypothesis draws the same examples on every run by default.

``make test`` is the gate that decides whether a change lands, so it must not pass or
fail by chance. The property tests therefore run derandomized (the examples follow from
each test's name) unless ``WINGFIELD_HYPOTHESIS=explore`` asks for fresh random
examples, which is how new edge cases are found; a failure found that way is pinned
with ``@example`` in the test.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile(os.environ.get("WINGFIELD_HYPOTHESIS", "deterministic"))
