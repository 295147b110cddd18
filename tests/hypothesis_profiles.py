"""Hypothesis profiles of the suite, and :func:`examples`, which scales a test's own example count by them.

``default`` (what ``make test`` and CI run) runs half of every test's own count (at least 10), so that the
suite finishes in a few minutes on two cores (issue 20); ``full`` runs each test's own count (what the
suite ran before), ``nightly`` ten times that, for the long robustness runs::

    HYPOTHESIS_PROFILE=nightly MPEG4FA_FULL_ROBUSTNESS=1 .venv/bin/python -m pytest tests/robustness
    .venv/bin/python -m pytest --hypothesis-profile nightly

The profile is chosen by ``--hypothesis-profile NAME`` (hypothesis' own pytest option) or by the
``HYPOTHESIS_PROFILE`` environment variable; the option wins.  Tests write
``@settings(max_examples=examples(60), ...)``: 30 under ``default``, 60 under ``full``, 600 under ``nightly``.

The exhaustive loops (a cut at every byte, every bit flipped) run a fast default that still covers each
input's structure: every byte of its head, tail and unit headers, an even stride elsewhere.
:func:`exhaustive` is true under ``nightly`` or with ``MPEG4FA_FULL_ROBUSTNESS=1``: they then run in full.
"""

from __future__ import annotations

import os

from hypothesis import settings

__all__ = ["BASE_EXAMPLES", "PROFILES", "examples", "exhaustive"]

BASE_EXAMPLES = 100  # hypothesis' own default max_examples: the ``full`` profile's, and the unit of scaling
MIN_EXAMPLES = 10  # no test runs fewer under a profile that scales down

# name -> max_examples of a test that states no count; a stated count is scaled by the same ratio
PROFILES = {"default": 50, "full": BASE_EXAMPLES, "nightly": 10 * BASE_EXAMPLES}

for _name, _max in PROFILES.items():
    settings.register_profile(_name, max_examples=_max)

_chosen = os.environ.get("HYPOTHESIS_PROFILE") or "default"
if _chosen not in PROFILES:
    raise ValueError(f"HYPOTHESIS_PROFILE={_chosen!r}: the profiles are {', '.join(PROFILES)}")
settings.load_profile(_chosen)  # "default" too: registering it again does not reload hypothesis' own


def examples(count: int) -> int:
    """``count`` (a test's example count under the default profile) scaled by the profile in use.

    Read when the test module is imported, i.e. after ``--hypothesis-profile`` has been applied.
    """
    scaled = count * settings.default.max_examples // BASE_EXAMPLES
    return max(scaled, min(count, MIN_EXAMPLES))


def exhaustive() -> bool:
    """Whether the exhaustive loops run in full: under ``nightly`` or with ``MPEG4FA_FULL_ROBUSTNESS=1``.

    Read when the test module is imported, like :func:`examples`.
    """
    return os.environ.get("MPEG4FA_FULL_ROBUSTNESS") == "1" or settings.default.max_examples > BASE_EXAMPLES
