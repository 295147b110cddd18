"""Suite-wide: the hypothesis profiles, the working-tree check, and a session cache of synthesised speech.

- ``tests/hypothesis_profiles.py`` registers the profiles (``default``, ``nightly``) and loads the one
  ``HYPOTHESIS_PROFILE`` names, before any test module is imported.
- ``tests/worktree.py``: the session fails when the tests left a new or changed file in the checkout.
- ``speech`` (``tests/speech_cache.py``): espeak-ng's timeline and audio for a script, synthesised once per
  script text, voice and options (per process: each pytest-xdist worker has its own).  It is for tests
  whose subject is what is done with speech; tests of the synthesis itself (determinism, workers,
  timeouts, faults) call the engine.
"""

from __future__ import annotations

import pytest

from tests import hypothesis_profiles  # noqa: F401  (registers and loads the profiles)
from tests.speech_cache import SpeechCache
from tests.worktree import pytest_sessionfinish, pytest_sessionstart, pytest_terminal_summary

__all__ = ["pytest_sessionfinish", "pytest_sessionstart", "pytest_terminal_summary", "speech"]


@pytest.fixture(scope="session")
def speech(tmp_path_factory: pytest.TempPathFactory) -> SpeechCache:
    """Synthesised speech shared by the tests of one process (see :class:`SpeechCache`)."""
    return SpeechCache(tmp_path_factory.mktemp("speech"))
