"""The README's library example runs as printed, in a temporary folder (it writes ``joy.fap`` where it runs)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def library_example() -> str:
    """The Python block under the README's "## Library example" heading."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Library example\n", 1)[1].split("\n## ", 1)[0]
    found = re.search(r"^```python\n(.*?)^```$", section, re.MULTILINE | re.DOTALL)
    assert found, "no ```python block under ## Library example"
    return found.group(1)


def test_the_library_example_runs_in_a_temporary_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    code = library_example()
    shutil.copytree(ROOT / "examples", tmp_path / "examples", ignore=shutil.ignore_patterns("out"))
    monkeypatch.chdir(tmp_path)  # its paths are relative to the checkout: examples/..., joy.fap
    exec(compile(code, "README.md (library example)", "exec"), {"__name__": "readme_example"})  # noqa: S102
    assert (tmp_path / "joy.fap").read_text().startswith("2.1 ")
    assert capsys.readouterr().out.strip()  # it prints FAP 2's first rows
    assert not (ROOT / "joy.fap").exists()
