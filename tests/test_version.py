"""One version: ``mpeg4fa --version`` (the real CLI), ``mpeg4fa.__version__`` and the installed metadata
(the editable install's, made from pyproject.toml, which reads mpeg4fa/_version.py) agree, and
CHANGELOG.md has a section for it."""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest

import mpeg4fa

ROOT = Path(__file__).resolve().parents[1]
STALE = "the installed metadata is stale: run `make .venv/.mpeg4fa-installed` (or pip install -e .)"


def _cli_version() -> str:
    run = subprocess.run(
        [sys.executable, "-m", "mpeg4fa", "--version"], capture_output=True, text=True, timeout=120, check=False
    )
    assert run.returncode == 0, run.stderr
    found = re.fullmatch(r"mpeg4fa (\S+)\n", run.stdout)
    assert found, f"unexpected --version output: {run.stdout!r}"
    return found.group(1)


def test_cli_package_and_metadata_agree() -> None:
    cli = _cli_version()
    metadata = importlib.metadata.version("mpeg4fa")
    assert cli == mpeg4fa.__version__, (cli, mpeg4fa.__version__)
    assert metadata == mpeg4fa.__version__, (metadata, mpeg4fa.__version__, STALE)


def test_the_version_has_one_source() -> None:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in project["project"], "a static version in pyproject.toml would be a second source"
    assert "version" in project["project"]["dynamic"]
    attr = project["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    module, name = attr.rsplit(".", 1)
    source = (ROOT / (module.replace(".", "/") + ".py")).read_text(encoding="utf-8")
    assigned = re.findall(rf'^{name} = "([^"]+)"$', source, re.MULTILINE)
    assert assigned == [mpeg4fa.__version__]


def test_the_changelog_has_the_version() -> None:
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    headings = re.findall(r"^## \[([^\]]+)\]", changelog, re.MULTILINE)
    assert headings[0] == "Unreleased"
    assert mpeg4fa.__version__ in headings[1:], headings


def test_the_license_is_declared_and_shipped() -> None:
    metadata = importlib.metadata.metadata("mpeg4fa")
    assert metadata["License-Expression"] == "MIT", STALE
    assert "LICENSE" in (metadata.get_all("License-File") or []), STALE
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License\n")
    assert not [c for c in metadata.get_all("Classifier") or [] if c.startswith("License ::")]
