"""espeak-ng as the embedded TTS: a script in, speech and its timeline (the paper's second output) out.

Each sentence is one job in a fresh worker process (``worker.py``), so its audio and events depend on
its own text and the options only, never on what was synthesised before (espeak-ng drifts within a
process, ttsi.md 4.2-4.3): synthesising a script again, or a sentence alone, gives the same samples.
Up to two workers run at once; results are combined in sentence order.

Timing rules (spec_notes.md, "Speech (espeak-ng)"):

- One sample clock: sentence k starts at the sum of the sample counts of sentences 0..k-1.  A sample
  position s becomes ``s * 1000 // rate`` ms (rounded down), ``duration_ms`` is that of the total sample
  count, so it equals the WAV's duration to the millisecond.
- Phonemes: every PHONEME event, IPA symbol plus mnemonic; a pause has the IPA symbol "" (mnemonics
  ``_``, ``_:``, ``_!``, ``_|``).  A phoneme lasts until the next one starts (across sentences too), the
  last one until the end of the audio; a sentence whose first phoneme starts after its first sample gets
  an explicit pause ("", mnemonic ``_``) in front, so the phonemes tile the whole timeline.  Phonemes
  that last 0 ms once in milliseconds (end-of-clause events at one instant) are dropped.  A ``<PAUSE T>``
  sentence is T ms of digital silence with one pause phoneme, made without the engine.  Events that
  are not sounds of their own are dropped and the phoneme before them absorbs their span: language
  switches such as ``(en)`` and non-pause phonemes without an IPA name (``;`` in en-us and es).
- Words: one per script word, in order.  A word starts at the first WORD event inside its characters and
  ends where its speech ends: at the first pause after its last sounding phoneme, or at the next word.
  A word the engine reported no event for starts and ends at the next reported word (or the speech end).
- Bookmarks sit at a word boundary: a bookmark takes the start of the word it precedes (or is inside),
  one with no word after it in its sentence takes the sentence's speech end (the end of its last word).
  The engine's MARK events are checked, not used for the time: every one must be a mark we inserted
  (anything else is a SpeechError: markup leaked through the escaping), and the ones it did not report
  are listed in :attr:`Synthesis.unreported_bookmarks` (espeak-ng drops a mark after a sentence end it
  sees inside our sentence, e.g. after "Mr.", #920).  Its MARK time is not the word start when a pause
  comes before the word: it reports the mark before the pause (``said: "<mark/>Stop``, German
  vowel-initial words), which would put the bookmark before its word's boundary.
"""

from __future__ import annotations

import atexit
import bisect
import marshal
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from ..errors import InputError, SpeechError, UsageError
from ..numtext import shown
from ..script import Script, Sentence
from ..script.limits import duration_text, max_duration_in_force, over_duration_message
from ..timing.timeline import BookmarkTiming, PhonemeTiming, SentenceTiming, Timeline, WordTiming
from .ssml import SentenceDocument, build_document, mark_name
from .wav import Segment, samples_to_ms, segment_samples, wav_header, write_wav

__all__ = [
    "DEFAULT_PITCH",
    "DEFAULT_RATE",
    "DEFAULT_TIMEOUT_S",
    "DEFAULT_VOICE",
    "ENGINE_NAME",
    "MAX_TIMEOUT_S",
    "MAX_WORKERS",
    "PITCH_RANGE",
    "RATE_RANGE",
    "EngineInfo",
    "Progress",
    "Synthesis",
    "VoiceInfo",
    "engine_info",
    "list_voices",
    "resolve_voice",
    "synthesize",
]

ENGINE_NAME = "espeak-ng"
DEFAULT_VOICE = "en-us"
DEFAULT_RATE = 175  # words per minute, espeak-ng's normal rate
DEFAULT_PITCH = 50
DEFAULT_TIMEOUT_S = 60.0
MAX_TIMEOUT_S = 3600.0
"""The longest ``timeout_s`` and ``--timeout`` (a project cap): the workers' deadlines are whole seconds
and the process and selector timeouts overflow past about 9.2e9 s (1e10 and inf were tracebacks);
espeak-ng speaks 100 times faster than real time, so an hour covers a sentence of days."""
RATE_RANGE = (80, 450)  # espeakRATE limits (ttsi.md 4.1)
PITCH_RANGE = (0, 100)
MAX_WORKERS = 2  # parallel worker processes

_WORKER = Path(__file__).with_name("worker.py")
_EVENT_WORD, _EVENT_MARK, _EVENT_PLAY, _EVENT_PHONEME = 1, 3, 4, 7
_SWITCH = re.compile(r"^\(.*\)$")  # a language switch such as (en), not a sound
_PAUSE_MNEMONIC = "_"
_MAX_DATA_PATH = 159  # espeak-ng keeps the data path in a 160-byte buffer (N_PATH_HOME)
_VOICE_NAME = re.compile(r"^[^\x00-\x1f\x7f]{1,64}$")

Progress = Callable[[int, int], None]
"""Called with (sentences done, sentences in all) as sentences complete, in order."""


@dataclass(frozen=True, slots=True)
class VoiceInfo:
    """A voice (or a ``+variant`` to append to one) as espeak-ng lists it."""

    name: str  # what --voice takes ("en-us"; a variant as "+f3")
    description: str  # the engine's name ("English (America)")
    identifier: str  # its file ("gmw/en-US")
    languages: tuple[str, ...]
    gender: str  # "male", "female" or "unspecified"
    variant: bool = False


@dataclass(frozen=True, slots=True)
class EngineInfo:
    name: str
    version: str  # espeak_Info
    sample_rate: int
    loader_version: str  # the espeakng-loader wheel that ships the library
    library_path: str
    data_path: str


@dataclass(frozen=True, slots=True)
class Synthesis:
    """A synthesised script: the timeline and its audio on one sample clock.

    The audio is kept as ``segments``, one per sentence: its PCM, or for a ``<PAUSE>`` the number of silent
    samples (never the samples themselves).  :meth:`write_wav` streams it; :attr:`pcm` and :meth:`wav` make
    the whole audio at once (an hour of it is 159 MB).
    """

    timeline: Timeline
    segments: tuple[Segment, ...] = field(repr=False)  # 16-bit mono little-endian PCM, or silent samples
    sample_rate: int
    sentence_samples: tuple[int, ...] = ()  # each sentence's sample count: exact sentence boundaries
    unreported_bookmarks: tuple[int, ...] = ()  # bookmarks espeak-ng gave no MARK event for (diagnostic)

    @property
    def samples(self) -> int:
        return segment_samples(self.segments)

    @property
    def audio_seconds(self) -> float:
        return self.samples / self.sample_rate

    @property
    def pcm(self) -> bytes:
        """The whole audio as one PCM string (made on each call)."""
        return b"".join(s if isinstance(s, bytes) else bytes(2 * s) for s in self.segments)

    def wav(self) -> bytes:
        """The whole WAV file at once (see :meth:`write_wav`)."""
        return wav_header(self.samples, self.sample_rate) + self.pcm

    def write_wav(self, f: BinaryIO) -> None:
        """Write the WAV file to ``f`` piece by piece: each sentence's PCM, silence 64 KiB at a time."""
        write_wav(f, self.segments, self.sample_rate)


# --- the worker process ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Paths:
    library: str
    data: str
    loader_version: str


_paths_lock = threading.Lock()
_paths_cache: list[_Paths] = []
_info_cache: list[tuple[EngineInfo, list[VoiceInfo]]] = []


def _paths() -> _Paths:
    """The bundled library and data (espeakng-loader, ttsi.md 4.2), found once per process."""
    with _paths_lock:
        if not _paths_cache:
            try:
                from importlib.metadata import version

                import espeakng_loader

                library, data = espeakng_loader.get_library_path(), espeakng_loader.get_data_path()
                loader_version = version("espeakng-loader")
            except Exception as e:  # noqa: BLE001 - any failure here means "no engine"
                raise SpeechError(f"espeak-ng is not available ({e}); install the espeakng-loader package") from None
            _paths_cache.append(_Paths(library, _short_data_path(data), loader_version))
        return _paths_cache[0]


def _short_data_path(data: str) -> str:
    """``data``, or a short symlink to it: a longer path makes espeak_Initialize fail (observed, 1.52.0)."""
    if len(os.fsencode(data)) <= _MAX_DATA_PATH:
        return data
    folder = tempfile.mkdtemp(prefix="mpeg4fa-espeak-")
    atexit.register(shutil.rmtree, folder, True)
    link = os.path.join(folder, "data")
    os.symlink(data, link)
    if len(os.fsencode(link)) > _MAX_DATA_PATH:
        raise SpeechError(f"the espeak-ng data path is too long for the engine: {data} (and {link})")
    return link


class WorkerPool:
    """Runs worker processes with a timeout, and can kill every one still running."""

    def __init__(self, timeout_s: float, started: Callable[[int], None] | None = None) -> None:
        self.timeout_s = timeout_s
        self.started = started
        self._live: set[subprocess.Popen[bytes]] = set()
        self._lock = threading.Lock()
        self._closed = False

    def run(self, payload: bytes) -> tuple[dict[str, Any], bytes]:
        """One job: ``payload`` (a marshalled request, see worker.py) in, (reply header, PCM) out."""
        if not sys.executable:
            raise SpeechError("cannot start the espeak-ng worker: no interpreter path (sys.executable)")
        with self._lock:
            if self._closed:
                raise SpeechError("synthesis was cancelled")
            # Own session: the worker and its forked child form one process group to kill as a whole.
            try:
                proc = subprocess.Popen(
                    [sys.executable, "-I", "-S", str(_WORKER)],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.PIPE,
                    start_new_session=True,
                )
            except OSError as e:
                raise SpeechError(f"cannot start the espeak-ng worker: {e}") from None
            self._live.add(proc)
        try:
            if self.started is not None:
                self.started(proc.pid)
            try:
                out, err = proc.communicate(payload, timeout=self.timeout_s)
            except subprocess.TimeoutExpired:
                _kill(proc)
                proc.communicate()
                raise SpeechError(
                    f"the espeak-ng worker did not finish within {self.timeout_s:g} s and was "
                    "killed (raise the timeout for very long sentences)"
                ) from None
        finally:
            if proc.returncode != 0:  # killed, crashed or interrupted: its forked child must go too
                _kill(proc)
            if proc.returncode is None:
                proc.wait()
            with self._lock:
                self._live.discard(proc)
        return _reply(proc.returncode, out, err)

    def close(self) -> None:
        """Kill every running worker; later jobs fail at once."""
        with self._lock:
            self._closed = True
            live = list(self._live)
        for proc in live:
            _kill(proc)


def _kill(proc: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _reply(code: int, out: bytes, err: bytes) -> tuple[dict[str, Any], bytes]:
    header: Any = None
    size = int.from_bytes(out[:8], "little") if len(out) >= 8 else -1
    if 0 <= size <= len(out) - 8:
        try:
            header = marshal.loads(out[8 : 8 + size])
        except (EOFError, ValueError, TypeError):
            header = None
    detail = err.decode("utf-8", "replace").strip().splitlines()[-3:]
    if code != 0 or not isinstance(header, dict) or header.get("ok") is not True:
        if code == 1 and isinstance(header, dict) and header.get("ok") is False:
            message = str(header.get("message", "refused"))
            if header.get("kind") == "voice":
                raise UsageError(f"{message}; `mpeg4fa voices` lists the voices")
            raise SpeechError(f"the espeak-ng worker refused the job: {message}")
        if code < 0:
            name = signal.Signals(-code).name if -code in signal.valid_signals() else str(-code)
            what = f"crashed ({name})"
        else:
            what = f"failed (exit status {code})" if code else "sent a malformed reply"
        raise SpeechError(f"the espeak-ng worker {what}" + (": " + " | ".join(detail) if detail else ""))
    pcm = out[8 + size :]
    if header.get("pcm_bytes", 0) != len(pcm):
        raise SpeechError(f"the espeak-ng worker sent {len(pcm)} bytes of audio, announced {header.get('pcm_bytes')}")
    return header, pcm


# --- engine information -----------------------------------------------------------------------------


def _describe_engine(timeout_s: float = DEFAULT_TIMEOUT_S) -> tuple[EngineInfo, list[VoiceInfo]]:
    with _paths_lock:
        if _info_cache:
            return _info_cache[0]
    paths = _paths()
    voices: list[VoiceInfo] = []
    info: EngineInfo | None = None
    for variants in (False, True):
        request = {
            "op": "voices",
            "library": paths.library,
            "data": paths.data,
            "variants": variants,
            "deadline_s": math.ceil(timeout_s) + 10,
        }
        header, _ = WorkerPool(timeout_s).run(marshal.dumps(request))
        info = EngineInfo(
            ENGINE_NAME,
            str(header["version"]),
            int(header["sample_rate"]),
            paths.loader_version,
            paths.library,
            paths.data,
        )
        for v in header["voices"]:
            identifier = str(v["identifier"])
            base = identifier.rsplit("/", 1)[-1]
            voices.append(
                VoiceInfo(
                    name=("+" + base if variants else base.lower()),
                    description=str(v["name"]),
                    identifier=identifier,
                    languages=tuple(str(x) for x in v["languages"]),
                    gender={1: "male", 2: "female"}.get(int(v["gender"]), "unspecified"),
                    variant=variants,
                )
            )
    assert info is not None
    with _paths_lock:
        if not _info_cache:
            _info_cache.append((info, voices))
        return _info_cache[0]


def engine_info() -> EngineInfo:
    """The engine's name, version, sample rate and where it is loaded from (asks a worker once)."""
    return _describe_engine()[0]


def list_voices() -> list[VoiceInfo]:
    """The voices espeak-ng offers, then the variants (``+f3`` ...) that can be appended to a voice."""
    return list(_describe_engine()[1])


def resolve_voice(voice: str) -> str:
    """The espeak-ng voice ``--voice`` names: a voice as ``mpeg4fa voices`` lists it (``en-us``, with an
    optional ``+variant``), else a language that voices list (``en-gb``: espeak-ng's voices are named by file,
    its languages are what users type), which takes the voice that lists it first, then by name: ``en-gb``
    -> ``en`` (English, Great Britain).  A name that is neither is left for the engine to refuse."""
    base, plus, variant = voice.partition("+")
    key = base.lower()
    voices = [v for v in list_voices() if not v.variant]
    if not key or any(v.name == key for v in voices):
        return voice
    ranked = [
        ([lang.lower() for lang in v.languages].index(key), v.name)
        for v in voices
        if key in (lang.lower() for lang in v.languages)
    ]
    return min(ranked)[1] + plus + variant if ranked else voice


# --- one sentence -------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SentenceAudio:
    """One sentence's result on its own sample clock (0 = its first sample)."""

    samples: int
    pcm: Segment  # the PCM, or (a pause) the number of silent samples
    phonemes: tuple[tuple[int, str, str], ...]  # (start sample, IPA, mnemonic)
    words: tuple[tuple[int, int], ...]  # (start, end) per word of the sentence
    bookmarks: tuple[tuple[int, int], ...]  # (bookmark index, sample), document order
    unreported: tuple[int, ...]
    version: str
    sample_rate: int


def _request(doc: SentenceDocument, voice: str, rate: int, pitch: int, timeout_s: float) -> bytes:
    paths = _paths()
    request = {
        "op": "synth",
        "library": paths.library,
        "data": paths.data,
        "voice": voice,
        "rate": rate,
        "pitch": pitch,
        "ssml": doc.ssml,
        "seed": 1,
        "deadline_s": math.ceil(timeout_s) + 10,
    }
    return marshal.dumps(request)


def _silent(sentence: Sentence, doc: SentenceDocument) -> SentenceAudio:
    return SentenceAudio(0, b"", (), tuple((0, 0) for _ in sentence.words), tuple((i, 0) for i in doc.marks), (), "", 0)


def _pause(pause_ms: int, sample_rate: int) -> SentenceAudio:
    """An explicit <PAUSE T>: T ms of digital silence, one pause phoneme, no engine involved."""
    samples = pause_ms * sample_rate // 1000
    return SentenceAudio(samples, samples, ((0, "", _PAUSE_MNEMONIC),), (), (), (), "", 0)


def _analyse(sentence: Sentence, doc: SentenceDocument, header: dict[str, Any], pcm: bytes) -> SentenceAudio:
    """Turn one worker reply into phoneme, word and bookmark sample positions."""
    samples = len(pcm) // 2
    rate = header.get("sample_rate")
    if not isinstance(rate, int) or rate <= 0 or not isinstance(header.get("events"), list):
        raise SpeechError("the espeak-ng worker sent a malformed reply (no sample rate or events)")
    expected = {mark_name(i): i for i in doc.marks}
    span_starts = [a for a, _ in doc.word_spans]
    phonemes: list[tuple[int, str, str]] = []
    engine_words: list[tuple[int, int | None]] = []  # (sample, index of the sentence word or None)
    marks: set[int] = set()
    last = 0
    for event in header["events"]:
        kind, sample, position = int(event[0]), int(event[1]), int(event[2])
        sample = min(max(sample, last if kind == _EVENT_PHONEME else 0), samples)
        if kind == _EVENT_PHONEME:
            ipa, mnemonic = (str(x) for x in event[4])
            if not _SWITCH.match(mnemonic) and (ipa or mnemonic.startswith(_PAUSE_MNEMONIC)):
                phonemes.append((sample, ipa, mnemonic))
                last = sample
        elif kind == _EVENT_WORD:
            q = position - 1
            k = bisect.bisect_right(span_starts, q) - 1
            inside = k >= 0 and doc.word_spans[k][0] <= q < doc.word_spans[k][1]
            engine_words.append((sample, k if inside else None))
        elif kind == _EVENT_MARK:
            name = str(event[4])
            if name not in expected or expected[name] in marks:
                raise SpeechError(f"espeak-ng reported a mark {name!r} the script did not ask for")
            marks.add(expected[name])
        elif kind == _EVENT_PLAY:
            raise SpeechError("espeak-ng reported an audio element the script did not ask for")
    if phonemes and phonemes[0][0] > 0:
        phonemes.insert(0, (0, "", _PAUSE_MNEMONIC))

    # Where each engine word's speech ends: at the first pause after its last sounding phoneme.
    starts = [p[0] for p in phonemes]
    ends: list[int] = []
    for j, (start, _) in enumerate(engine_words):
        stop = engine_words[j + 1][0] if j + 1 < len(engine_words) else samples
        lo, hi = bisect.bisect_left(starts, start), bisect.bisect_left(starts, stop)
        sounding = [i for i in range(lo, hi) if phonemes[i][1] != ""]
        if not sounding:
            ends.append(start)
            continue
        after = sounding[-1] + 1
        ends.append(min(starts[after] if after < len(starts) else samples, stop))
    speech_end = max(ends, default=0)

    count = len(sentence.words)
    word_start: list[int | None] = [None] * count
    word_end: list[int] = [0] * count
    for (start, owner), end in zip(engine_words, ends):
        if owner is None:  # a spoken token that is no script word, such as "&"
            continue
        if word_start[owner] is None:
            word_start[owner] = start
        word_end[owner] = max(word_end[owner], end)
    words: list[tuple[int, int]] = []
    following = speech_end
    for k in range(count - 1, -1, -1):  # unreported words take the next reported word's start
        s = word_start[k]
        if s is None:
            words.append((following, following))
        else:
            words.append((s, max(word_end[k], s)))
            following = s
    words.reverse()
    for k in range(1, count):  # keep the order even if the engine's positions were odd
        if words[k][0] < words[k - 1][0]:
            words[k] = (words[k - 1][0], max(words[k][1], words[k - 1][0]))

    first = sentence.words[0].index if sentence.words else 0
    by_index = {b.index: b for b in sentence.bookmarks}
    bookmarks: list[tuple[int, int]] = []
    for i in doc.marks:
        word = by_index[i].word
        bookmarks.append((i, speech_end if word is None else words[word - first][0]))
    unreported = [i for i in doc.marks if i not in marks]
    return SentenceAudio(
        samples,
        pcm,
        tuple(phonemes),
        tuple(words),
        tuple(bookmarks),
        tuple(unreported),
        str(header.get("version", "")),
        rate,
    )


# --- the script -----------------------------------------------------------------------------------------


def speak_document(
    sentence: Sentence,
    doc: SentenceDocument,
    pool: WorkerPool,
    voice: str,
    rate: int,
    pitch: int,
    timeout_s: float,
    pause_rate: int,
) -> SentenceAudio:
    """One sentence's audio and events on its own sample clock: a ``<PAUSE>``'s silence (at ``pause_rate``),
    nothing for a sentence with nothing to speak, else what a worker speaks."""
    if sentence.pause_ms:
        return _pause(sentence.pause_ms, pause_rate)
    if not doc.spoken:
        return _silent(sentence, doc)
    header, pcm = pool.run(_request(doc, voice, rate, pitch, timeout_s))
    return _analyse(sentence, doc, header, pcm)


def check_options(voice: str, rate: int, pitch: int, timeout_s: float, workers: int) -> None:
    if not isinstance(voice, str) or not _VOICE_NAME.match(voice):
        found = shown(voice) if isinstance(voice, str) else type(voice).__name__
        raise UsageError(f"voice must be a voice name such as 'en-us' (1..64 characters), found {found}")
    for label, value, (low, high) in (("rate", rate, RATE_RANGE), ("pitch", pitch, PITCH_RANGE)):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise UsageError(f"{label} must be an integer {low}..{high}, found {shown(repr(value))}")
    if isinstance(timeout_s, bool) or not isinstance(timeout_s, (int, float)) or not 0 < timeout_s <= MAX_TIMEOUT_S:
        raise UsageError(
            f"timeout_s must be more than 0 and at most {MAX_TIMEOUT_S:g} s, found {shown(repr(timeout_s))}"
        )
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise UsageError(f"workers must be a positive integer, found {workers!r}")


def synthesize(
    script: Script,
    *,
    voice: str = DEFAULT_VOICE,
    rate: int = DEFAULT_RATE,
    pitch: int = DEFAULT_PITCH,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    progress: Progress | None = None,
    workers: int = MAX_WORKERS,
    max_duration_ms: int | None = None,
    _started: Callable[[int], None] | None = None,
) -> Synthesis:
    """Speak ``script`` with espeak-ng: its timeline and audio.

    Args:
        voice, rate, pitch: an espeak-ng voice name or one of its languages (``mpeg4fa voices``,
            :func:`resolve_voice`), words per minute, 0..100.
        timeout_s: the longest one sentence may take; a worker past it is killed.
        progress: called with (done, total) after each sentence, in order.
        workers: how many worker processes run at once.
        max_duration_ms: the longest the speech (with its pauses) may be; None: the cap in force
            (:mod:`mpeg4fa.script.limits`, 1 hour by default).  Synthesis stops at the sentence that
            passes it.
        _started: a test hook, called with each worker's process id as it starts.

    Raises:
        InputError: the speech is longer than ``max_duration_ms``.
        UsageError: bad options, or a voice espeak-ng does not have.
        SpeechError: the engine is missing, or a worker crashed, hung past ``timeout_s`` or misbehaved
            (no worker is left running).
    """
    check_options(voice, rate, pitch, timeout_s, workers)
    if voice != DEFAULT_VOICE:  # a language (en-gb) is taken as the voice that speaks it
        voice = resolve_voice(voice)
    cap = max_duration_in_force() if max_duration_ms is None else max_duration_ms
    total = len(script.sentences)
    pool = WorkerPool(timeout_s, _started)

    pause_rate = engine_info().sample_rate if any(x.pause_ms for x in script.sentences) else 0

    def job(doc: SentenceDocument) -> SentenceAudio:
        return speak_document(script.sentences[doc.sentence], doc, pool, voice, rate, pitch, timeout_s, pause_rate)

    builder = _TimelineBuilder(script)
    executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="espeak")
    sentences = iter(script.sentences)
    try:
        # A few jobs ahead of the one being combined: enough to keep every worker busy, and a script that
        # runs over the duration cap stops there, with nothing more queued.
        pending: deque[Future[SentenceAudio]] = deque()
        for sentence in sentences:
            pending.append(executor.submit(job, build_document(script, sentence)))
            if len(pending) >= 2 * workers:
                break
        while pending:
            # Taken off the queue, so that a sentence's PCM is held by the builder only.
            builder.add(pending.popleft().result())
            elapsed = samples_to_ms(builder.offset, builder.sample_rate or pause_rate or 1)
            if elapsed > cap:
                over_cap(script.sentences[len(builder.sentences) - 1], script.source, elapsed, cap)
            for sentence in sentences:
                pending.append(executor.submit(job, build_document(script, sentence)))
                break
            if progress is not None:
                progress(len(builder.sentences), total)
    except BaseException:
        pool.close()
        executor.shutdown(wait=True, cancel_futures=True)
        raise
    executor.shutdown(wait=True)
    if not builder.sample_rate:  # nothing was spoken: ask the engine what it would have used
        info = engine_info()
        builder.sample_rate, builder.version = info.sample_rate, info.version
    return builder.finish(engine_description(builder.version, builder.sample_rate, voice, rate, pitch))


def engine_description(version: str, sample_rate: int, voice: str, rate: int, pitch: int) -> dict[str, str]:
    """The ``engine`` of a timeline this engine made (what travels as the m4fa speech parameters)."""
    return {
        "name": ENGINE_NAME,
        "version": version,
        "voice": voice,
        "rate": str(rate),
        "pitch": str(pitch),
        "sample_rate": str(sample_rate),
        "espeakng_loader": _paths().loader_version,
    }


def over_cap(sentence: Sentence, source: str, elapsed: int, cap: int) -> None:
    """Raises the InputError of speech that reaches ``elapsed`` ms, past the ``cap``, at ``sentence``."""
    k = sentence.index
    text = sentence.normalized_text
    what = f"<PAUSE {sentence.pause_ms}>" if sentence.pause_ms is not None else repr(text[:40] + "…" * (len(text) > 40))
    raise InputError(
        over_duration_message(f"the speech reaches {duration_text(elapsed)} at sentence {k} ({what})", cap),
        source=source,
    )


def same_engine(part: SentenceAudio, sample_rate: int, version: str) -> tuple[int, str]:
    """The engine's sample rate and version after ``part`` (0, "" before any speech).

    Raises:
        SpeechError: espeak-ng changed between sentences.
    """
    if part.samples and part.sample_rate:  # a <PAUSE> has samples but no engine
        if sample_rate and (part.sample_rate, part.version) != (sample_rate, version):
            raise SpeechError(
                f"espeak-ng changed between sentences: {part.version} at "
                f"{part.sample_rate} Hz after {version} at {sample_rate} Hz"
            )
        return part.sample_rate, part.version
    return sample_rate, version


class _TimelineBuilder:
    """Puts sentences one after the other on one sample clock and converts to ms at the end."""

    def __init__(self, script: Script) -> None:
        self.script = script
        self.segments: list[Segment] = []
        self.offset = 0
        self.sample_rate = 0
        self.version = ""
        self.phonemes: list[tuple[int, str, str, int]] = []  # (start, IPA, mnemonic, its sentence's end)
        self.words: list[tuple[int, int]] = []
        self.bookmarks: list[tuple[int, int]] = []
        self.sentences: list[tuple[int, int]] = []
        self.unreported: list[int] = []

    def add(self, part: SentenceAudio) -> None:
        self.sample_rate, self.version = same_engine(part, self.sample_rate, self.version)
        base = self.offset
        end = base + part.samples
        self.phonemes += [(base + s, ipa, mn, end) for s, ipa, mn in part.phonemes]
        self.words += [(base + a, base + b) for a, b in part.words]
        self.bookmarks += [(i, base + s) for i, s in part.bookmarks]
        self.sentences.append((base, base + part.samples))
        self.unreported += part.unreported
        if part.samples:
            self.segments.append(part.pcm)
        self.offset += part.samples

    def finish(self, engine: dict[str, str]) -> Synthesis:
        rate = self.sample_rate

        def ms(sample: int) -> int:
            return samples_to_ms(sample, rate)

        total = ms(self.offset)
        phonemes = []
        for k, (start, ipa, mnemonic, end) in enumerate(self.phonemes):
            # A phoneme lasts until the next one starts, never past its sentence: a sentence's timeline is
            # complete when it is spoken (a receiver's and a streaming encoder's; spec_notes "Timeline").
            stop = min(self.phonemes[k + 1][0], end) if k + 1 < len(self.phonemes) else end
            if ms(stop) > ms(start):  # events at one instant (end-of-clause markers) take no time: dropped
                phonemes.append(PhonemeTiming(ipa, ms(start), ms(stop) - ms(start), mnemonic))
        words = [WordTiming(w.text, ms(a), ms(b)) for w, (a, b) in zip(self.script.words, self.words)]
        bookmarks = [BookmarkTiming(i, ms(s)) for i, s in sorted(self.bookmarks)]
        sentences = [SentenceTiming(k, ms(a), ms(b)) for k, (a, b) in enumerate(self.sentences)]
        timeline = Timeline(total, tuple(phonemes), tuple(words), tuple(bookmarks), tuple(sentences), engine)
        counts = tuple(b - a for a, b in self.sentences)
        return Synthesis(timeline, tuple(self.segments), rate, counts, tuple(sorted(self.unreported)))
