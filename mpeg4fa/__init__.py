"""mpeg4fa: MPEG-4 Visual Text-to-Speech.

Text with ``<FAP n (s) a T>`` bookmarks becomes speech and a synchronised table of MPEG-4 face animation
parameters (FAPs), following Ostermann et al., "Integration of talking heads and text-to-speech
synthesizers for visual TTS".  The public API is re-exported here.
"""

from ._version import __version__
from .errors import ConformanceMismatch, Diagnostic, InputError, Mpeg4faError, ScriptError, UsageError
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
