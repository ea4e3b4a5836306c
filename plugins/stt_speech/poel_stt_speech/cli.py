"""The ``listen`` and ``bench speech`` commands."""

from __future__ import annotations

import argparse
import json

from poel_core.cli.builtin import parse_options, scene_objects
from poel_core.errors import ConfigError
from poel_core.registry import get_registry
from poel_core.speech import scene_vocabulary

from .sphinx import MODES

#: The backend ``poel listen`` uses without --speech: the best of ``poel bench speech`` (see the README).
DEFAULT_SPEECH = "whisper"
#: Backends that load a model the user may name (``--model``).
MODEL_BACKENDS = ("whisper", "vosk")


def _speech_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--speech", default=DEFAULT_SPEECH, help=f"speech backend (default: {DEFAULT_SPEECH})")
    p.add_argument("--mode", choices=MODES, default="scene",
                   help="scene: decoding shaped by the scene's words (default); open: the engine's general model")
    p.add_argument("--model", help="local model for whisper (a CTranslate2 folder; default: bundled tiny.en) "
                                   "or vosk")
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
    p.add_argument("--interpreter", default="rule",
                   help="interpreter that says which objects the heard purpose is about (default: rule)")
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
    objects = scene_objects(args.objects, None)
    heard = stt.transcribe(clip, vocabulary=scene_vocabulary(objects))
    meaning = get_registry().create("interpreter", args.interpreter).interpret(heard.text, objects)
    if args.json:
        print(json.dumps(heard.to_dict() | {"backend": args.speech, "mode": args.mode,
                                            "seconds": round(clip.seconds, 3), "relevant": list(meaning.relevant),
                                            "rationale": meaning.rationale}, indent=2))
    else:
        conf = f"  (confidence {heard.confidence:.2f})" if heard.confidence is not None else ""
        print(f"{heard.text}{conf}")
        print(f"relevant: {', '.join(meaning.relevant) or 'none'}  ({meaning.rationale})")
    return 0


# ---------------------------------------------------------------- bench speech
def bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--modes", default=",".join(MODES), help="comma-separated modes (default: scene,open)")
    p.add_argument("--voices", help="comma-separated espeak-ng voices NAME[:WPM] "
                                    "(default: en-us+klatt:140,en-us:140,en-gb+f3:140)")
    p.add_argument("--speech", help="comma-separated speech backends (default: every installed one)")
    p.add_argument("--model", help="local model for the backends that load one (whisper, vosk)")
    p.add_argument("--set", action="append", default=[], metavar="speech.KEY=VALUE",
                   help="a declared option of the one backend --speech names, e.g. --speech whisper "
                        "--set speech.grammar=false (repeatable)")
    p.add_argument("--interpreter", default="rule", help="interpreter that checks the objects (default: rule)")
    p.add_argument("--limit", type=int, help="only the first N phrases of each group, and N distractors")
    p.add_argument("--trials", action="store_true", help="with --json, include every sentence's result")
    p.add_argument("--json", action="store_true", help="print JSON")


def bench(args: argparse.Namespace) -> int:
    import sys

    from .bench import VOICES, parse_voice, run

    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        raise ConfigError(f"unknown mode(s) {bad or modes}", f"choose from: {', '.join(MODES)}")
    voices = [parse_voice(v.strip()) for v in args.voices.split(",") if v.strip()] if args.voices else list(VOICES)
    backends = [b.strip() for b in args.speech.split(",") if b.strip()] if args.speech else None
    for name in backends or ():
        get_registry().get("speech", name)  # an unknown name fails now, with the list of names
    options = {b: {"model": args.model} for b in MODEL_BACKENDS} if args.model else {}
    if args.set:
        from poel_core.options import resolve_all, split

        sets, rest = split(args.set)
        if rest:
            raise ConfigError(f"--set {rest[0]!r} is not a speech option", "write it as --set speech.KEY=VALUE")
        if not backends or len(backends) != 1:
            raise ConfigError("--set speech.KEY=VALUE needs exactly one backend in --speech",
                              "e.g. --speech whisper --set speech.grammar=false")
        options.setdefault(backends[0], {}).update(resolve_all(sets, {"speech": backends[0]})["speech"])
    report = run(modes, voices, limit=args.limit, backends=backends, backend_options=options,
                 interpreter=args.interpreter, progress=lambda line: print(line, file=sys.stderr, flush=True))
    if args.json:
        if not args.trials:
            for r in report["runs"]:
                r.pop("trials")
        print(json.dumps(report, indent=2))
        return 0
    print(f"{report['phrases']} purposes ({report['grammar_phrases']} in the scene grammar, "
          f"{report['free_phrases']} in free words), voices: {', '.join(report['voices'])}")
    for name, why in report["skipped"].items():
        print(f"{name}: not measured ({why})")
    print("backend  mode   grammar: sent  WER    objects | free: sent  WER    objects | distractors | RTF cpu (wall)")
    for r in report["summary"]:
        cells = []
        for group in ("grammar", "free"):
            g = r.get(group)
            cells.append(f"{g['sentence_accuracy']:5.0%} {g['wer']:6.3f} {g['object_accuracy']:6.0%}" if g
                         else " " * 20)
        refused = "-" if r["distractors_refused"] is None else f"{r['distractors_refused']:.0%}"
        print(f"{r['backend']:8} {r['mode']:6} {cells[0]:>24} | {cells[1]:>20} | {refused:>11} | "
              f"{r['cpu_realtime_factor']:.3f} ({r['realtime_factor']:.3f})")
    if report["best"]:
        print(f"best: {report['best']['backend']} / {report['best']['mode']} (score {report['best']['score']:.3f}: "
              "mean of the two object accuracies and the distractor refusal rate)")
    return 0
