"""The registry of subcommands (``mpeg4fa/cli/commands.py``): every command is listed by ``--help`` and found
by its name, and a command line imports only its own command's modules."""

from __future__ import annotations

import argparse
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from mpeg4fa.cli import build_parser, commands, main

ROOT = Path(__file__).resolve().parent.parent


def _subcommands(parser: argparse.ArgumentParser) -> list[str]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(action.choices)


def test_each_name_is_the_one_its_module_registers() -> None:
    for name in commands.COMMANDS:
        parser = argparse.ArgumentParser()
        commands.load(name)(parser.add_subparsers())
        assert _subcommands(parser) == [name]
    with pytest.raises(KeyError):
        commands.load("nonsense")


def test_help_lists_every_command_in_order(capsys: pytest.CaptureFixture[str]) -> None:
    assert _subcommands(build_parser()) == list(commands.COMMANDS)
    assert main(["--help"]) == 0
    listed = [
        line.split()[0] for line in capsys.readouterr().out.splitlines() if line[:4] == "    " and line[4:5] != " "
    ]
    assert listed == list(commands.COMMANDS)


@pytest.mark.parametrize(
    ("argv", "needed"),
    [
        (["decode", "x.mp4", "-o", "-"], ["decode"]),
        (["render", "--help"], ["render"]),
        ([], list(commands.COMMANDS)),
        (["--help"], list(commands.COMMANDS)),
        (["--version"], []),  # it exits while parsed
        (["-h", "decode"], list(commands.COMMANDS)),
        (["decod", "x.mp4"], list(commands.COMMANDS)),  # no command's name: argparse tells the choices
    ],
)
def test_parser_of_a_command_line(argv: list[str], needed: list[str]) -> None:
    assert _subcommands(build_parser(argv)) == needed


def test_a_mistyped_command_is_told_every_choice(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["decod", "x.mp4"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'decod'" in err
    assert all(repr(name) in err for name in commands.COMMANDS), err


def test_a_command_line_imports_only_its_own_commands_modules() -> None:
    probe = textwrap.dedent(
        """
        import sys
        from mpeg4fa.cli import main
        assert main(["tables", "fapu"]) == 0
        print(sorted(m for m in sys.modules if m.startswith("mpeg4fa.cli.cmd_")), file=sys.stderr)
        """
    )
    run = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True)
    assert run.stderr.strip() == "['mpeg4fa.cli.cmd_tables']"
