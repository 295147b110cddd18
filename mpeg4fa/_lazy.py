"""Re-exports of a package imported on first use (PEP 562).

A package whose ``__init__`` imported every submodule made each of its modules cost all of them: a command
line that needs one function of :mod:`mpeg4fa.systems` (the container sniffer) paid for construct and every
box.  With :func:`lazy_exports` the package's names stay where they were (``from mpeg4fa.systems import
read_mp4``), and their modules are imported when a name is first asked for.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(package: str, names: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``, whose name ``n`` comes from module ``names[n]``
    (relative to the package); each is imported once, then kept in the package's namespace."""
    namespace = sys.modules[package].__dict__

    def __getattr__(name: str) -> Any:
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(module, package), name)
        namespace[name] = value  # later lookups do not come here
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(names))

    return __getattr__, __dir__
