"""Generate the conformance vectors and suites (conformance/vectors, conformance/suites).

Each generator (``tools/vectors/``: ``vtts_vectors``, ``fap_vectors``, ``negative_vectors``) builds one
vector from a documented input (a script in conformance/scripts/, or a FAP table it writes to
conformance/tables/) and says in its docstring what it exercises; its features come
from the vocabulary conformance/features.csv (an unknown tag stops the run).  Every vector is decoded by
mpeg4fa's own strict decoder before it is written: all its paths must decode and agree bit for bit (VTTS
vectors), with a carried timeline also with the speech engine switched off; tags that can be checked on the
stream are (the FBA syntax elements a tag names occur, a lossless vector decodes to its table, the FAPs and
high-level fields a tag says move do move).  A negative vector (``@negative``) is a valid stream with the
bytes its docstring names changed; mpeg4fa's decoder must reject it with the error the vector expects.

Run ``python tools/gen_vectors.py`` to regenerate everything (the outputs are deterministic: the same
espeak-ng gives the same bytes).  Expected MD5s are taken here once; afterwards they change only through
``tools/update_results.py``.  The run also rewrites the vector table of conformance/README.md.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tools.vectors.build import TABLE_END, TABLE_START, main, vector_table
from tools.vectors.common import FAP, NEGATIVE, TABLES, VTTS, vocabulary

__all__ = ["FAP", "NEGATIVE", "TABLES", "TABLE_END", "TABLE_START", "VTTS", "main", "vector_table", "vocabulary"]

if __name__ == "__main__":
    sys.exit(main())
