"""The registry of subcommands: each module adds its parser and sets ``run`` on it.

The commands are imported by their own names (``from .cmd_x import register``), not through the package
(``from . import cmd_x``): the package's ``__init__`` imports this module.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from .cmd_animate import register as register_animate
from .cmd_check import register as register_check
from .cmd_conform import register as register_conform
from .cmd_convert import register as register_convert
from .cmd_decode import register as register_decode
from .cmd_encode import register as register_encode
from .cmd_import import register as register_import
from .cmd_inspect import register as register_inspect
from .cmd_plot import register as register_plot
from .cmd_render import register as register_render
from .cmd_speak import register as register_speak
from .cmd_ssml import register as register_ssml
from .cmd_tables import register as register_tables
from .cmd_voices import register as register_voices

Register = Callable[["argparse._SubParsersAction[argparse.ArgumentParser]"], None]

REGISTRY: list[Register] = [
    register_check,
    register_tables,
    register_convert,
    register_animate,
    register_plot,
    register_speak,
    register_voices,
    register_encode,
    register_decode,
    register_inspect,
    register_conform,
    register_import,
    register_ssml,
    register_render,
]
