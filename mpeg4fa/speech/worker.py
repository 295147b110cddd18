"""The synthesis worker: one job per fresh process, run as ``python -I -S worker.py`` by ``engine.py``.

A fresh process per job because espeak-ng drifts across syntheses in one process and cannot be
initialised twice (ttsi.md 4.2, 4.3).  Start-up is kept short (~20 ms): built-in modules, ``ctypes``
and ``_espeak`` only; not the mpeg4fa package (its numpy import costs ~130 ms) and not even
``json`` (~13 ms, for its regular expressions): requests and replies are ``marshal`` data, which both
ends read with the same interpreter (``sys.executable``).

Protocol: stdin holds one marshalled request dict.  stdout gets an 8-byte little-endian length, the
marshalled reply dict of that length, then for ``synth`` the PCM (``pcm_bytes`` bytes of 16-bit mono
little-endian samples).  A request the worker refuses gets ``{"ok": False, "kind": ..., "message": ...}``
and exit status 1; anything else that goes wrong exits non-zero with a traceback on stderr, which the
caller reports as a SpeechError.

``synth`` runs the text twice from the same pristine state: this process with IPA phoneme names (and the
audio), and a forked child with the engine's mnemonics.  espeak-ng gives only one of the two per
initialisation; fork copies the process before ``espeak_Initialize``, so both passes start exactly as a
fresh process would.  The two event streams must then agree in every type, sample, position and length,
which proves the names belong to the same phonemes; they are merged into ``(ipa, mnemonic)`` values.
"""

from __future__ import annotations

import ctypes
import marshal
import os
import sys

if __package__:
    from . import _espeak
else:  # run as a script: the package is not imported, so load the binding beside this file
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import _espeak  # type: ignore[import-not-found, no-redef]

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

_REFUSED = 1


def _alarm(seconds: int) -> None:
    """SIGALRM (default action: terminate) in ``seconds``, 0 = never.

    Through libc: the ``signal`` module would add ~5 ms to every start-up (it imports enum).
    """
    ctypes.CDLL(None).alarm(max(0, seconds))


class _Refused(Exception):
    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


def _engine(request: dict[str, Any], *, events: bool, ipa: bool) -> _espeak.Espeak:
    try:
        engine = _espeak.Espeak(
            str(request["library"]),
            str(request["data"]),
            phoneme_events=events,
            ipa=ipa,
            seed=int(request.get("seed", 1)),
        )
        if "voice" in request:
            engine.set_voice(str(request["voice"]))
            engine.set_prosody(int(request["rate"]), int(request["pitch"]))
    except _espeak.EspeakFailure as e:
        raise _Refused(e.kind, str(e)) from None
    return engine


def _synthesize(request: dict[str, Any], *, ipa: bool, audio: bool) -> tuple[_espeak.Espeak, list[Any], bytes]:
    engine = _engine(request, events=True, ipa=ipa)
    try:
        events, pcm = engine.synthesize(str(request["ssml"]), audio=audio)
    except _espeak.EspeakFailure as e:
        raise _Refused(e.kind, str(e)) from None
    return engine, events, pcm


def _mnemonic_child(request: dict[str, Any], fd: int) -> None:
    """The forked child: the mnemonic pass, its events (or its error) marshalled on ``fd``.  Never returns."""
    status = 0
    try:
        # Let go of the caller's stdout/stderr pipes: if this process outlived the worker, the caller
        # would wait for their end of file.
        null = os.open(os.devnull, os.O_RDWR)
        os.dup2(null, 1)
        os.dup2(null, 2)
        _alarm(int(request.get("deadline_s", 0)))
        with os.fdopen(fd, "wb") as out:
            try:
                _, events, _ = _synthesize(request, ipa=False, audio=False)
                reply: Any = {"events": events}
            except Exception as e:  # noqa: BLE001 - reported to the worker, which reports it
                reply = {"error": f"{type(e).__name__}: {e}"}
                status = 3
            out.write(marshal.dumps(reply))
    except BaseException:  # noqa: BLE001 - the child must never unwind into the worker's code
        status = 4
    finally:
        os._exit(status)


def _merge(ipa_events: list[Any], mnemonic_events: list[Any]) -> list[Any]:
    if len(ipa_events) != len(mnemonic_events):
        raise RuntimeError(f"the IPA and mnemonic passes disagree: {len(ipa_events)} != {len(mnemonic_events)} events")
    merged = []
    for a, b in zip(ipa_events, mnemonic_events):
        if a[:4] != b[:4] or (a[0] != _espeak.EVENT_PHONEME and a[4] != b[4]):
            raise RuntimeError(f"the IPA and mnemonic passes disagree: {a} != {b}")
        merged.append(a[:4] + ((a[4], b[4]),) if a[0] == _espeak.EVENT_PHONEME else a)
    return merged


def _synth_job(request: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
    if not hasattr(os, "fork"):
        raise _Refused("engine", "the espeak-ng worker needs os.fork (a POSIX system)")
    read_fd, write_fd = os.pipe()
    child = os.fork()
    if child == 0:
        os.close(read_fd)
        _mnemonic_child(request, write_fd)
    os.close(write_fd)
    with os.fdopen(read_fd, "rb") as pipe:
        try:
            engine, events, pcm = _synthesize(request, ipa=True, audio=True)
        finally:
            names = pipe.read()  # also lets a child blocked on a full pipe finish
            _, status = os.waitpid(child, 0)
    reply = marshal.loads(names) if names else {}
    if status != 0 or "events" not in reply:
        raise RuntimeError(f"the mnemonic pass failed (wait status {status:#x}): {reply.get('error', 'no reply')}")
    events = _merge(events, reply["events"])
    if sys.byteorder != "little":
        from array import array  # only here: it imports collections.abc (~2 ms)

        samples = array("h", pcm)
        samples.byteswap()
        pcm = samples.tobytes()
    header = {
        "ok": True,
        "version": engine.version(),
        "sample_rate": engine.sample_rate,
        "samples": len(pcm) // 2,
        "pcm_bytes": len(pcm),
        "events": events,
    }
    return header, pcm


def _voices_job(request: dict[str, Any]) -> dict[str, Any]:
    engine = _engine(request, events=False, ipa=False)
    return {
        "ok": True,
        "version": engine.version(),
        "sample_rate": engine.sample_rate,
        "voices": engine.list_voices(variants=bool(request.get("variants", False))),
    }


def _write(header: dict[str, Any], pcm: bytes = b"") -> None:
    data = marshal.dumps(header)
    out = sys.stdout.buffer
    out.write(len(data).to_bytes(8, "little") + data)
    out.write(pcm)
    out.flush()


def main() -> int:
    try:
        try:
            request = marshal.loads(sys.stdin.buffer.read())
        except (EOFError, ValueError, TypeError):
            raise _Refused("request", "the request is not marshal data") from None
        if not isinstance(request, dict) or request.get("op") not in ("synth", "voices"):
            raise _Refused("request", "expected a request dict with op 'synth' or 'voices'")
        # A self-destruct in case the caller died and nobody is left to kill us on timeout.
        _alarm(int(request.get("deadline_s", 0)))
        if request["op"] == "synth":
            header, pcm = _synth_job(request)
        else:
            header, pcm = _voices_job(request), b""
    except (_Refused, KeyError, TypeError, ValueError) as e:
        _write({"ok": False, "kind": e.kind if isinstance(e, _Refused) else "request", "message": str(e)})
        return _REFUSED
    _write(header, pcm)
    return 0


if __name__ == "__main__":
    sys.exit(main())
