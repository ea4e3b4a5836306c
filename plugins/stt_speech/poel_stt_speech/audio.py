"""Audio in: a file (WAV, FLAC, AIFF) or the microphone -> 16 kHz mono 16-bit samples.

Sphinx's acoustic model wants 16 kHz mono 16-bit PCM; SpeechRecognition's
``AudioFile`` reads the three formats, mixes stereo down and resamples, so
every engine here starts from the same :class:`Clip`. Files it cannot read
(float samples, more than two channels, other containers) go through sox
when sox is installed. Files that cannot be
read, and recordings with no speech-level sound in them, raise
:class:`~poel_core.errors.PoelError` before any decoder runs, so the user
hears why instead of getting an empty transcript.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from poel_core.errors import MissingDependencyError, PoelError

RATE = 16000  # Hz, what the bundled acoustic models were trained on
CONVERT_HINT = "convert it to a 16-bit WAV, e.g. with: sox INPUT -r 16000 -c 1 -b 16 OUTPUT.wav"
#: A 20 ms frame counts as sound above this RMS (about -46 dBFS of int16 full scale).
SOUND_RMS = 160.0
#: A clip needs this much sound to be worth decoding.
MIN_SOUND_SECONDS = 0.15
#: Quiet kept before and after the speech when trimming (seconds).
TRIM_MARGIN = 0.1


@dataclass(frozen=True)
class Clip:
    """Speech samples: ``samples`` is (N,) int16 at :data:`RATE` Hz, mono."""

    samples: np.ndarray
    source: str

    @property
    def seconds(self) -> float:
        return len(self.samples) / RATE

    @property
    def raw(self) -> bytes:
        """Little-endian 16-bit PCM bytes, the decoders' input."""
        return self.samples.astype("<i2").tobytes()

    def _loud_frames(self) -> np.ndarray:
        """(n,) bool: which 20 ms frames are louder than :data:`SOUND_RMS`."""
        frame = RATE // 50
        n = len(self.samples) // frame
        frames = self.samples[: n * frame].astype(np.float64).reshape(n, frame)  # (n, 320)
        return np.sqrt((frames**2).mean(axis=1)) > SOUND_RMS  # (n,)

    def sound_seconds(self) -> float:
        """Seconds of sound (frames louder than :data:`SOUND_RMS`)."""
        return float(self._loud_frames().sum()) / 50.0

    def trimmed(self, margin: float = TRIM_MARGIN) -> Clip:
        """The clip without its leading and trailing quiet, keeping ``margin`` seconds each side.

        Sphinx normalises features by their mean over the utterance, so a
        long stretch of (digital) silence shifts every speech frame and the
        first and last words are lost; trimming makes a 1 s pause before
        the purpose cost nothing.
        """
        loud = np.flatnonzero(self._loud_frames())
        if len(loud) == 0:
            return self
        frame, keep = RATE // 50, int(margin * RATE)
        start = max(0, loud[0] * frame - keep)
        stop = min(len(self.samples), (loud[-1] + 1) * frame + keep)
        return Clip(self.samples[start:stop], self.source)

    def require_sound(self) -> Clip:
        """Refuse silence: a decoder would only return nothing, or guess."""
        if self.seconds == 0.0:
            raise PoelError(f"{self.source} holds no audio samples", "record the purpose again")
        heard = self.sound_seconds()
        if heard < MIN_SOUND_SECONDS:
            raise PoelError(
                f"{self.source} is silent ({heard:.2f} s of sound in {self.seconds:.2f} s)",
                "speak louder or closer to the microphone, or check the recording level",
            )
        return self


def from_bytes(raw: bytes, rate: int, width: int, source: str) -> Clip:
    """Mono PCM bytes at any rate/width -> a 16 kHz 16-bit clip (SpeechRecognition resamples)."""
    import speech_recognition as sr

    data = sr.AudioData(raw, rate, width).get_raw_data(convert_rate=RATE, convert_width=2)
    return Clip(np.frombuffer(data, dtype="<i2").copy(), source)


def load(path: str | Path) -> Clip:
    """Read a WAV, FLAC or AIFF file (others through sox, when installed); a PoelError says how to convert."""
    try:
        import speech_recognition as sr
    except ImportError as exc:
        raise MissingDependencyError(
            f"reading audio needs SpeechRecognition: {exc}", "install it with: pip install SpeechRecognition"
        ) from exc
    p = Path(path)
    if not p.is_file():
        what = "is a directory" if p.is_dir() else "does not exist"
        raise PoelError(f"audio file {str(path)!r} {what}", "pass the path of a WAV, FLAC or AIFF file")
    _require_complete(p)
    try:
        with sr.AudioFile(str(p)) as src:
            data = sr.Recognizer().record(src)
    except Exception as exc:  # wave/aifc raise their own Error types; SR raises ValueError and AssertionError
        converted = _via_sox(p)
        if converted is None:
            why = "not PCM WAV, FLAC or AIFF, or damaged" if isinstance(exc, ValueError) else str(exc) or repr(exc)
            raise PoelError(f"cannot read {p.name} as audio ({why})", CONVERT_HINT) from None
        return converted
    raw = data.get_raw_data(convert_rate=RATE, convert_width=2)
    return Clip(np.frombuffer(raw, dtype="<i2").copy(), p.name)


def _require_complete(path: Path) -> None:
    """Refuse an empty file, and a WAV whose samples stop before its header says they end.

    Python's ``wave`` reads a cut-off WAV without complaint, so half a
    sentence would be decoded as if it were the whole purpose. A data size
    of 0 or 0xFFFFFFFF is what streaming writers leave; those are read as is.
    """
    size = path.stat().st_size
    if size == 0:
        raise PoelError(f"audio file {path.name} is empty (0 bytes)", "record the purpose again")
    with path.open("rb") as f:
        if f.read(12)[:4] != b"RIFF":
            return
        pos = 12
        while pos + 8 <= size:
            f.seek(pos)
            header = f.read(8)
            chunk, length = header[:4], int.from_bytes(header[4:], "little")
            if chunk == b"data":
                held = size - pos - 8
                if length not in (0, 0xFFFFFFFF) and length > held:
                    raise PoelError(f"audio file {path.name} is truncated: its header promises {length} bytes "
                                    f"of samples and it holds {held}", "record or copy the file again")
                return
            pos += 8 + length + (length & 1)  # chunks are padded to an even length


def _via_sox(path: Path) -> Clip | None:
    """Formats SpeechRecognition cannot read (float WAV, more than two channels, OGG ...) via sox, if present."""
    import shutil
    import subprocess

    if shutil.which("sox") is None:
        return None
    proc = subprocess.run(["sox", "-R", "-V1", str(path), "-t", "raw", "-e", "signed-integer", "-b", "16",
                           "-L", "-r", str(RATE), "-c", "1", "-"], capture_output=True, check=False)
    if proc.returncode != 0 or not proc.stdout:
        return None
    return Clip(np.frombuffer(proc.stdout, dtype="<i2").copy(), path.name)


def record(seconds: float, device: int | str | None = None) -> Clip:
    """Record from the microphone with sounddevice, or PyAudio when sounddevice is absent."""
    if not 0.2 <= seconds <= 60:
        raise PoelError(f"--seconds {seconds} is out of range", "record between 0.2 and 60 seconds")
    try:
        import sounddevice as sd
    except (ImportError, OSError) as sd_exc:  # OSError: the PortAudio library is missing
        return _record_pyaudio(seconds, device, sd_exc)
    try:
        sd.check_input_settings(device=device, channels=1, samplerate=RATE, dtype="int16")
        samples = sd.rec(int(seconds * RATE), samplerate=RATE, channels=1, dtype="int16", device=device)
        sd.wait()
    except (sd.PortAudioError, ValueError) as exc:
        raise PoelError(f"no usable microphone: {exc}",
                        "connect an input device, or pass a recording with --audio FILE") from None
    return Clip(np.asarray(samples, dtype=np.int16).reshape(-1), "microphone")


def _record_pyaudio(seconds: float, device: int | str | None, first: BaseException) -> Clip:
    try:
        import speech_recognition as sr

        mic = sr.Microphone(device_index=device if isinstance(device, int) else None, sample_rate=RATE)
    except (AttributeError, ImportError, OSError) as exc:
        raise MissingDependencyError(
            f"recording needs sounddevice or PyAudio (sounddevice: {first}; PyAudio: {exc})",
            "install the PortAudio library for sounddevice (apt-get install libportaudio2), "
            "or pip install pyaudio; or record a file and pass --audio FILE",
        ) from None
    try:
        with mic as src:
            data = sr.Recognizer().record(src, duration=seconds)
    except (OSError, AssertionError) as exc:
        raise PoelError(f"no usable microphone: {exc}",
                        "connect an input device, or pass a recording with --audio FILE") from None
    return from_bytes(data.get_raw_data(), data.sample_rate, data.sample_width, "microphone")
