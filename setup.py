"""The optional compiled parts: the FAP-stream core (mpeg4fa/codecs/fba/_fbacore.c) and the .fap writer
(mpeg4fa/table/_fapformat.c); everything else is in pyproject.toml.

``optional=True``: where no C compiler or no Python headers exist the build of an extension fails with a
warning and the package installs without it (mpeg4fa/codecs/fba/core.py then uses the pure-Python coder,
mpeg4fa/table/fapfile.py the Python writer).
``MPEG4FA_NO_EXTENSION=1`` leaves both out on purpose (tests/test_packaging.py checks that fallback).
"""

import os

from setuptools import Extension, setup

FLAGS = ["-O2", "-std=c11", "-Wall", "-Wextra", "-Wno-missing-field-initializers"]
# The FAP core's loops gain a few per cent at -O3 (make bench, taking turns with -O2; integer code only)
CORE_FLAGS = ["-O3", *FLAGS[1:]]
ext_modules = []
if os.environ.get("MPEG4FA_NO_EXTENSION") != "1":
    ext_modules.append(
        Extension(
            "mpeg4fa.codecs.fba._fbacore",
            ["mpeg4fa/codecs/fba/_fbacore.c"],
            optional=True,
            extra_compile_args=CORE_FLAGS,
        )
    )
    ext_modules.append(
        Extension("mpeg4fa.table._fapformat", ["mpeg4fa/table/_fapformat.c"], optional=True, extra_compile_args=FLAGS)
    )

setup(ext_modules=ext_modules)
