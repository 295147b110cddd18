"""``python -m mpeg4fa`` and the ``mpeg4fa`` command: :func:`run`, then :func:`mpeg4fa.cli.main`."""

from __future__ import annotations

import os
import sys

_BLAS_THREADS = "OPENBLAS_NUM_THREADS"


def run() -> int:
    """The command line in a process of its own: numpy started with one BLAS thread, then ``cli.main()``.

    Every command imports numpy, and none does linear algebra; OpenBLAS, which numpy loads, starts a pool of
    threads that spin for about 0.1 s of CPU at every start (2 cores).  It reads the variable once, when it
    is loaded, so the variable is set for that import only: the processes a command starts (an external
    decoder under ``conform --decoder``) see the user's environment.  A value the user set is kept.
    """
    if "numpy" not in sys.modules and _BLAS_THREADS not in os.environ:
        os.environ[_BLAS_THREADS] = "1"
        try:
            import numpy  # noqa: F401  (loads OpenBLAS now, with one thread)
        finally:
            del os.environ[_BLAS_THREADS]
    from .cli import main

    return main()


if __name__ == "__main__":
    sys.exit(run())
