"""Every FBA stream the encoder writes during the suite, checked for reference-derived decoders (issue 18).

:func:`install` wraps ``mpeg4fa.codecs.fba.encoder._encode_stream``, which every way of encoding goes
through (``encode``, ``encode_stream``, the VTTS encoder, the CLI in-process and in forked children), so
that each stream it returns is decoded by the project's decoder and checked with the legacy model
(:func:`mpeg4fa.codecs.fba.legacy.check_stream`): independently of the encoder's own bookkeeping.  A stop
that the encoder did not declare unavoidable (``EncodeResult.legacy_stops``) fails the test that encoded
the stream, with :class:`LegacyDecoderStop`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mpeg4fa.codecs.fba import encoder as fba_encoder
from mpeg4fa.codecs.fba.encoder import EncodeResult
from mpeg4fa.codecs.fba.legacy import check_stream
from mpeg4fa.errors import InputError

__all__ = ["LegacyDecoderStop", "checked", "install"]

checked = [0]  # streams checked in this process (tests/fba/test_legacy.py checks the hook runs)


class LegacyDecoderStop(AssertionError):
    """The encoder wrote a segment end where a reference-derived decoder stops, and a legal choice existed."""


def _checking(encode: Callable[..., EncodeResult]) -> Callable[..., EncodeResult]:
    def encode_and_check(*args: Any, **kwargs: Any) -> EncodeResult:
        result = encode(*args, **kwargs)
        try:
            stops = check_stream(result.data, "<encoded in the test>")
        except InputError:
            return result  # not decodable: the round-trip tests say so; here there is nothing to check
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
