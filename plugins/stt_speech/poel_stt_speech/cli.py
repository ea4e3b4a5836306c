"""The ``listen`` and ``bench speech`` commands."""

from __future__ import annotations

import argparse
import json

from poel_core.cli.builtin import parse_options, scene_objects
from poel_core.errors import ConfigError
from poel_core.registry import get_registry
from poel_core.speech import scene_vocabulary

from .sphinx import MODES


def _speech_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--speech", default="sphinx", help="speech backend (default: sphinx)")
    p.add_argument("--mode", choices=MODES, default="scene",
                   help="scene: constrained to the scene's purposes (default); open: general language model")
    p.add_argument("--model", help="local model path for whisper or vosk")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="option passed to the speech backend (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="speech.KEY=VALUE",
                   help="a declared option of the speech backend, checked ('poel plugins' lists them; repeatable)")


def _backend(args: argparse.Namespace):
    from poel_core.options import resolve_all, split

    sets, rest = split(getattr(args, "set", []))
    if rest:
        raise ConfigError(f"--set {rest[0]!r} is not a speech option", "write it as --set speech.KEY=VALUE")
    options = {"mode": args.mode, **parse_options(args.option)}
    if args.model:
        options["model"] = args.model
    options |= resolve_all(sets, {"speech": args.speech})["speech"]
    return get_registry().create("speech", args.speech, **options)


# ---------------------------------------------------------------- listen
def listen_args(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group()
    src.add_argument("--audio", metavar="FILE", help="a WAV, FLAC or AIFF recording of the purpose")
    src.add_argument("--mic", action="store_true", help="record from the microphone")
    p.add_argument("--seconds", type=float, default=4.0, help="recording length with --mic (default: 4)")
    p.add_argument("--device", help="input device index or name for --mic")
    p.add_argument("--objects", help="scene objects whose words to listen for (as for 'poel purpose')")
    _speech_args(p)
    p.add_argument("--json", action="store_true", help="print JSON")


def listen(args: argparse.Namespace) -> int:
    from . import audio as audio_io

    if not args.audio and not args.mic:
        raise ConfigError("no audio source given", "pass --audio FILE or --mic")
    stt = _backend(args)
    if args.mic:
        device = int(args.device) if args.device and args.device.isdigit() else args.device
        clip = audio_io.record(args.seconds, device)
    else:
        clip = audio_io.load(args.audio)
    heard = stt.transcribe(clip, vocabulary=scene_vocabulary(scene_objects(args.objects, None)))
    if args.json:
        print(json.dumps(heard.to_dict() | {"backend": args.speech, "mode": args.mode,
                                            "seconds": round(clip.seconds, 3)}, indent=2))
    else:
        conf = f"  (confidence {heard.confidence:.2f})" if heard.confidence is not None else ""
        print(f"{heard.text}{conf}")
    return 0


# ---------------------------------------------------------------- bench speech
def bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--modes", default=",".join(MODES), help="comma-separated modes (default: scene,open)")
    p.add_argument("--voices", help="comma-separated espeak-ng voices NAME[:WPM] (default: en-us+klatt:140,en-us:140)")
    p.add_argument("--speech", default="sphinx", help="speech backend (default: sphinx)")
    p.add_argument("--model", help="local model path for whisper or vosk")
    p.add_argument("--interpreter", default="rule", help="interpreter that checks the objects (default: rule)")
    p.add_argument("--limit", type=int, help="only the first N phrases")
    p.add_argument("--trials", action="store_true", help="with --json, include every sentence's result")
    p.add_argument("--json", action="store_true", help="print JSON")


def bench(args: argparse.Namespace) -> int:
    from .bench import VOICES, parse_voice, run

    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        raise ConfigError(f"unknown mode(s) {bad or modes}", f"choose from: {', '.join(MODES)}")
    voices = [parse_voice(v.strip()) for v in args.voices.split(",") if v.strip()] if args.voices else list(VOICES)
    options = {"model": args.model} if args.model else {}
    report = run(modes, voices, limit=args.limit, backend=args.speech, interpreter=args.interpreter, **options)
    if args.json:
        if not args.trials:
            for r in report["runs"]:
                r.pop("trials")
        print(json.dumps(report, indent=2))
        return 0
    print(f"{report['phrases']} synthesised purpose phrasings")
    for r in report["runs"]:
        print(f"{r['voice']} / {r['mode']}: sentence accuracy {r['sentence_accuracy']:.0%}, WER {r['wer']:.3f}, "
              f"{r['cpu_realtime_factor']:.3f} s CPU ({r['realtime_factor']:.3f} s wall) per s of audio, "
              f"refused {r['refused']}, "
              f"objects right for {r['objects_right']}/{r['objects_checked']} exactly recognised, "
              f"distractors refused {r['distractors_refused']}/{r['distractors']}")
        for t in r["trials"]:
            if not t["exact"]:
                print(f"    said {t['text']!r}, heard {t['heard']!r}")
    return 0
