"""``mpeg4fa voices``: the voices (and variants) espeak-ng offers."""

from __future__ import annotations

import argparse
import json
import sys

from ..speech import engine_info, list_voices


def run(args: argparse.Namespace) -> int:
    voices = list_voices()
    info = engine_info()
    if args.json:
        doc = {
            "engine": {
                "name": info.name,
                "version": info.version,
                "sample_rate": info.sample_rate,
                "espeakng_loader": info.loader_version,
            },
            "voices": [
                {
                    "name": v.name,
                    "description": v.description,
                    "identifier": v.identifier,
                    "languages": list(v.languages),
                    "gender": v.gender,
                    "variant": v.variant,
                }
                for v in voices
            ],
        }
        sys.stdout.write(json.dumps(doc, indent=2, ensure_ascii=False) + "\n")
        return 0
    lines = [f"{info.name} {info.version} (espeakng-loader {info.loader_version}), {info.sample_rate} Hz"]
    plain = [v for v in voices if not v.variant]
    variants = [v for v in voices if v.variant]
    width = max((len(v.name) for v in voices), default=4)
    lines.append("--voice takes a voice or one of its languages (en-gb: the voice that lists it first)")
    lines.append(f"{'voice'.ljust(width)}  {'languages'.ljust(16)}  {'gender'.ljust(11)}  description")
    for v in plain:
        lines.append(f"{v.name.ljust(width)}  {' '.join(v.languages).ljust(16)}  {v.gender.ljust(11)}  {v.description}")
    if variants:
        lines.append("")
        lines.append("variants, appended to a voice (e.g. --voice en-us+f3):")
        for v in variants:
            lines.append(f"{v.name.ljust(width)}  {''.ljust(16)}  {v.gender.ljust(11)}  {v.description}")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "voices",
        help="list the espeak-ng voices for speak --voice",
        description="List the voices and voice variants of the bundled espeak-ng.",
    )
    p.add_argument("--json", action="store_true", help="machine-readable listing")
    p.set_defaults(run=run)
