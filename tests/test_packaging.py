"""The wheel, installed into a fresh virtual environment, works from outside the checkout.

The package lives at the top level (``mpeg4fa/``), so a test run from the checkout imports it from there
whatever the wheel holds: only an installed wheel shows a packaging hole (a data file or a subpackage left
out of it). The wheel is built from a copy of the tracked files without build isolation (no network), and
installed without its dependencies, which the fresh environment borrows from this one through a ``.pth``
line (a folder named there is not scanned for ``.pth`` files, so this environment's editable install of
mpeg4fa stays out of sight).
"""

from __future__ import annotations

import os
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


def _run_installed(bindir: Path, argvs: list[list[str]], cwd: Path) -> None:
    """``mpeg4fa ARGV`` for each command line, in order, with the installed package: each in a process of its
    own, forked from one interpreter of that venv that has imported mpeg4fa (``tests/robustness/
    forked_cli.py``, without the checkout on ``sys.path``): one interpreter and numpy start-up for them all.
    The console script itself runs in the tests of ``--version``.  Each must exit 0."""
    from tests.robustness.forked_cli import run_many

    for argv, row in zip(argvs, run_many(argvs, cwd, python=bindir / "python", checkout=False)):
        assert row["exit"] == 0, (argv, row)


def _compiler_available() -> bool:
    """Whether setup.py can build the compiled FAP core here: a C compiler and the Python headers."""
    headers = Path(sysconfig.get_paths()["include"], "Python.h").is_file()
    return headers and any(shutil.which(cc) for cc in ("cc", "gcc", "clang"))


def _build_and_install(tmp: Path, env: dict[str, str] | None = None) -> tuple[Path, list[str], set[str]]:
    """Build the wheel from the tracked files (``env``: the build's environment) and install it into a fresh
    venv: (its bin folder, the tracked files under mpeg4fa/, the names in the wheel)."""
    pytest.importorskip("setuptools", minversion="77")  # PEP 639 license fields (pyproject.toml)
    pytest.importorskip("wheel")
    tracked = _tracked_files()
    source = tmp / "source"
    for name in tracked:
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, source / name)
    dist = tmp / "dist"
    cmd = [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "-w", str(dist), "."]
    build = subprocess.run(cmd, cwd=source, capture_output=True, text=True, timeout=300, check=False, env=env)
    assert build.returncode == 0, f"{' '.join(cmd)} exited {build.returncode}:\n{build.stdout}\n{build.stderr}"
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
    return venv / "bin", package_files, in_wheel


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str], set[str]]:
    """The wheel as this machine builds it, installed in a fresh venv."""
    return _build_and_install(tmp_path_factory.mktemp("packaging"))


@pytest.fixture(scope="module")
def installed(built: tuple[Path, list[str], set[str]]) -> tuple[Path, list[str]]:
    """A fresh venv with the wheel installed: (its bin folder, the tracked files under mpeg4fa/)."""
    return built[0], built[1]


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
    _run_installed(
        bindir,
        [
            ["encode", "s.txt", "-o", "s.mp4"],
            ["decode", "s.mp4", "-o", "fap.fap"],
            ["decode", "s.mp4", "--path", "vtts", "-o", "vtts.fap"],
            ["conform", "s.mp4"],
            ["render", "--sheet", "visemes", "-o", "sheet.png"],
        ],
        tmp_path,
    )
    assert (tmp_path / "fap.fap").read_bytes() == (tmp_path / "vtts.fap").read_bytes()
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


def _core_line(bindir: Path, cwd: Path) -> str:
    """What ``mpeg4fa --version`` says on stderr about the FAP core (MPEG4FA_PURE unset: the default core)."""
    env = {k: v for k, v in os.environ.items() if k != "MPEG4FA_PURE"}
    run = subprocess.run(
        [str(bindir / "mpeg4fa"), "--version"], cwd=cwd, env=env, capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stderr
    return run.stderr.strip()


def test_the_wheel_carries_the_compiled_core_where_it_can_be_built(
    built: tuple[Path, list[str], set[str]], tmp_path: Path
) -> None:
    bindir, _, in_wheel = built
    compiled = [name for name in in_wheel if re.fullmatch(r"mpeg4fa/codecs/fba/_fbacore\..+\.so", name)]
    writer = [name for name in in_wheel if re.fullmatch(r"mpeg4fa/table/_fapformat\..+\.so", name)]
    if _compiler_available():
        assert len(compiled) == 1, sorted(n for n in in_wheel if "_fbacore" in n)
        assert len(writer) == 1, sorted(n for n in in_wheel if "_fapformat" in n)
        assert _core_line(bindir, tmp_path) == "FAP core: compiled (C)"
    else:  # this machine has no compiler or no Python headers: the wheel is the pure-Python fallback
        assert not compiled and not writer
        assert _core_line(bindir, tmp_path) == "FAP core: pure Python (compiled core not built)"


def test_a_build_without_a_c_compiler_installs_the_pure_core(
    built: tuple[Path, list[str], set[str]], tmp_path_factory: pytest.TempPathFactory
) -> None:
    """CC=/bin/false: the extension's build fails (setup.py's optional=True), the wheel still builds and
    installs, and the pure-Python core codes the same stream and table as the wheel built normally."""
    tmp = tmp_path_factory.mktemp("packaging_no_cc")
    bindir, _, in_wheel = _build_and_install(tmp, {**os.environ, "CC": "/bin/false"})
    assert not [name for name in in_wheel if name.endswith(".so")]
    work = tmp / "work"
    work.mkdir()
    assert _core_line(bindir, work) == "FAP core: pure Python (compiled core not built)"
    (work / "s.txt").write_text(SCRIPT, encoding="utf-8")
    outputs = []
    for where in (bindir, built[0]):  # the fallback's install, then the normal one
        _run_installed(where, [["encode", "s.txt", "-o", "s.mp4"], ["decode", "s.mp4", "-o", "fap.fap"]], work)
        outputs.append(((work / "s.mp4").read_bytes(), (work / "fap.fap").read_bytes()))
    assert outputs[0] == outputs[1]
