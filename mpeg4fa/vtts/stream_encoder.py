"""Building blocks of the streaming encoder (issue 19): the FAP stream coded chunk by chunk, and the FlexMux
stream set up before any unit exists.

**The FAP stream in chunks** (:class:`ChunkEncoder`).  The batch encoder's closed loop (``fba.encoder.plan``)
runs over the whole table, and an I plane's range codes depend on the levels of every P plane it governs
(``_range_codes``), so an I plane cannot be written before the last frame of its run of planes is known;
the last plane's number_of_frames_to_skip also waits for the frames after it.  The design here: every
chunk (a sentence's frames, say) is coded as a closed group of planes of its own, starting with an I plane
(fba.md s5: models reset, all four range lists sent, tight ranges from the chunk's own levels), exactly as
``encode_stream`` codes a table of those frames.  So each chunk's access units are out as soon as the chunk
is pushed, the closed loop is the one ``reconstruct`` runs with the joined stream's plane pattern, every
chunk is a random access point, and the bytes are deterministic.  The cost is one I plane per chunk where
the batch encoder codes a P plane (and its ranges): measured in spec_notes ("Streaming encoder building
blocks").  The other choice, one run of P planes across chunks under ranges wide enough for any level,
would cost every P symbol the widest alphabet and still needs an I plane on every mask change.

:func:`encoder.write_flexmux_stream` describes each stream from its finished units
(:meth:`FlexMuxStream.for_units`); a streaming encoder writes the stream header first, so it describes
them from their clocks alone (:meth:`FlexMuxStream.for_clock`) and hands the units to a
:class:`~mpeg4fa.systems.flexmux.StreamingFlexMux`, which writes each one as soon as the decoding order
(:func:`~mpeg4fa.systems.interleave`) allows.  The FlexMux indices are the batch encoder's: TTSI 1, then
the FAP stream (if carried), then the timeline (if carried).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import BinaryIO

from ..bits import BitWriter
from ..codecs.fba import EncoderOptions, encode_stream
from ..codecs.fba.legacy import LegacyStop
from ..codecs.fba.params import StreamParams
from ..codecs.fba.syntax import StreamHeader, SyntaxWriter, visual_object, visual_object_sequence_start
from ..codecs.timeline import TimelineDecoder
from ..codecs.timeline.stream import encode_timeline_sentence, sentence_events
from ..codecs.timeline.syntax import write_timeline_config
from ..codecs.ttsi.encoder import encode_ttsi_sentence, ttsi_config
from ..codecs.ttsi.syntax import write_audio_specific_config
from ..converter.streaming import BookmarkClock, StreamingConverter
from ..errors import InputError, UsageError
from ..script import Script, Sentence
from ..script.incremental import read_sentences_binary
from ..speech.stream import SpeechStream
from ..systems import AccessUnit, FlexMuxStream
from ..systems.flexmux import FlexMuxWriter, StreamingFlexMux
from ..table.fap_table import FapTable
from ..timing.timeline import PhonemeTiming, WordTiming
from .encoder import FBA_PLANE_START, MS, VttsOptions, _carriage, split_encoded
from .params import USER_DATA_KEY, VttsParams

__all__ = [
    "ChunkEncoder",
    "FbaUnit",
    "StreamedEncoding",
    "StreamingEncoder",
    "encode_streaming",
    "open_streaming_flexmux",
    "streaming_descriptions",
]

FbaUnit = tuple[bytes, int, int, bool]
"""A carried FAP-stream access unit as :func:`~.encoder.split_encoded` gives it: (payload, frame, frames,
is_intra)."""


class ChunkEncoder:
    """The FAP stream of a table given in chunks, each chunk's access units as soon as it is pushed.

    Each chunk is coded as ``encode_stream`` codes a table of its frames (see the module docstring), with
    the carriage options (VOS + VO headers, a start code before every plane); its units are those of
    :func:`~.encoder.split_encoded` with frames counted from the start of the whole stream, the first
    chunk's first unit starting at the fba_object start code and every other chunk's at its plane start
    code.  ``join_fba(config, payloads)`` is then one valid FAP stream whose decoding equals
    ``reconstruct(whole_table, params)``.

    Attributes:
        config: the decoder specific info (VOS + VO headers), known from the options alone.
        legacy_stops: the segment ends, in bits of the joined stream, where a reference-derived decoder
            still stops (each chunk's ``EncodeResult.legacy_stops``; no legal choice avoided them).

    Raises (constructor):
        UsageError: ``time_codes`` (a chunk's time codes would count from the chunk, not the stream).
    """

    def __init__(self, options: EncoderOptions | None, fps: Fraction) -> None:
        self.options = _carriage(options or EncoderOptions())
        if self.options.time_codes:
            raise UsageError("time codes are not available with the chunked FAP-stream encoder")
        self.fps = fps
        header = StreamHeader(
            style=self.options.header, profile_and_level_indication=self.options.profile_and_level_indication
        )
        out = BitWriter()
        io = SyntaxWriter(out)
        visual_object_sequence_start(io, header)
        visual_object(io, header)
        self.config = out.getvalue()
        self.frames = 0  # pushed so far
        self.legacy_stops: list[LegacyStop] = []
        self._bytes = len(self.config)  # of the joined stream so far (its end code left out)
        self._planes: list[tuple[int, bool, int]] = []  # frame, is_intra, fap_quant
        self._partial = False
        self._closed = False

    def push(self, chunk: FapTable) -> list[FbaUnit]:
        """The access units of the next ``chunk`` of frames (none for an empty chunk).

        Raises:
            InputError: a value no coded range can hold (the frame counted in the chunk, which the
                message's source names).
            UsageError: another frame rate, or after :meth:`finish`.
        """
        if self._closed:
            raise UsageError("push() after finish()")
        if chunk.fps != self.fps:
            raise UsageError(f"a chunk at {chunk.fps} fps in a stream at {self.fps} fps")
        if chunk.num_frames == 0:
            return []
        result = encode_stream(chunk, self.options, source=f"<FAP chunk from frame {self.frames}>")
        config, parts = split_encoded(result)
        assert config == self.config  # the headers depend on the options alone
        payload, frame0, frames0, intra0 = parts[0]
        cut = payload.find(FBA_PLANE_START) if self.frames else 0  # later chunks: no second fba_object
        units = [(payload[cut:], frame0, frames0, intra0), *parts[1:]]
        data_at = len(config) + cut  # where the first unit starts in the chunk's own stream
        shift = 8 * (self._bytes - data_at)
        self.legacy_stops += [
            replace(s, start=s.start + shift, end=s.end + shift, bit=s.bit + shift) for s in result.legacy_stops
        ]
        params = result.params
        self._planes += [
            (f + self.frames, i, q) for f, i, q in zip(params.plane_frames, params.intra, params.fap_quant)
        ]
        self._partial |= params.partial_mask_type != 1
        out = [(payload, frame + self.frames, frames, intra) for payload, frame, frames, intra in units]
        self._bytes += sum(len(u[0]) for u in out)
        self.frames += chunk.num_frames
        return out

    def finish(self) -> list[FbaUnit]:
        """The end of the table: no units are left (every chunk's went out with it)."""
        self._closed = True
        return []

    @property
    def params(self) -> StreamParams:
        """The joined stream's plane pattern so far (what decoding it gives as ``params``)."""
        return StreamParams(
            fps=self.fps,
            num_frames=self.frames,
            plane_frames=tuple(f for f, _, _ in self._planes),
            intra=tuple(i for _, i, _ in self._planes),
            fap_quant=tuple(q for _, _, q in self._planes),
            header=self.options.header,
            plane_start_codes=(True,) * len(self._planes),
            time_codes=False,
            profile_and_level_indication=self.options.profile_and_level_indication,
            partial_mask_type=self.options.partial_mask_type if self._partial else 1,
        )


def streaming_descriptions(
    fps: Fraction, ttsi_config: bytes, fba_config: bytes | None = None, *, timeline: bool = True
) -> list[FlexMuxStream]:
    """The stream descriptions of a VTTS FlexMux stream from the frame rate and the decoder configurations.

    TTSI and the timeline run on the 1 ms clock with no usual duration (a unit lasts its sentence); the
    FAP stream on the 1/fps clock with a usual duration of one frame (a plane without skipped frames).
    ``fba_config`` None: no FAP stream (the paper's TTSI-only transmission).
    """
    streams = [FlexMuxStream.for_clock("ttsi", 1, ttsi_config, MS)]
    if fba_config is not None:
        tick = Fraction(fps.denominator, fps.numerator)
        streams.append(FlexMuxStream.for_clock("fba", len(streams) + 1, fba_config, tick, usual_duration=1))
    if timeline:
        streams.append(FlexMuxStream.for_clock("timeline", len(streams) + 1, write_timeline_config(), MS))
    return streams


def open_streaming_flexmux(
    out: BinaryIO,
    params: VttsParams,
    ttsi_config: bytes,
    fba_config: bytes | None = None,
    *,
    timeline: bool = True,
    flush: bool = True,
) -> StreamingFlexMux:
    """A :class:`StreamingFlexMux` on ``out`` with the header written: the streams of
    :func:`streaming_descriptions` at ``params``' frame rate, and ``params`` as the ``m4fa`` user data.

    Raises:
        UsageError: as :class:`~mpeg4fa.systems.flexmux.FlexMuxWriter`.
    """
    streams = streaming_descriptions(params.converter.fps, ttsi_config, fba_config, timeline=timeline)
    return StreamingFlexMux(FlexMuxWriter(out, streams, flush=flush, user_data=[(USER_DATA_KEY, params.to_bytes())]))


@dataclass
class StreamedEncoding:
    """What a streaming encode wrote: sentences, speech and frames, and each stream's bytes as ``encode``
    reports them (TTSI: its access units; the timeline and FAP streams: with their configurations)."""

    sentences: int = 0
    duration_ms: int = 0
    frames: int = 0
    ttsi_bytes: int = 0
    timeline_bytes: int = 0
    fba_bytes: int = 0
    legacy_stops: list[LegacyStop] = field(default_factory=list)


class StreamingEncoder:
    """The VTTS encoder for a script that arrives sentence by sentence (``encode -`` on a pipe).

    Each complete sentence (:mod:`mpeg4fa.script.incremental`) is spoken (:class:`~mpeg4fa.speech.stream.
    SpeechStream`), its TTSI access units and timeline unit are made at once, the streaming converter gives
    the frames that are final, and the FAP stream codes them as one chunk (:class:`ChunkEncoder`); the
    units go out through a :class:`~mpeg4fa.systems.flexmux.StreamingFlexMux` as soon as the decoding order
    allows.  The stream header goes out with the first sentence, so a script that fails before it leaves
    nothing.  The bytes differ from the batch encoder's only in the FAP stream's plane pattern (an I plane
    for each chunk); every decoding path gives what it gives for any FAP stream: the VTTS path equals the
    FAP path (tests).

    Raises (``add``, ``finish``):
        InputError: speech over the duration cap, values the FAP stream cannot code.
        UsageError: a timeline the timeline stream cannot carry exactly, or options it cannot stream
            (time codes).
        SpeechError: the TTS failed.
    """

    def __init__(
        self, out: BinaryIO, options: VttsOptions, *, fap_stream: bool = True, source: str = "<stdin>"
    ) -> None:
        if options.converter.presence == "script":
            raise UsageError(
                "--presence script puts every FAP of the script in the mask from frame 0, which a script encoded "
                "as it arrives cannot know: use first-use (the default), or give the script as a file"
            )
        self.out, self.options, self.source = out, options, source
        self.fps = options.converter.fps
        self.chunks = ChunkEncoder(options.fba, self.fps) if fap_stream else None
        self.speaker = SpeechStream(voice=options.voice, rate=options.rate, pitch=options.pitch)
        self.converter = StreamingConverter(Script("", ()), options.converter)
        self.bookmarks = BookmarkClock(source)
        self.ttsi = ttsi_config(options.ttsi, self.speaker.voice)
        self.ttsi_bytes = write_audio_specific_config(self.ttsi)
        self.checker = TimelineDecoder(write_timeline_config(), "<encoder>", keep=False) if options.timeline else None
        self.mux: StreamingFlexMux | None = None
        self.summary = StreamedEncoding()
        self._tick = Fraction(self.fps.denominator, self.fps.numerator)
        self._last_phoneme_ms = 0

    def _open(self) -> StreamingFlexMux:
        if self.mux is None:
            params = VttsParams(self.options.converter, self.speaker.engine)
            fba_config = self.chunks.config if self.chunks is not None else None
            self.mux = open_streaming_flexmux(
                self.out, params, self.ttsi_bytes, fba_config, timeline=self.options.timeline
            )
        return self.mux

    def add(self, sentence: Sentence) -> None:
        """Speak, convert and code ``sentence`` (the next of the script), and write what can go out."""
        mux = self._open()
        spoken = self.speaker.speak(sentence, self.source)
        start, end = spoken.timing.start_ms, spoken.timing.end_ms
        for au in encode_ttsi_sentence(self.ttsi, sentence, (start, end), spoken.phonemes, self.options.ttsi):
            mux.push(AccessUnit("ttsi", au.start_ms, au.start_ms, au.duration_ms, MS, True, au.payload))
            self.summary.ttsi_bytes += len(au.payload)
        marks = {b.index: b.time_ms for b in spoken.bookmarks}
        if self.checker is not None:
            unit = encode_timeline_sentence(sentence, spoken.timing, spoken.phonemes, spoken.words, marks, end)
            self._check(unit.payload, sentence, spoken.phonemes, spoken.words, marks)
            mux.push(AccessUnit("timeline", unit.start_ms, unit.start_ms, unit.duration_ms, MS, True, unit.payload))
            self.summary.timeline_bytes += len(unit.payload)
        self.converter.add_bookmarks(sentence.bookmarks)
        words = {w.index: t for w, t in zip(sentence.words, spoken.words)}
        times = self.bookmarks.resolve(sentence, marks, words)
        self._frames(self.converter.push_events(spoken.phonemes, times))
        done = Fraction(end, 1000)  # no TTSI or timeline unit of a later sentence starts before this one ends
        mux.advance("ttsi", done)
        mux.advance("timeline", done)
        self.summary.sentences += 1
        self.summary.duration_ms = end

    def _check(
        self,
        payload: bytes,
        sentence: Sentence,
        phonemes: tuple[PhonemeTiming, ...],
        words: tuple[WordTiming, ...],
        marks: dict[int, int | None],
    ) -> None:
        """The unit decodes to the events it was made from (the batch encoder's exactness check, per unit)."""
        assert self.checker is not None
        back = sentence_events(self.checker.push(payload), sentence, True, self._last_phoneme_ms, "<encoder>")
        sent = tuple(replace(p, mnemonic=None) for p in phonemes)
        if back.phonemes != sent or back.words != words or {b.index: b.time_ms for b in back.bookmarks} != marks:
            raise UsageError(
                f"sentence {sentence.index}: its timeline cannot be carried exactly: encode without the "
                "timeline stream (--no-timeline)"
            )
        if back.phonemes:
            self._last_phoneme_ms = back.phonemes[-1].start_ms

    def _frames(self, table: FapTable) -> None:
        if not len(table):
            return
        first = self.summary.frames
        self.summary.frames += len(table)
        if self.chunks is None or self.mux is None:
            return
        for payload, frame, frames, intra in self.chunks.push(table):
            self.mux.push(AccessUnit("fba", frame, frame, frames, self._tick, intra, payload))
            self.summary.fba_bytes += len(payload)
        self.mux.advance("fba", (first + len(table)) * self._tick)

    def finish(self) -> StreamedEncoding:
        """The script ended: the last frames, and the stream's end.

        Raises:
            InputError: the script had nothing to speak (nothing was written).
        """
        try:
            if self.mux is None:
                raise InputError(
                    "the script has no words to speak (and no <PAUSE>): nothing to animate", source=self.source
                )
            duration = self.speaker.duration_ms
            self._frames(self.converter.push_events((), self.bookmarks.finish(duration)))
            self._frames(self.converter.finish(duration))
            if self.chunks is not None:
                self.summary.legacy_stops = list(self.chunks.legacy_stops)
                self.summary.fba_bytes += len(self.chunks.config)
            if self.checker is not None:
                self.summary.timeline_bytes += len(write_timeline_config())
            self.summary.duration_ms = duration
            self.mux.close()
            return self.summary
        finally:
            self.speaker.close()

    def close(self) -> None:
        """Stop without finishing (an error): the stream is left cut, which a reader reports."""
        self.speaker.close()


def encode_streaming(
    source: BinaryIO,
    out: BinaryIO,
    options: VttsOptions | None = None,
    *,
    fap_stream: bool = True,
    name: str = "<stdin>",
) -> StreamedEncoding:
    """Encode the script read from ``source`` to a FlexMux stream on ``out``, sentence by sentence as the
    script arrives (:class:`StreamingEncoder`).

    Raises:
        ScriptError: the script has errors (the sentences before them have gone out).
        InputError, UsageError, SpeechError: as :class:`StreamingEncoder`.
    """
    encoder = StreamingEncoder(out, options or VttsOptions(), fap_stream=fap_stream, source=name)
    try:
        for sentence in read_sentences_binary(source, name):
            encoder.add(sentence)
    except BaseException:
        encoder.close()
        raise
    return encoder.finish()
