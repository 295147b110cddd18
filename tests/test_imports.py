"""The package's import graph has no cycle, between modules nor between subpackages.

The graph is read from the source with :mod:`ast`; nothing is imported. A module ``m`` has an edge to
every module of the package that one of its import statements names:

- every ``import`` and ``from ... import`` counts, at module level and inside functions (a lazy import
  hides a cycle from the interpreter, not from the design); relative imports are resolved against ``m``;
- ``from pkg import name`` is an edge to ``pkg`` (its ``__init__``) and, when ``pkg.name`` is a module, to
  that module too; so ``from . import sibling`` depends on the package's ``__init__``: it is answered by
  the package object, whatever the ``__init__`` has bound to that name by then;
- ``import a.b.c`` and ``from a.b.c import x`` also import the packages ``a`` and ``a.b``: edges to their
  ``__init__`` modules, except to the packages that hold ``m`` itself (they are already being imported
  when ``m`` runs, so passing through them on the way to a sibling is no dependency; a package's
  ``__init__`` re-exporting its submodules is no cycle);
- imports under ``if TYPE_CHECKING:`` are left out: they never run, so a cycle through one is allowed
  (it can only be a cycle of annotations).

At the package level, ``p -> q`` when a module of subpackage ``p`` imports a module of ``q`` (a module
belongs to the package that holds it, an ``__init__`` to its own package). Edges between a package and
its own subpackages or parents are left out, so ``mpeg4fa.table.io`` importing ``mpeg4fa.errors`` is no
package cycle, but ``mpeg4fa.timing -> mpeg4fa.speech -> mpeg4fa.timing`` is.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "mpeg4fa"


def module_files(root: Path = ROOT, package: str = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> file, for every module of ``package`` under ``root``."""
    modules: dict[str, Path] = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _import_nodes(node: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import statement under ``node`` (functions and classes included), except TYPE_CHECKING ones."""
    if isinstance(node, ast.If) and _is_type_checking(node.test):
        for statement in node.orelse:
            yield from _import_nodes(statement)
        return
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        yield node
        return
    for child in ast.iter_child_nodes(node):
        yield from _import_nodes(child)


def _with_parents(name: str) -> Iterator[str]:
    """``a.b.c`` -> ``a``, ``a.b``, ``a.b.c``."""
    parts = name.split(".")
    for i in range(1, len(parts) + 1):
        yield ".".join(parts[:i])


def module_imports(name: str, path: Path, modules: Mapping[str, Path]) -> set[str]:
    """The modules of the package that module ``name`` (at ``path``) imports."""
    is_package = path.name == "__init__.py"
    # The packages that hold the module are already (being) imported when it runs, so reaching them on
    # the way to a dotted name is no dependency; naming one in ``from pkg import name`` is.
    own_packages = set(_with_parents(name if is_package else name.rpartition(".")[0]))
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    explicit: set[str] = set()
    implicit: set[str] = set()
    for node in _import_nodes(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                explicit.add(alias.name)
                implicit.update(_with_parents(alias.name.rpartition(".")[0]))
            continue
        if node.level:
            base = name.split(".") if is_package else name.split(".")[:-1]
            base = base[: len(base) - (node.level - 1)]
            base_name = ".".join([*base, node.module] if node.module else base)
        else:
            assert node.module is not None
            base_name = node.module
        explicit.add(base_name)
        implicit.update(_with_parents(base_name.rpartition(".")[0]))
        explicit.update(f"{base_name}.{alias.name}" for alias in node.names)
    targets = explicit | (implicit - own_packages)
    return {t for t in targets if t in modules and t != name}


def import_graph(modules: Mapping[str, Path]) -> dict[str, set[str]]:
    """Module -> the modules it imports."""
    return {name: module_imports(name, path, modules) for name, path in modules.items()}


def package_graph(graph: Mapping[str, set[str]], modules: Mapping[str, Path]) -> dict[str, set[str]]:
    """Package -> the packages its modules import, without edges between a package and its ancestors."""

    def package_of(module: str) -> str:
        return module if modules[module].name == "__init__.py" else module.rpartition(".")[0]

    def related(a: str, b: str) -> bool:
        return a == b or a.startswith(b + ".") or b.startswith(a + ".")

    packages: dict[str, set[str]] = {}
    for module, targets in graph.items():
        source = package_of(module)
        edges = packages.setdefault(source, set())
        for target in targets:
            dest = package_of(target)
            if not related(source, dest):
                edges.add(dest)
    return packages


def find_cycle(graph: Mapping[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None; deterministic (sorted order)."""
    WHITE, GREY, BLACK = 0, 1, 2
    colour = dict.fromkeys(graph, WHITE)
    for start in sorted(graph):
        if colour[start] != WHITE:
            continue
        stack: list[tuple[str, Iterator[str]]] = [(start, iter(sorted(graph[start])))]
        colour[start] = GREY
        while stack:
            node, children = stack[-1]
            for child in children:
                if colour.get(child, BLACK) == GREY:
                    path = [n for n, _ in stack]
                    return [*path[path.index(child) :], child]
                if colour.get(child) == WHITE:
                    colour[child] = GREY
                    stack.append((child, iter(sorted(graph[child]))))
                    break
            else:
                colour[node] = BLACK
                stack.pop()
    return None


def _assert_acyclic(graph: Mapping[str, set[str]], what: str) -> None:
    cycle = find_cycle(graph)
    assert cycle is None, f"{what} import cycle: " + " -> ".join(cycle or [])


MODULES = module_files()


@cache
def project_graph() -> dict[str, set[str]]:
    """``import_graph(MODULES)``, read when a test first needs it (not by every worker's collection)."""
    return import_graph(MODULES)


def test_the_graph_is_read() -> None:
    assert "mpeg4fa.table.io" in MODULES
    assert "mpeg4fa.table" in MODULES
    assert "mpeg4fa.table.fap_table" in project_graph()["mpeg4fa.table.io"]
    assert "mpeg4fa.errors" in project_graph()["mpeg4fa.table.io"]


def test_no_module_cycle() -> None:
    _assert_acyclic(project_graph(), "module")


def test_no_package_cycle() -> None:
    _assert_acyclic(package_graph(project_graph(), MODULES), "package")


def _write(root: Path, files: Mapping[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def test_a_module_cycle_is_found(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/sub/__init__.py": "from .b import B\n",
            "pkg/a.py": "from .sub import b\n",
            "pkg/sub/b.py": "def f():\n    from ..a import thing\n",
            "pkg/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import d\n",
            "pkg/d.py": "import pkg.c\nimport pkg.sub.b\n",
        },
    )
    modules = module_files(tmp_path, "pkg")
    graph = import_graph(modules)
    assert graph["pkg.a"] == {"pkg.sub", "pkg.sub.b"}
    assert graph["pkg.sub"] == {"pkg.sub.b"}
    assert graph["pkg.sub.b"] == {"pkg.a"}  # the function-level import counts
    assert graph["pkg.c"] == set()  # TYPE_CHECKING only
    assert graph["pkg.d"] == {"pkg.c", "pkg.sub", "pkg.sub.b"}  # pkg is d's own package
    assert find_cycle(graph) == ["pkg.a", "pkg.sub", "pkg.sub.b", "pkg.a"]
    with pytest.raises(AssertionError, match=r"module import cycle: pkg\.a -> pkg\.sub -> pkg\.sub\.b -> pkg\.a"):
        _assert_acyclic(graph, "module")


def test_from_the_own_package_is_an_edge_to_its_init(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "from .r import R\nfrom . import t\n",
            "pkg/r.py": "from . import s\n",
            "pkg/s.py": "",
            "pkg/t.py": "from .s import S\n",
        },
    )
    graph = import_graph(module_files(tmp_path, "pkg"))
    assert graph["pkg"] == {"pkg.r", "pkg.t"}
    assert graph["pkg.r"] == {"pkg", "pkg.s"}
    assert graph["pkg.t"] == {"pkg.s"}
    assert find_cycle(graph) == ["pkg", "pkg.r", "pkg"]


def test_a_package_cycle_is_found(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/x/__init__.py": "",
            "pkg/x/one.py": "from ..y import two\n",
            "pkg/x/three.py": "",
            "pkg/x/inner/__init__.py": "from ..three import T\n",
            "pkg/y/__init__.py": "",
            "pkg/y/two.py": "",
            "pkg/y/four.py": "from ..x import three\n",
        },
    )
    modules = module_files(tmp_path, "pkg")
    graph = import_graph(modules)
    assert find_cycle(graph) is None
    packages = package_graph(graph, modules)
    assert packages["pkg.x.inner"] == set()  # its parent package: left out
    assert find_cycle(packages) == ["pkg.x", "pkg.y", "pkg.x"]
    with pytest.raises(AssertionError, match=r"package import cycle: pkg\.x -> pkg\.y -> pkg\.x"):
        _assert_acyclic(packages, "package")
