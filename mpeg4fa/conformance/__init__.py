"""The conformance suite: canonical decoded bytes, table comparison, fluster-shaped suites and their runner."""

from .compare import Comparison, Mismatch, canonical_bytes, canonical_md5, compare_tables, md5_of
from .suite import Result, Suite, Vector, VectorOutcome, decode_paths, load_suite, run_suite, run_vector, save_suite

__all__ = [
    "Comparison",
    "Mismatch",
    "Result",
    "Suite",
    "Vector",
    "VectorOutcome",
    "canonical_bytes",
    "canonical_md5",
    "compare_tables",
    "decode_paths",
    "load_suite",
    "md5_of",
    "run_suite",
    "run_vector",
    "save_suite",
]
