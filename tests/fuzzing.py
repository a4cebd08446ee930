"""Shared settings of the property-based fuzz tests (hypothesis).

By default each fuzz test runs a CI-sized, derandomised batch (the same examples every
run, so CI is reproducible). ``KINOPLAN_FUZZ=long`` (or ``pytest --fuzz-long``) runs
``LONG_FACTOR`` times as many examples, randomised, for a deeper search::

    KINOPLAN_FUZZ=long .venv/bin/python -m pytest -q -k fuzz

Strategies here draw from the whole float64 range, with ``{-1, 0, 1}``-style ties and
extreme magnitudes mixed in (as Ruckig's random tests do), since the defects these tests
guard against live at the extremes.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

LONG = os.environ.get("KINOPLAN_FUZZ", "").strip().lower() == "long"
LONG_FACTOR = 50


def fuzz(examples: int):
    """``@settings`` for a fuzz test: ``examples`` in CI, ``LONG_FACTOR`` times more when long."""
    return settings(
        max_examples=examples * LONG_FACTOR if LONG else examples,
        deadline=None,
        derandomize=not LONG,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large],
    )


#: Any finite float64, with the interesting ones (0, +-1, tiny, huge) drawn often.
finite = st.one_of(
    st.sampled_from([0.0, 1.0, -1.0, 0.5, 5e-324, -5e-324, 1e-300, 1e300, -1e300, 1.7976931348623157e308]),
    st.floats(allow_nan=False, allow_infinity=False),
    st.floats(-1e3, 1e3, allow_nan=False),
)

#: Finite numbers > 0.
positive = st.one_of(
    st.sampled_from([1.0, 0.5, 5e-324, 1e-300, 1e300, 1.7976931348623157e308]),
    st.floats(min_value=0.0, exclude_min=True, allow_infinity=False),
)


def states(elements=finite):
    """One state ``[x, y, vx, vy]`` as a list of floats."""
    return st.lists(elements, min_size=4, max_size=4)


#: Things that are not numbers at all, or numbers in disguise (refused, never parsed).
junk = st.one_of(
    st.none(),
    st.text(max_size=5),
    st.sampled_from(["1.5", "nan", "inf", b"1", 1 + 2j, [1, "2"], {"x": 1}, object()]),
)
