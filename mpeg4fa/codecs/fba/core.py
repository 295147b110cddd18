"""Which FAP-stream core the codec runs: the compiled one (``_fbacore``, C) or the pure-Python one.

Both implement the same adaptive arithmetic coder (fba.md s7): :func:`decode_segment`,
:func:`encode_segment` and :func:`new_model` (the adaptive counts of one P-plane symbol).  The Python
one (:mod:`.arith`, :mod:`.models`) is the readable reference; the C one (``_fbacore.c``, built by
``pip install`` where a C compiler exists) gives the same symbols, bits, bit offsets and errors
(tests/fba/test_core.py checks them against each other).  The compiled core is used when it was built and
``MPEG4FA_PURE`` is not ``1``.  :data:`CORE_NAME` says which one is in use (``mpeg4fa --version``).

The codec calls the functions through this module's attributes (``core.decode_segment``), so
:func:`select` switches every caller at once; tests run both cores in one process that way.  The choice
must not change while a stream is being coded: models made by one core cannot be coded by the other.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from types import ModuleType
from typing import Any, Literal, Protocol

from ...bits import EndOfStream
from ...errors import UsageError
from .arith import StuffingError
from .arith import decode_segment as _pure_decode_segment
from .arith import encode_segment as _pure_encode_segment
from .constants import GROUP_BOUNDS
from .models import FenwickModel

__all__ = [
    "COMPILED",
    "CORE_NAME",
    "AdaptiveModel",
    "CoreKind",
    "compiled_available",
    "decode_segment",
    "encode_segment",
    "new_model",
    "select",
    "using",
]

CoreKind = Literal["compiled", "pure"]


class AdaptiveModel(Protocol):
    """What the codec needs of an adaptive model (:class:`~.models.FenwickModel` or ``_fbacore.Model``)."""

    @property
    def n(self) -> int: ...

    @property
    def total(self) -> int: ...

    def cumul_list(self) -> list[int]: ...


SegmentModel = AdaptiveModel | int


class DecodeSegment(Protocol):
    def __call__(
        self, data: bytes, nbits: int, pos: int, models: Sequence[SegmentModel], offsets: list[int] | None = None, /
    ) -> tuple[list[int], int]: ...


class EncodeSegment(Protocol):
    def __call__(
        self,
        models: Sequence[SegmentModel],
        symbols: Sequence[int],
        slack: list[int] | None = None,
        offsets: Sequence[int] | None = None,
        /,
    ) -> tuple[int, int]: ...


def _load() -> ModuleType | None:
    try:
        # Absolute: "from . import" would make this module depend on the package (tests/test_imports.py).
        import mpeg4fa.codecs.fba._fbacore as compiled  # type: ignore[import-not-found]  # setup.py builds it
    except ImportError:
        return None
    compiled._configure(EndOfStream, StuffingError, UsageError, GROUP_BOUNDS)
    module: ModuleType = compiled
    return module


COMPILED: ModuleType | None = _load()
"""The compiled core's module, or None where it was not built."""

CORE_NAME = ""
"""The core in use, as ``mpeg4fa --version`` reports it."""

decode_segment: DecodeSegment = _pure_decode_segment  # type: ignore[assignment]
encode_segment: EncodeSegment = _pure_encode_segment  # type: ignore[assignment]
new_model: Callable[[int], AdaptiveModel] = FenwickModel
decode_p_run: Callable[..., tuple[int, bytes, list[int], list[int], tuple[Any, ...] | None, int]] | None = None
"""A run of P planes in one call (fast_planes.FastPPlanes._compiled_p_run); None on the pure core."""
p_levels: Callable[..., Any] | None = None
"""The encoder's P-plane quantiser (encoder._PLevels); None on the pure core."""
apply_p_levels: Callable[..., Any] | None = None
"""A P plane's levels applied to the state (layout.apply_p_levels); None on the pure core."""
frames_from_rows: Callable[..., Any] | None = None
"""The per-plane states on the frame grid (planes.frames_from_planes); None on the pure core."""
plan_p_run: Callable[..., Any] | None = None
"""The encoder's closed loop over a run of P frames (encoder.plan); None on the pure core."""
encode_p_run: Callable[..., tuple[int, bytes, bytes, bytes]] | None = None
"""The payloads of a run of P planes, packed (encoder._p_run_payloads); None on the pure core."""
level_bounds: Callable[[list[list[int]], int], Any] | None = None
"""Each FAP's largest and smallest level over a run (encoder._level_bounds); None on the pure core."""
range_codes: Callable[..., Any] | None = None
"""An I plane's range codes from the levels they must hold (encoder._range_codes); None on the pure core."""
join_planes: Callable[..., Any] | None = None
"""The planes of a stream one after another (encoder._write_planes); None on the pure core."""
zero_tails: Callable[[bytes, Any, int], Any] | None = None
"""The segments that end in a run of zeros (encoder._legacy_safe's screen); None on the pure core."""
i_plane_head: Callable[[bytes, int, int, bool, int], tuple[Any, ...] | None] | None = None
"""An I plane's header and data up to its segments (stream_decoder._fast_i_plane); None on the pure core."""
encode_i_plane: Callable[..., tuple[Any, ...] | None] | None = None
"""An I plane written, and begin_intra's results (encoder._compiled_i_payload); None on the pure core."""
i_plane_body: Callable[..., tuple[Any, ...] | None] | None = None
"""The rest of an I plane: begin_intra, decode_ifap, the levels (stream_decoder._compiled_i_plane); None on
the pure core."""
_kind: CoreKind = "pure"

_COMPILED_ONLY = (
    "decode_p_run",
    "i_plane_head",
    "i_plane_body",
    "encode_i_plane",
    "p_levels",
    "apply_p_levels",
    "frames_from_rows",
    "plan_p_run",
    "encode_p_run",
    "level_bounds",
    "range_codes",
    "join_planes",
    "zero_tails",
)
"""The whole-run functions above: the compiled core's of the same name, or None (their callers' Python path)."""


def compiled_available() -> bool:
    return COMPILED is not None


def select(kind: CoreKind) -> None:
    """Use the compiled (``"compiled"``) or the pure-Python (``"pure"``) core from now on.

    Raises:
        UsageError: the compiled core was asked for but is not built.
    """
    global decode_segment, encode_segment, new_model, CORE_NAME, _kind
    if kind == "compiled":
        if COMPILED is None:
            raise UsageError("the compiled FAP core is not built (no C compiler when mpeg4fa was installed?)")
        decode_segment = COMPILED.decode_segment
        encode_segment = COMPILED.encode_segment
        new_model = COMPILED.Model
        for name in _COMPILED_ONLY:
            globals()[name] = getattr(COMPILED, name)
        CORE_NAME = "compiled (C)"
    else:
        decode_segment = _pure_decode_segment  # type: ignore[assignment]
        encode_segment = _pure_encode_segment  # type: ignore[assignment]
        new_model = FenwickModel
        for name in _COMPILED_ONLY:
            globals()[name] = None
        if COMPILED is None:
            CORE_NAME = "pure Python (compiled core not built)"
        elif os.environ.get("MPEG4FA_PURE") == "1":
            CORE_NAME = "pure Python (MPEG4FA_PURE=1)"
        else:
            CORE_NAME = "pure Python (selected)"
    _kind = kind


def current() -> CoreKind:
    return _kind


@contextmanager
def using(kind: CoreKind) -> Iterator[None]:
    """Run a block on one core, then go back to the one before (tests and benchmarks)."""
    before = _kind
    select(kind)
    try:
        yield
    finally:
        select(before)


select("compiled" if COMPILED is not None and os.environ.get("MPEG4FA_PURE") != "1" else "pure")
