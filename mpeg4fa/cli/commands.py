"""The registry of subcommands: each module adds its parser and sets ``run`` on it.

A command's module is imported only when its parser is needed (:func:`load`): ``mpeg4fa decode ...``
imports ``cmd_decode`` and what it needs, not the speech engine, the plot or the render modules of the
other commands (together most of a short command's start-up). :func:`names_for` tells which commands a
command line needs: only its own when it starts with a command's name, every command otherwise
(``mpeg4fa --help`` lists them all; a mistyped name is told the choices).

The commands are imported by their own names (``from .cmd_x import register``), not through the package
(``from . import cmd_x``): the package's ``__init__`` imports this module.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

Register = Callable[["argparse._SubParsersAction[argparse.ArgumentParser]"], None]

# In the order of ``mpeg4fa --help``; each name is the one its module's ``register`` adds
# (tests/test_cli_commands.py checks both).
COMMANDS: tuple[str, ...] = (
    "check",
    "tables",
    "convert",
    "animate",
    "plot",
    "speak",
    "voices",
    "encode",
    "decode",
    "inspect",
    "conform",
    "import",
    "ssml",
    "render",
)


def load(name: str) -> Register:
    """The ``register`` function of command ``name`` (importing its module now)."""
    if name == "check":
        from .cmd_check import register as check

        return check
    if name == "tables":
        from .cmd_tables import register as tables

        return tables
    if name == "convert":
        from .cmd_convert import register as convert

        return convert
    if name == "animate":
        from .cmd_animate import register as animate

        return animate
    if name == "plot":
        from .cmd_plot import register as plot

        return plot
    if name == "speak":
        from .cmd_speak import register as speak

        return speak
    if name == "voices":
        from .cmd_voices import register as voices

        return voices
    if name == "encode":
        from .cmd_encode import register as encode

        return encode
    if name == "decode":
        from .cmd_decode import register as decode

        return decode
    if name == "inspect":
        from .cmd_inspect import register as inspect

        return inspect
    if name == "conform":
        from .cmd_conform import register as conform

        return conform
    if name == "import":
        from .cmd_import import register as import_

        return import_
    if name == "ssml":
        from .cmd_ssml import register as ssml

        return ssml
    if name == "render":
        from .cmd_render import register as render

        return render
    raise KeyError(name)


def names_for(argv: Sequence[str] | None) -> tuple[str, ...]:
    """The commands whose parsers the command line ``argv`` needs (``None``: all of them).

    Only the command's own when ``argv`` starts with a command's name (argparse takes a subcommand by its
    exact name only); none for ``--version`` first; all of them otherwise: no command, another option first
    (``--help``), or a name that is no command's.
    """
    if argv and argv[0] in COMMANDS:
        return (argv[0],)
    if argv and argv[0] == "--version":  # it exits while being parsed: no command's modules are needed
        return ()
    return COMMANDS


def register_all(sub: argparse._SubParsersAction[argparse.ArgumentParser], names: Sequence[str] = COMMANDS) -> None:
    """Add the parsers of ``names`` (default: every command) to ``sub``, in the order of :data:`COMMANDS`."""
    for name in COMMANDS:
        if name in names:
            load(name)(sub)


def load_all() -> list[Register]:
    """Every command's ``register``, importing all of their modules now: for a process that forks a child per
    command line (each child would import its command's modules anew) or that caps its memory afterwards."""
    return [load(name) for name in COMMANDS]
