"""Every FBA stream the encoder writes during the suite, checked for reference-derived decoders (issue 18).

:func:`install` wraps ``mpeg4fa.codecs.fba.encoder._encode_stream``, which every way of encoding goes
through (``encode``, ``encode_stream``, the VTTS encoder, the CLI in-process and in forked children), so
that each stream it returns is checked with the legacy model (:func:`mpeg4fa.codecs.fba.legacy.legacy_stops`)
at the segments the encoder says it wrote (``EncodeResult.segments``; that they are where the decoder finds
them is tested on random tables in test_legacy.py, and the conformance vectors are checked by decoding).
Finding the segments by decoding every stream cost about a fifth of the suite's CPU time.  A stop that the
encoder did not declare unavoidable (``EncodeResult.legacy_stops``) fails the test that encoded the stream,
with :class:`LegacyDecoderStop`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mpeg4fa.codecs.fba import encoder as fba_encoder
from mpeg4fa.codecs.fba.encoder import EncodeResult
from mpeg4fa.codecs.fba.legacy import legacy_stops

__all__ = ["LegacyDecoderStop", "checked", "install"]

checked = [0]  # streams checked in this process (tests/fba/test_legacy.py checks the hook runs)


class LegacyDecoderStop(AssertionError):
    """The encoder wrote a segment end where a reference-derived decoder stops, and a legal choice existed."""


def _checking(encode: Callable[..., EncodeResult]) -> Callable[..., EncodeResult]:
    def encode_and_check(*args: Any, **kwargs: Any) -> EncodeResult:
        result = encode(*args, **kwargs)
        stops = legacy_stops(result.data, result.segments)
        checked[0] += 1
        if stops != list(result.legacy_stops):
            shown = "; ".join(str(s) for s in stops[:3])
            raise LegacyDecoderStop(
                f"{len(stops)} segment end(s) where a reference-derived decoder stops, "
                f"{len(result.legacy_stops)} declared unavoidable by the encoder: {shown}"
            )
        return result

    encode_and_check.__wrapped__ = encode  # type: ignore[attr-defined]
    return encode_and_check


def install() -> Callable[[], None]:
    """Wrap the encoder; returns the function that unwraps it."""
    original = fba_encoder._encode_stream
    fba_encoder._encode_stream = _checking(original)

    def uninstall() -> None:
        fba_encoder._encode_stream = original

    return uninstall
