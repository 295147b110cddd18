"""``make bench`` (``python -m tools.bench``): the benchmark of mpeg4fa, see ``__main__``."""
