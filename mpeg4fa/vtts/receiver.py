"""The paper's receiver: a FlexMux stream decoded along the VTTS path as it arrives, sentence by sentence.

Text with bookmarks arrives in TTSI access units; each sentence is timed (the carried timeline stream, or
the decoder's own TTS speaking that sentence), converted by the streaming converter (the paper's option 2,
no look-ahead into later bookmarks) and, when the container carries a FAP stream, coded like it (the FAP
stream's plane pattern, unit by unit, through :class:`~mpeg4fa.codecs.fba.encoder.PatternPlanner`).  The
frames and the audio come out as :class:`Frames` and :class:`Audio` events, and their concatenation equals
:func:`~mpeg4fa.vtts.decoder.vtts_path` of the whole stream bit for bit (tests).

When a sentence is complete (TTSI has no end-of-sentence signal; a long sentence is split over access
units with one TTS_Sentence_ID): with a timeline stream (whichever the timing), when its units' durations
reach the timeline unit's Sentence_Duration (the encoder's carriage, spec_notes "Receiver"), which is at its
first unit's arrival for a sentence of one unit; otherwise when a unit of the next sentence, or any unit
later than the sentence's last, arrives, or the input ends: a sentence later.

A frame goes out once nothing still to come can change it: the converter holds the frames a phoneme still
open can reach (one phoneme and the coarticulation window, about 110 ms at the defaults), so the end of
each sentence comes out with the next sentence's first events.  What cannot be followed exactly as it
arrives (mpeg4fa 0.1's TTSI prosody timing, the 0.1.0 ``script`` presence rule with bookmarks) is decoded
when the input ends, with a note saying so.
"""

from __future__ import annotations

from array import array
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import BinaryIO

import numpy as np

from ..codecs.fba.decoder import IncrementalDecoder
from ..codecs.fba.encoder import PatternPlanner, signatures
from ..codecs.fba.planes import Unsent, next_row
from ..codecs.timeline import TimelineDecoder
from ..codecs.timeline.stream import sentence_events
from ..codecs.timeline.syntax import TimelineSentence, read_timeline_sentence
from ..codecs.ttsi import TtsiDecoder, speech_rate_wpm, voice_of_language
from ..codecs.ttsi.syntax import TtsSequence
from ..converter.streaming import BookmarkClock, StreamingConverter
from ..errors import InputError, ScriptError, UsageError
from ..face.tables import NUM_FAPS
from ..script import Script, ScriptBuilder, Sentence
from ..speech.stream import SpeechStream
from ..speech.wav import Segment
from ..systems import AccessUnit, FlexMuxHeader, iter_flexmux
from ..table.fap_table import NUM_FIELDS, FapTable
from ..timing.timeline import PhonemeTiming, WordTiming
from .decoder import TIMING_MODES, demux_flexmux, fap_path, no_speech_message, vtts_path
from .naming import named
from .params import FLEXMUX_LOCATION, USER_DATA_KEY, VttsParams

__all__ = ["Audio", "Frames", "ReceiverEvent", "VttsReceiver", "receive"]


@dataclass(frozen=True)
class Frames:
    """Frames ``first .. first + len(table) - 1`` of the VTTS table, final."""

    first: int
    table: FapTable


@dataclass(frozen=True)
class Audio:
    """The decoder's speech from sample ``first`` on: 16-bit mono PCM, or a pause's count of silent samples."""

    first: int
    pcm: Segment
    sample_rate: int

    @property
    def samples(self) -> int:
        return self.pcm if isinstance(self.pcm, int) else len(self.pcm) // 2

    def data(self) -> bytes:
        return self.pcm if isinstance(self.pcm, bytes) else bytes(2 * self.pcm)


ReceiverEvent = Frames | Audio


class _CodingLoop:
    """The VTTS table coded like the FAP stream, plane by plane as the stream's planes and the converter's
    frames arrive: what :func:`~mpeg4fa.codecs.fba.reconstruct` gives for the whole table."""

    def __init__(self, fps: Fraction, unsent: Unsent, lr_copy: bool, clamp_fap12: bool) -> None:
        self.fps = fps
        self.unsent, self.lr_copy, self.clamp_fap12 = unsent, lr_copy, clamp_fap12
        self.states: array[int] = array("q")
        self.planner = PatternPlanner(self.states)
        self.planes: list[tuple[int, bool, int, int]] = []  # (frame, intra, fap_quant, frames), not coded yet
        self.raw_first = 0  # the converter's frames held: raw_first .. raw_first + len(raw) - 1
        self.raw_mask = np.zeros((0, NUM_FAPS), bool)
        self.raw_values = np.zeros((0, NUM_FIELDS), np.int64)
        self.raw_last: tuple[np.ndarray, np.ndarray] | None = None  # the converter's last frame
        self.next_frame = 0  # frames before it are out
        self.stream_frames = 0  # frames the FAP stream's planes cover so far
        self.last: tuple[tuple[bool, ...], list[int]] | None = None  # the previous output frame

    def add_plane(self, frame: int, intra: bool, fap_quant: int, frames: int) -> None:
        self.planes.append((frame, intra, fap_quant, frames))
        self.stream_frames = frame + frames

    def add_raw(self, chunk: FapTable) -> None:
        if len(chunk):
            self.raw_mask = np.concatenate([self.raw_mask, chunk.mask])
            self.raw_values = np.concatenate([self.raw_values, chunk.values.astype(np.int64)])
            self.raw_last = (chunk.mask[-1:], chunk.values[-1:].astype(np.int64))

    def ready(self, raw_done: bool = False) -> FapTable | None:
        """The frames that can be coded now; with ``raw_done`` the converter has given its last frame, and
        planes past it code that frame (the batch path's fit to the FAP stream's grid)."""
        if not self.planes:
            return None
        masks: list[tuple[bool, ...]] = []
        rows: list[list[int]] = []
        counts: list[int] = []
        raw_end = self.raw_first + len(self.raw_mask)
        used = 0
        for frame, intra, fq, frames in self.planes:
            if frame < raw_end:
                j = frame - self.raw_first
                mask, values = self.raw_mask[j : j + 1], self.raw_values[j : j + 1]
            elif raw_done and self.raw_last is not None:
                mask, values = self.raw_last
            else:
                break
            self.planner.plane(values[0].tolist(), mask[0], signatures(mask)[0], frame, intra, fq)
            state = self.states[-NUM_FIELDS:].tolist()
            del self.states[:]
            assert self.planner.layout is not None
            self.last = next_row(
                self.last, self.planner.layout.mask, state, self.unsent, self.lr_copy, self.clamp_fap12
            )
            masks.append(self.last[0])
            rows.append(self.last[1])
            counts.append(frames)
            used += 1
        del self.planes[:used]
        if counts:
            self.next_frame += sum(counts)
            drop = min(max(self.next_frame - self.raw_first, 0), len(self.raw_mask))
            self.raw_mask, self.raw_values = self.raw_mask[drop:], self.raw_values[drop:]
            self.raw_first += drop
            index = np.repeat(np.arange(len(counts)), counts)
            return FapTable(
                self.fps,
                np.array(masks, bool)[index],
                np.array(rows, np.int64)[index],
                unclamped_fap12=not self.clamp_fap12,
            )
        return None


class VttsReceiver:
    """Decode a FlexMux stream along the VTTS path as its access units arrive (module docstring).

    Feed it the stream's header, then each access unit (:meth:`push`), then :meth:`finish`; each call
    returns the events it completes.  The options are :func:`~mpeg4fa.vtts.decoder.vtts_path`'s.

    Raises (constructor):
        InputError: no TTSI stream; ``timing="carried"`` without a timeline; bad m4fa parameters.
        UsageError: an unknown ``timing``.
    """

    def __init__(
        self,
        header: FlexMuxHeader,
        source: str = "<stdin>",
        *,
        voice: str | None = None,
        speech: bool = True,
        audio: bool = False,
        unsent: Unsent = "hold",
        lr_copy: bool = False,
        timing: str = "auto",
        clamp_fap12: bool = True,
    ) -> None:
        if timing not in TIMING_MODES:
            raise UsageError(f"timing must be one of {', '.join(TIMING_MODES)}, not {timing!r}")
        self.source = source
        self.header = header
        self._voice, self._speech, self._audio = voice, speech, audio
        self._unsent, self._lr_copy, self._clamp = unsent, lr_copy, clamp_fap12
        self._timing = timing
        streams = {s.kind: s for s in header.streams}
        if "ttsi" not in streams:
            raise InputError("the container has no TTSI stream: only the FAP path can be decoded", source=source)
        raw_params = next((v for k, v in header.user_data if k == USER_DATA_KEY), None)
        self.params = (
            VttsParams.from_bytes(raw_params, source, FLEXMUX_LOCATION) if raw_params is not None else VttsParams()
        )
        self.notes: list[str] = []
        if raw_params is None:
            self.notes.append("no m4fa parameters in the container: default converter options")
        self._ttsi = TtsiDecoder(streams["ttsi"].decoder_specific_info, f"{source} (TTSI)")
        self.notes += self._ttsi.notes
        self._fba = (
            IncrementalDecoder(
                streams["fba"].decoder_specific_info,
                unsent=unsent,
                lr_copy=lr_copy,
                source=f"{source} (FAP stream)",
                clamp_fap12=clamp_fap12,
            )
            if "fba" in streams
            else None
        )
        self._fba_index = 0
        self._timeline = (
            TimelineDecoder(streams["timeline"].decoder_specific_info, f"{source} (timeline stream)", keep=False)
            if "timeline" in streams and timing != "tts"
            else None
        )
        self._units: list[AccessUnit] = []  # every unit, for a stream decoded at its end
        self.buffered: str | None = None  # why the stream is decoded at its end, or None
        if self._ttsi.sequence.prosody_enable and self._timeline is None and timing != "tts":
            self.buffered = "its timing is mpeg4fa 0.1's TTSI prosody"
        elif self.params.converter.presence == "script":
            self.buffered = "its m4fa parameters use the 0.1.0 presence rule (every FAP from frame 0)"
        if self._timeline is None and timing == "carried" and not self._ttsi.sequence.prosody_enable:
            raise InputError(
                "the container carries no timeline (no timeline stream, no mpeg4fa 0.1 TTSI prosody)",
                source=source,
                hint="--timing-from tts (or auto) times the text with the decoder's own TTS",
            )
        if self._timeline is None and not speech and self.buffered is None:
            raise InputError(no_speech_message(timing), source=source)
        if self.buffered:
            self.notes.append(f"the stream is decoded when the input ends: {self.buffered}")
        self.timing_used = "timeline" if self._timeline is not None else "tts"
        self._builder = ScriptBuilder(f"{source} (TTSI)", keep=False)  # memory stays flat: no whole script
        self._sentences: deque[Sentence] = deque()  # complete, not yet timed and converted
        self._groups_base = 0  # the TTSI decoder's groups before this one are dropped (consumed)
        self._first_rate: int | None = None  # the stream's first Speech_Rate (the batch decoder's voice rate)
        self._group_ms = 0  # the open sentence's access units: their durations so far, in ms
        self._group_end: Fraction | None = None  # when its last unit ends (seconds)
        self._carried: dict[int, TimelineSentence] = {}
        self._spans: dict[int, int] = {}  # Sentence_Duration of the timeline units not yet used (completion)
        self._span_count = 0  # timeline units read for their durations alone (timing from the TTS); -1: none
        self._with_words = False
        self._wordless: tuple[int, int] | None = None  # the first sentence with words but no word times, its words
        self._last_phoneme_ms = 0
        self._end_ms = 0  # the carried timeline's duration so far
        self._done = 0  # sentences complete (in the script)
        self._speaker: SpeechStream | None = None
        self._converter: StreamingConverter | None = None
        self._loop: _CodingLoop | None = None
        self._bookmarks = BookmarkClock(f"{source} (timeline stream)" if self._timeline else None)
        self._raw_frames = 0
        self._finished = False

    @property
    def ttsi_sequence(self) -> TtsSequence:
        """The TTSI stream's TTS_Sequence (what its access units are read with)."""
        return self._ttsi.sequence

    # -- input ----------------------------------------------------------------------------------------
    def push(self, unit: AccessUnit) -> list[ReceiverEvent]:
        """Take one access unit (in the stream's order); returns the events it completes.

        Raises:
            InputError: malformed data, a sentence that does not fit its timeline, speech over the cap.
            SpeechError: the TTS failed.
        """
        if self._finished:
            raise UsageError("the receiver is finished")
        with named(self.source):
            if self.buffered:
                self._units.append(unit)
                return []
            return self._push(unit)

    def _push(self, unit: AccessUnit) -> list[ReceiverEvent]:
        events: list[ReceiverEvent] = []
        if self._group_end is not None and unit.stream != "ttsi" and unit.dts_seconds > self._group_end:
            events += self._sentence_done()  # a unit past the open sentence: nothing of it can follow
        if unit.stream == "fba":
            events += self._fba_unit(unit)
        elif unit.stream == "timeline":
            if self._timeline is not None:
                s = self._timeline.push(unit.payload)
                self._carried[self._timeline.count - 1] = s
                self._spans[self._timeline.count - 1] = s.duration_ms
            elif self._span_count >= 0:  # timed by the TTS: the units still say when a sentence is complete
                try:
                    self._spans[self._span_count] = read_timeline_sentence(unit.payload, "<timeline>").duration_ms
                    self._span_count += 1
                except InputError:  # not used then (the batch decoder does not read it either)
                    self._span_count, self._spans = -1, {}
        elif unit.stream == "ttsi":
            before = self._groups_base + len(self._ttsi.groups)
            self._ttsi.push(unit.payload)
            if self._first_rate is None and self._ttsi.groups[-1][-1].speech_rate is not None:
                self._first_rate = self._ttsi.groups[-1][-1].speech_rate
            if self._groups_base + len(self._ttsi.groups) > before > self._done:  # a new sentence: the last is done
                events += self._sentence_done()
            end = unit.dts_seconds + unit.duration * unit.time_base
            self._group_ms += int(unit.duration * unit.time_base * 1000)
            self._group_end = end
            span = self._spans.get(self._groups_base + len(self._ttsi.groups) - 1)
            if span is not None and 0 < span <= self._group_ms:
                events += self._sentence_done()
        return events

    def _fba_unit(self, unit: AccessUnit) -> list[ReceiverEvent]:
        assert self._fba is not None
        plane, count, fps = self._fba.push_plane(unit.payload, self._fba_index)
        self._fba_index += 1
        if self._loop is None:
            self._loop = _CodingLoop(fps, self._unsent, self._lr_copy, self._clamp)
        self._loop.add_plane(plane.frame, plane.is_intra, plane.fap_quant, count)
        return self._convert_waiting()  # its frames, and those of sentences that waited for the frame rate

    # -- sentences ------------------------------------------------------------------------------------
    def _sentence_done(self) -> list[ReceiverEvent]:
        """The open sentence is complete: add it to the script; time and convert it when it can be."""
        k = self._done
        if k >= self._groups_base + len(self._ttsi.groups):
            return []
        parts = self._ttsi.groups[k - self._groups_base]
        self._group_ms, self._group_end = 0, None
        self._spans.pop(k, None)
        item: str | int
        if parts[0].silence:
            item = sum(p.silence_duration for p in parts)
            if item == 0:
                raise InputError(
                    f"sentence {k} is a silence of 0 ms",
                    source=self._ttsi.source,
                    path=["TTS_Sentence", "Silence_Duration"],
                )
        else:
            raw = b"".join(p.text for p in parts)
            try:
                item = raw.decode("utf-8")
            except UnicodeDecodeError as e:
                raise InputError(
                    f"TTS_Text of sentence {k} is not UTF-8 (byte {e.start} of its text)",
                    source=self._ttsi.source,
                    path=["TTS_Sentence", "TTS_Text"],
                ) from None
        try:
            self._sentences.append(self._builder.add(item))
        except ScriptError as e:
            raise InputError(f"TTS_Text: {e}", source=self._ttsi.source, path=["TTS_Sentence", "TTS_Text"]) from None
        self._done += 1
        groups = self._ttsi.groups  # drop the consumed ones; the last stays for the next unit's ID check
        drop = min(self._done - self._groups_base, len(groups) - 1)
        del groups[:drop]
        self._groups_base += drop
        return self._convert_waiting()

    def _options_ready(self) -> bool:
        """Whether the converter can start: with a FAP stream, once its first plane gave the frame rate."""
        return self._fba is None or self._loop is not None

    def _convert_waiting(self) -> list[ReceiverEvent]:
        events: list[ReceiverEvent] = []
        if not self._options_ready():
            return events
        if self._converter is None:
            options = self.params.converter
            if self._loop is not None and self._loop.fps != options.fps:
                options = replace(options, fps=self._loop.fps)
            self._converter = StreamingConverter(Script("", ()), options)
        while self._sentences:
            events += self._time_sentence(self._sentences.popleft())
        return events + self._frames()

    def _speaker_for(self) -> SpeechStream:
        if self._speaker is None:
            params = self.params
            voice = self._voice or params.speech.get("voice") or voice_of_language(self._ttsi.language)
            first = self._first_rate
            rate = int(params.speech.get("rate", 0) or 0) or (speech_rate_wpm(first) if first is not None else 0) or 175
            pitch = int(params.speech.get("pitch", 0) or 0) or 50
            self._speaker = SpeechStream(voice=voice, rate=rate, pitch=pitch)
            if self._timeline is None:
                self.notes.append(f"timing from the decoder's TTS, espeak-ng voice {self._speaker.voice}")
        return self._speaker

    def _time_sentence(self, sentence: Sentence) -> list[ReceiverEvent]:
        assert self._converter is not None
        self._converter.add_bookmarks(sentence.bookmarks)
        events: list[ReceiverEvent] = []
        spoken = None
        if self._timeline is None or self._audio:
            speaker = self._speaker_for()
            spoken = speaker.speak(sentence, self._builder.source)
            if self._audio:
                events.append(Audio(spoken.first_sample, spoken.audio, speaker.clock_rate))
        if self._timeline is not None:
            phonemes, words, reported, aligned = self._carried_sentence(sentence)
        else:
            assert spoken is not None
            phonemes = spoken.phonemes
            words = spoken.words
            reported = {b.index: b.time_ms for b in spoken.bookmarks}
            aligned = True
        by_index = {w_index.index: w for w_index, w in zip(sentence.words, words)} if aligned else None
        marks = self._bookmarks.resolve(sentence, reported, by_index)
        return events + self._raw([self._converter.push_events(phonemes, marks)])

    def _carried_sentence(
        self, sentence: Sentence
    ) -> tuple[tuple[PhonemeTiming, ...], tuple[WordTiming, ...], dict[int, int | None], bool]:
        assert self._timeline is not None
        k = sentence.index
        s = self._carried.pop(k, None)
        if s is None:
            raise InputError(
                f"the timeline stream times {self._timeline.count} sentence(s), the TTSI stream has more than {k}",
                source=self._timeline.source,
                path=["Timeline_Sentence"],
            )
        if s.words:
            if self._wordless is not None:  # the batch decoder finds the first sentence that lacks them
                index, count = self._wordless
                raise InputError(
                    f"sentence {index}: 0 word time(s) for {count} word(s)",
                    source=self._timeline.source,
                    path=["Timeline_Sentence", "Number_of_Words"],
                )
            self._with_words = True
        elif sentence.words and self._wordless is None:
            self._wordless = (k, len(sentence.words))
        events = sentence_events(s, sentence, self._with_words, self._last_phoneme_ms, self._timeline.source)
        if events.phonemes:
            self._last_phoneme_ms = events.phonemes[-1].start_ms
        self._end_ms = max(self._end_ms, events.end_ms)
        reported = {b.index: b.time_ms for b in events.bookmarks}
        return events.phonemes, events.words, reported, bool(events.words) or not sentence.words

    def _raw(self, chunks: list[FapTable]) -> list[ReceiverEvent]:
        chunks = [c for c in chunks if len(c)]
        if not chunks:
            return []
        if self._loop is not None:
            for c in chunks:
                self._loop.add_raw(c)
            return []
        first = self._raw_frames
        table = chunks[0] if len(chunks) == 1 else FapTable.concat(chunks)
        self._raw_frames += len(table)
        return [Frames(first, table)]

    def _frames(self, raw_done: bool = False) -> list[ReceiverEvent]:
        if self._loop is None or self._fba is None:
            return []
        first = self._loop.next_frame
        table = self._loop.ready(raw_done)
        return [Frames(first, table)] if table is not None else []

    # -- the end --------------------------------------------------------------------------------------
    def finish(self) -> list[ReceiverEvent]:
        """The input ended: the rest of the frames (and audio).

        Raises:
            InputError: as :meth:`push`, and a timeline that times another number of sentences.
        """
        if self._finished:
            raise UsageError("the receiver is finished")
        self._finished = True
        with named(self.source):
            try:
                if self.buffered:
                    return self._finish_buffered()
                return self._finish()
            finally:
                if self._speaker is not None:
                    self._speaker.close()

    def _finish(self) -> list[ReceiverEvent]:
        events = self._sentence_done()
        if not self._options_ready():  # a FAP stream declared, no plane: malformed, as the batch decoder says
            fap_path(demux_flexmux(self.header, [], self.source))
        events += self._convert_waiting()
        assert self._converter is not None
        if self._timeline is not None:
            if self._timeline.count != self._done:
                raise InputError(
                    f"the timeline stream times {self._timeline.count} sentence(s), the TTSI stream has {self._done}",
                    source=self._timeline.source,
                    path=["Timeline_Sentence"],
                )
            duration = self._end_ms
        else:
            duration = self._speaker_for().duration_ms if self._done else 0
        events += self._raw([self._converter.push_events((), self._bookmarks.finish(duration))])
        events += self._raw([self._converter.finish(duration)])
        if self._loop is not None:
            raw_total = self._loop.raw_first + len(self._loop.raw_mask)
            if raw_total != self._loop.stream_frames:
                self.notes.append(
                    f"the VTTS timing gives {raw_total} frames, the FAP stream {self._loop.stream_frames}: "
                    "fitted to the FAP stream's grid"
                )
            events += self._frames(raw_done=True)
        self.notes += self._bookmarks.notes
        what = "the timeline stream" if self._timeline is not None else "the decoder's TTS (espeak-ng)"
        self.notes.append(f"{self._done} sentence(s), timing from {what}")
        if self._converter.unknown_phonemes:
            self.notes.append(
                "phoneme characters without a viseme (treated as transparent): "
                + " ".join(sorted(self._converter.unknown_phonemes))
            )
        return events

    def _finish_buffered(self) -> list[ReceiverEvent]:
        demuxed = demux_flexmux(self.header, self._units, self.source)
        result = vtts_path(
            demuxed,
            voice=self._voice,
            speech=self._speech,
            audio=self._audio,
            unsent=self._unsent,
            lr_copy=self._lr_copy,
            timing=self._timing,
            clamp_fap12=self._clamp,
        )
        self.notes += [n for n in result.notes if n not in self.notes]
        self.timing_used = result.timing
        events: list[ReceiverEvent] = []
        if result.synthesis is not None and self._audio:
            at = 0
            for segment in result.synthesis.segments:
                events.append(Audio(at, segment, result.synthesis.sample_rate))
                at += segment if isinstance(segment, int) else len(segment) // 2
        events.append(Frames(0, result.table))
        return events


def receive(
    stream: BinaryIO, source: str = "<stdin>", *, notes: list[str] | None = None, **options: object
) -> Iterator[ReceiverEvent]:
    """The events of a FlexMux stream read from ``stream`` as it arrives (``options``: :class:`VttsReceiver`'s);
    ``notes`` receives the receiver's notes when the stream has ended.

    Raises:
        InputError: a malformed stream, or one :class:`VttsReceiver` cannot decode.
    """
    receiver: VttsReceiver | None = None
    with named(source):
        for event in iter_flexmux(stream, source):
            if isinstance(event, FlexMuxHeader):
                receiver = VttsReceiver(event, source, **options)  # type: ignore[arg-type]
                continue
            if receiver is None:
                raise InputError("an access unit before the stream header", source=source)
            yield from receiver.push(event)
        if receiver is None:
            raise InputError("the FlexMux stream ended before its header", source=source)
        yield from receiver.finish()
        if notes is not None:
            notes += receiver.notes
