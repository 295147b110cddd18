"""Hypothesis profiles of the suite, and :func:`examples`, which scales a test's own example count by them.

``default`` (what ``make test`` and CI run) keeps every test's own ``max_examples``: the counts the suite
has always used.  ``nightly`` runs ten times as many, for the long robustness runs::

    HYPOTHESIS_PROFILE=nightly MPEG4FA_FULL_ROBUSTNESS=1 .venv/bin/python -m pytest tests/robustness
    .venv/bin/python -m pytest --hypothesis-profile nightly

The profile is chosen by ``--hypothesis-profile NAME`` (hypothesis' own pytest option) or by the
``HYPOTHESIS_PROFILE`` environment variable; the option wins.  Tests write
``@settings(max_examples=examples(60), ...)``: 60 under ``default``, 600 under ``nightly``.

The exhaustive loops (a cut at every byte, every bit flipped) run a fast default that still covers each
input's structure: every byte of its head, tail and unit headers, an even stride elsewhere.
:func:`exhaustive` is true under ``nightly`` or with ``MPEG4FA_FULL_ROBUSTNESS=1``: they then run in full.
"""

from __future__ import annotations

import os

from hypothesis import settings

__all__ = ["BASE_EXAMPLES", "PROFILES", "examples", "exhaustive"]

BASE_EXAMPLES = 100  # hypothesis' own default max_examples: the default profile's, and the unit of scaling

# name -> how many times a test's own example count it runs
PROFILES = {"default": 1, "nightly": 10}

for _name, _factor in PROFILES.items():
    settings.register_profile(_name, max_examples=BASE_EXAMPLES * _factor)

_chosen = os.environ.get("HYPOTHESIS_PROFILE")
if _chosen:
    if _chosen not in PROFILES:
        raise ValueError(f"HYPOTHESIS_PROFILE={_chosen!r}: the profiles are {', '.join(PROFILES)}")
    settings.load_profile(_chosen)


def examples(count: int) -> int:
    """``count`` (a test's example count under the default profile) scaled by the profile in use.

    Read when the test module is imported, i.e. after ``--hypothesis-profile`` has been applied.
    """
    return max(1, count * settings.default.max_examples // BASE_EXAMPLES)


def exhaustive() -> bool:
    """Whether the exhaustive loops run in full: under ``nightly`` or with ``MPEG4FA_FULL_ROBUSTNESS=1``.

    Read when the test module is imported, like :func:`examples`.
    """
    return os.environ.get("MPEG4FA_FULL_ROBUSTNESS") == "1" or settings.default.max_examples > BASE_EXAMPLES
