"""The phoneme/bookmark-to-FAP converter (the paper, sections 3 and 4)."""

from .convert import Conversion, ConverterOptions, convert, frame_count, resolve_bookmark_times
from .curves import Transition
from .visemes import Coarticulation, phoneme_visemes

__all__ = [
    "Coarticulation",
    "Conversion",
    "ConverterOptions",
    "Transition",
    "convert",
    "frame_count",
    "phoneme_visemes",
    "resolve_bookmark_times",
]
