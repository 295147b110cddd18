"""The package's version, its one source: pyproject.toml reads it (``tool.setuptools.dynamic``), and so
do ``mpeg4fa.__version__`` and ``mpeg4fa --version``.  CHANGELOG.md says what each version holds."""

__version__ = "0.1.0"
