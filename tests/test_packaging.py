"""The wheel, installed into a fresh virtual environment, works from outside the checkout.

The package lives at the top level (``mpeg4fa/``), so a test run from the checkout imports it from there
whatever the wheel holds: only an installed wheel shows a packaging hole (a data file or a subpackage left
out of it). The wheel is built from a copy of the tracked files without build isolation (no network), and
installed without its dependencies, which the fresh environment borrows from this one through a ``.pth``
line (a folder named there is not scanned for ``.pth`` files, so this environment's editable install of
mpeg4fa stays out of sight).
"""

from __future__ import annotations

import re
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# One wheel for both tests: under pytest-xdist's loadgroup they run on one worker, which builds it once.
pytestmark = pytest.mark.xdist_group("packaging")

SCRIPT = "Hello <FAP 2 1 40 300> there. <FAP 31 120 200>Eyebrows up.\n"


def _tracked_files() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("the packaging test copies the tracked files of a git checkout")
    out = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True, check=True).stdout
    return [name for name in out.decode("utf-8").split("\0") if name and (ROOT / name).is_file()]


def _run(cmd: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    result = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, check=False)
    assert result.returncode == 0, f"{' '.join(cmd)} exited {result.returncode}:\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str]]:
    """A fresh venv with the wheel installed: (its bin folder, the tracked files under mpeg4fa/)."""
    pytest.importorskip("setuptools", minversion="77")  # PEP 639 license fields (pyproject.toml)
    pytest.importorskip("wheel")
    tmp = tmp_path_factory.mktemp("packaging")
    tracked = _tracked_files()
    source = tmp / "source"
    for name in tracked:
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, source / name)
    dist = tmp / "dist"
    _run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "-w", str(dist), "."],
        cwd=source,
    )
    (wheel,) = dist.glob("mpeg4fa-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp)
    fresh_python = venv / "bin" / "python"
    purelib = _run(
        [str(fresh_python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=tmp
    ).stdout.strip()
    borrowed = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"], *site.getsitepackages()}
    Path(purelib, "borrowed_dependencies.pth").write_text("\n".join(sorted(borrowed)) + "\n", encoding="utf-8")
    _run(
        [sys.executable, "-m", "pip", "--python", str(fresh_python), "install", "--quiet", "--no-deps", str(wheel)],
        cwd=tmp,
    )
    with zipfile.ZipFile(wheel) as zf:
        in_wheel = set(zf.namelist())
    package_files = [name for name in tracked if name.startswith("mpeg4fa/")]
    missing = [name for name in package_files if name not in in_wheel]
    assert not missing, f"tracked package files left out of the wheel: {missing}"
    return venv / "bin", package_files


def test_the_installed_package_is_the_wheel_and_every_module_imports(
    installed: tuple[Path, list[str]], tmp_path: Path
) -> None:
    bindir, package_files = installed
    modules = sorted(
        name[: -len(".py")].removesuffix("/__init__").replace("/", ".")
        for name in package_files
        if name.endswith(".py") and not name.endswith("__main__.py")
    )
    code = (
        "import importlib, sys, mpeg4fa\n"
        f"assert not mpeg4fa.__file__.startswith({str(ROOT)!r} + '/mpeg4fa'), mpeg4fa.__file__\n"
        f"for name in {modules!r}:\n"
        "    importlib.import_module(name)\n"
        "print(mpeg4fa.__file__)\n"
    )
    out = _run([str(bindir / "python"), "-c", code], cwd=tmp_path).stdout
    assert "site-packages" in out


def test_the_command_line_runs_from_outside_the_checkout(installed: tuple[Path, list[str]], tmp_path: Path) -> None:
    bindir, _ = installed
    mpeg4fa = str(bindir / "mpeg4fa")
    version = _run([mpeg4fa, "--version"], cwd=tmp_path).stdout
    assert version.startswith("mpeg4fa ")
    # Each of these reads package data (the face, viseme and interop tables) from the installed wheel.
    assert "open_jaw" in _run([mpeg4fa, "tables", "faps"], cwd=tmp_path).stdout
    (tmp_path / "s.txt").write_text(SCRIPT, encoding="utf-8")
    _run([mpeg4fa, "encode", "s.txt", "-o", "s.mp4"], cwd=tmp_path)
    _run([mpeg4fa, "decode", "s.mp4", "-o", "fap.fap"], cwd=tmp_path)
    _run([mpeg4fa, "decode", "s.mp4", "--path", "vtts", "-o", "vtts.fap"], cwd=tmp_path)
    assert (tmp_path / "fap.fap").read_bytes() == (tmp_path / "vtts.fap").read_bytes()
    _run([mpeg4fa, "conform", "s.mp4"], cwd=tmp_path)
    _run([mpeg4fa, "render", "--sheet", "visemes", "-o", "sheet.png"], cwd=tmp_path)
    assert (tmp_path / "sheet.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_wheel_carries_the_version_and_the_license(installed: tuple[Path, list[str]], tmp_path: Path) -> None:
    bindir, _ = installed
    (source_version,) = re.findall(
        r'^__version__ = "([^"]+)"$', (ROOT / "mpeg4fa/_version.py").read_text(), re.MULTILINE
    )
    code = (
        "import importlib.metadata as m, mpeg4fa\n"
        "d = m.distribution('mpeg4fa')\n"
        "licenses = [str(f) for f in d.files or () if str(f).endswith('.dist-info/licenses/LICENSE')]\n"
        "print(d.version, mpeg4fa.__version__, d.metadata['License-Expression'], len(licenses))\n"
    )
    out = _run([str(bindir / "python"), "-c", code], cwd=tmp_path).stdout.split()
    assert out == [source_version, source_version, "MIT", "1"]
    version = _run([str(bindir / "mpeg4fa"), "--version"], cwd=tmp_path).stdout
    assert version == f"mpeg4fa {source_version}\n"
