"""The conformance vector generators behind ``tools/gen_vectors.py``: what they share (``common``), the VTTS,
FAP-only and negative vectors (one module each), and the build that checks and writes them (``build``)."""
