"""Synthetic spoken purposes: espeak-ng speaks, sox converts, a cache keeps the files.

The speech tests and benchmark need audio of known text on any machine
without recordings in the repository; espeak-ng and sox make it in well
under a second a sentence. Files are cached by a hash of text and voice in
a temporary directory (``POEL_SPEECH_CACHE`` overrides it), so repeated
runs do not re-synthesise.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from poel_core.errors import MissingDependencyError, PoelError

CACHE_ENV = "POEL_SPEECH_CACHE"
#: Changes whenever the synthesis pipeline does, so old cache entries are not reused.
FORMAT = "espeak-sox-repeatable-1"


@dataclass(frozen=True)
class Voice:
    """espeak-ng settings.

    US English to match sphinx's acoustic model, with the Klatt formant
    synthesiser (``+klatt``): espeak's default synthesiser says "grey" so
    that sphinx hears "green" whatever the grammar, the Klatt voice does not.
    """

    name: str = "en-us+klatt"
    words_per_minute: int = 140
    pitch: int = 50
    pad_seconds: float = 0.25  # silence before and after, as a recording would have

    def key(self) -> str:
        return f"{self.name}:{self.words_per_minute}:{self.pitch}:{self.pad_seconds}"


def require_tools() -> None:
    """Fail with an install hint when espeak-ng or sox is missing."""
    missing = [t for t in ("espeak-ng", "sox") if shutil.which(t) is None]
    if missing:
        raise MissingDependencyError(
            f"synthesising speech needs {' and '.join(missing)}, which is not installed",
            f"install it: sudo apt-get install {' '.join(missing)} (make install does this when run as root)",
        )


def cache_dir() -> Path:
    """Where synthesised files live (created on first use)."""
    root = Path(os.environ.get(CACHE_ENV) or Path(tempfile.gettempdir()) / "poel-speech-cache")
    root.mkdir(parents=True, exist_ok=True)
    return root


def synthesize(text: str, voice: Voice = Voice(), directory: Path | None = None) -> Path:
    """A 16 kHz mono 16-bit WAV of ``text`` spoken by ``voice`` (cached)."""
    require_tools()
    directory = directory or cache_dir()
    digest = hashlib.sha1(f"{FORMAT}|{voice.key()}|{text}".encode()).hexdigest()[:16]
    out = directory / f"{digest}.wav"
    if out.exists():
        return out
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        raw, final = Path(tmp) / "espeak.wav", Path(tmp) / "out.wav"
        _run(["espeak-ng", "-v", voice.name, "-s", str(voice.words_per_minute), "-p", str(voice.pitch),
              "-w", str(raw), text])
        _run(["sox", "-R", str(raw), "-r", "16000", "-c", "1", "-b", "16", str(final),
              "pad", str(voice.pad_seconds), str(voice.pad_seconds)])
        final.replace(out)  # atomic: a parallel run never sees a half-written file
    return out


def _run(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise PoelError(f"{cmd[0]} failed: {proc.stderr.strip() or proc.stdout.strip()}",
                        f"check that {cmd[0]} works: {' '.join(cmd[:2])} ...")


#: Sounds that are not speech, as sox makes them: a recogniser must refuse each.
NOISES = {
    "white noise": ["synth", "2", "whitenoise", "vol", "0.3"],
    "mains hum": ["synth", "2", "sine", "50", "sine", "100", "vol", "0.5"],
    "silence": ["trim", "0", "2"],
}


def noise(kind: str, directory: Path | None = None) -> Path:
    """A 2 s 16 kHz WAV of one of :data:`NOISES` (cached)."""
    require_tools()
    if kind not in NOISES:
        raise PoelError(f"unknown noise {kind!r}", f"choose one of: {', '.join(NOISES)}")
    directory = directory or cache_dir()
    out = directory / f"noise-{kind.replace(' ', '-')}.wav"
    if not out.exists():
        with tempfile.TemporaryDirectory(dir=directory) as tmp:
            final = Path(tmp) / "out.wav"
            _run(["sox", "-R", "-n", "-r", "16000", "-c", "1", "-b", "16", str(final), *NOISES[kind]])
            final.replace(out)
    return out
