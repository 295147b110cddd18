"""The README's library example runs as printed and writes ``joy.fap`` into a temporary folder of its own."""

from __future__ import annotations

import re
import shutil
import tempfile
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
    monkeypatch.chdir(tmp_path)  # its inputs are relative to the checkout: examples/...
    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))  # where tempfile.mkdtemp() makes its folder
    exec(compile(code, "README.md (library example)", "exec"), {"__name__": "readme_example"})  # noqa: S102
    (written,) = temp.glob("*/joy.fap")  # in a temporary folder of its own
    assert written.read_text().startswith("2.1 ")
    assert capsys.readouterr().out.strip()  # it prints FAP 2's first rows
    assert not (tmp_path / "joy.fap").exists()
    assert not (ROOT / "joy.fap").exists()
