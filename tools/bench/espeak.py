"""espeak-ng's own work on the corpus (the strict denominator of the VTTS decoder's animation side): the
engine's calls for every sentence, in a child process per voice and pass, without the speech workers'
process overhead."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from .corpus import Item
from .measuring import Timing, run_child


def child_espeak(requests_file: Path, ipa: bool) -> dict[str, Any]:
    """espeak-ng's own work: every sentence of one voice through one engine, one pass, CPU seconds.

    ``synthesize`` runs each sentence in a fresh worker process (the IPA pass with the audio, and a forked
    mnemonic pass), for determinism; this is the same engine calls with none of that process overhead: the
    engine is initialised once (its start-up is timed apart) and the sentences follow one another.
    """
    import marshal

    from mpeg4fa.speech import _espeak

    requests = marshal.loads(requests_file.read_bytes())
    first = requests[0]
    c0 = time.process_time()
    engine = _espeak.Espeak(str(first["library"]), str(first["data"]), phoneme_events=True, ipa=ipa, seed=1)
    engine.set_voice(str(first["voice"]))
    engine.set_prosody(int(first["rate"]), int(first["pitch"]))
    c1 = time.process_time()
    for request in requests:
        engine.synthesize(str(request["ssml"]), audio=ipa)
    return {"init_s": c1 - c0, "synth_s": time.process_time() - c1, "sentences": len(requests)}


def espeak_engine_seconds(items: list[Item], runs: int) -> Timing:
    """CPU seconds espeak-ng itself spends on the corpus: both passes, engine start-ups included."""
    import marshal

    from mpeg4fa.speech.engine import DEFAULT_PITCH, DEFAULT_RATE, DEFAULT_TIMEOUT_S, _request
    from mpeg4fa.speech.ssml import build_document

    timing = Timing([], [])
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for voice in sorted({it.voice for it in items}):
            requests = []
            for it in items:
                if it.voice != voice:
                    continue
                for sentence in it.script.sentences:
                    doc = build_document(it.script, sentence)
                    if doc.spoken and not sentence.pause_ms:
                        requests.append(
                            marshal.loads(_request(doc, voice, DEFAULT_RATE, DEFAULT_PITCH, DEFAULT_TIMEOUT_S))
                        )
            path = Path(tmp) / f"{voice}.marshal"
            path.write_bytes(marshal.dumps(requests))
            files.append(path)
        for _ in range(runs):
            w0 = time.perf_counter()
            total = 0.0
            for path in files:
                for ipa in (True, False):
                    r = run_child("espeak", str(path), "ipa" if ipa else "mnemonic")
                    total += r["init_s"] + r["synth_s"]
            timing.cpu.append(total)
            timing.wall.append(time.perf_counter() - w0)
    return timing
