"""Interoperability: timings from other speech engines, viseme-set mappings, FAP files that players read.

- :mod:`.importers`: Polly speech marks, Azure viseme/bookmark events, MBROLA .pho, MaryTTS and Festival
  segment times, Rhubarb cues -> :class:`~mpeg4fa.timing.Timeline` (``mpeg4fa import``);
- :mod:`.visemesets`, :mod:`.arkit`: per-frame weights in the Oculus, SAPI/Azure, Polly, Rhubarb and
  ARKit-style sets (``viseme_weights``, ``weights_csv_bytes``);
- :mod:`.expand`: FAP 1 / FAP 2 written out as low-level FAPs (``expand_visemes``, ``expand_expressions``);
- :mod:`.fapdialects`: .fap text as Xface and Greta read it (``write_fap_dialect``);
- :mod:`.ssml`: the SSML with ``b<N>`` marks to send to Polly or Azure for a script.

Every table is a CSV file in ``interop/data`` whose first line cites its source (spec_notes.md,
"Interoperability").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from .arkit import ARKIT_SHAPES, arkit_numerators
    from .expand import EXPRESSION_FAPS, VISEME_FAPS, expand_expressions, expand_visemes
    from .fapdialects import FAP_DIALECTS, dialect_losses, write_fap_dialect
    from .importers import (
        DEFAULT_TAIL_MS,
        IMPORT_FORMATS,
        IMPORTERS,
        ImportOptions,
        ImportResult,
        import_timing,
        read_timing,
    )
    from .phonesets import PHONE_SETS, to_ipa
    from .ssml import SSML_ENGINES, script_ssml
    from .visemesets import VISEME_SETS, WEIGHT_SETS, VisemeSet, viseme_weights, weight_numerators, weights_csv_bytes

__all__ = [
    "ARKIT_SHAPES",
    "DEFAULT_TAIL_MS",
    "EXPRESSION_FAPS",
    "FAP_DIALECTS",
    "IMPORTERS",
    "IMPORT_FORMATS",
    "PHONE_SETS",
    "SSML_ENGINES",
    "VISEME_FAPS",
    "VISEME_SETS",
    "WEIGHT_SETS",
    "ImportOptions",
    "ImportResult",
    "VisemeSet",
    "arkit_numerators",
    "dialect_losses",
    "expand_expressions",
    "expand_visemes",
    "import_timing",
    "read_timing",
    "script_ssml",
    "to_ipa",
    "viseme_weights",
    "weight_numerators",
    "weights_csv_bytes",
    "write_fap_dialect",
]

# name -> the module it is re-exported from, imported on first use
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "ARKIT_SHAPES": ".arkit",
        "arkit_numerators": ".arkit",
        "EXPRESSION_FAPS": ".expand",
        "VISEME_FAPS": ".expand",
        "expand_expressions": ".expand",
        "expand_visemes": ".expand",
        "FAP_DIALECTS": ".fapdialects",
        "dialect_losses": ".fapdialects",
        "write_fap_dialect": ".fapdialects",
        "DEFAULT_TAIL_MS": ".importers",
        "IMPORT_FORMATS": ".importers",
        "IMPORTERS": ".importers",
        "ImportOptions": ".importers",
        "ImportResult": ".importers",
        "import_timing": ".importers",
        "read_timing": ".importers",
        "PHONE_SETS": ".phonesets",
        "to_ipa": ".phonesets",
        "SSML_ENGINES": ".ssml",
        "script_ssml": ".ssml",
        "VISEME_SETS": ".visemesets",
        "WEIGHT_SETS": ".visemesets",
        "VisemeSet": ".visemesets",
        "viseme_weights": ".visemesets",
        "weight_numerators": ".visemesets",
        "weights_csv_bytes": ".visemesets",
    },
)
