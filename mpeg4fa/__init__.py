"""mpeg4fa: MPEG-4 Visual Text-to-Speech.

Text with ``<FAP n (s) a T>`` bookmarks becomes speech and a synchronised table of MPEG-4 face animation
parameters (FAPs), following Ostermann et al., "Integration of talking heads and text-to-speech
synthesizers for visual TTS".  The public API is re-exported here.

The face vocabulary and the FAP table are imported when first used (PEP 562): ``import mpeg4fa`` alone
imports neither numpy nor the tables, so that the command line (``mpeg4fa.__main__``) can choose how numpy
starts before it is imported.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from ._version import __version__
from .errors import ConformanceMismatch, Diagnostic, InputError, Mpeg4faError, ScriptError, UsageError

if TYPE_CHECKING:
    from .face import FAPS, Fapu, FapuKind, fap
    from .table.fap_table import FapFrame, FapTable, parse_fps

__all__ = [
    "FAPS",
    "ConformanceMismatch",
    "Diagnostic",
    "FapFrame",
    "FapTable",
    "Fapu",
    "FapuKind",
    "InputError",
    "Mpeg4faError",
    "ScriptError",
    "UsageError",
    "__version__",
    "fap",
    "parse_fps",
]

# name -> the module it is re-exported from, imported on first access
_LAZY = {
    "FAPS": ".face",
    "Fapu": ".face",
    "FapuKind": ".face",
    "fap": ".face",
    "FapFrame": ".table.fap_table",
    "FapTable": ".table.fap_table",
    "parse_fps": ".table.fap_table",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'mpeg4fa' has no attribute {name!r}")
    value = getattr(import_module(module, __name__), name)
    globals()[name] = value  # once: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
