"""The registry of subcommands: each module adds its parser and sets ``run`` on it."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from . import (
    cmd_animate,
    cmd_check,
    cmd_conform,
    cmd_convert,
    cmd_decode,
    cmd_encode,
    cmd_import,
    cmd_inspect,
    cmd_plot,
    cmd_render,
    cmd_speak,
    cmd_tables,
    cmd_voices,
)

Register = Callable[["argparse._SubParsersAction[argparse.ArgumentParser]"], None]

REGISTRY: list[Register] = [
    cmd_check.register,
    cmd_tables.register,
    cmd_convert.register,
    cmd_animate.register,
    cmd_plot.register,
    cmd_speak.register,
    cmd_voices.register,
    cmd_encode.register,
    cmd_decode.register,
    cmd_inspect.register,
    cmd_conform.register,
    cmd_import.register,
    cmd_render.register,
]
