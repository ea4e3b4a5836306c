"""Audio input: the three formats, resampling, conversion through sox, silence and unreadable files."""

from __future__ import annotations

import subprocess
import wave

import numpy as np
import pytest
from poel_stt_speech import audio

from poel_core.errors import PoelError


def _tone(path, seconds=1.0, rate=16000, amplitude=8000, channels=1):
    t = np.arange(int(seconds * rate)) / rate
    mono = (amplitude * np.sin(2 * np.pi * 440 * t)).astype("<i2")  # (N,)
    frames = np.repeat(mono[:, None], channels, axis=1)  # (N, channels)
    with wave.open(str(path), "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(frames.tobytes())
    return path


def test_wav_at_another_rate_and_in_stereo_is_resampled_to_16k_mono(tmp_path):
    clip = audio.load(_tone(tmp_path / "t.wav", seconds=1.5, rate=44100, channels=2))
    assert clip.samples.dtype == np.int16 and clip.samples.ndim == 1
    assert clip.seconds == pytest.approx(1.5, abs=0.01)
    assert clip.sound_seconds() == pytest.approx(1.5, abs=0.05)


@pytest.mark.parametrize("fmt", ["flac", "aiff"])
def test_flac_and_aiff(tmp_path, fmt, say):
    src = _tone(tmp_path / "t.wav", seconds=0.8, rate=22050)
    out = tmp_path / f"t.{fmt}"
    subprocess.run(["sox", str(src), str(out)], check=True)
    clip = audio.load(out)
    assert clip.seconds == pytest.approx(0.8, abs=0.01)
    assert clip.sound_seconds() > 0.7


def test_formats_speechrecognition_cannot_read_go_through_sox(tmp_path, say):
    src = _tone(tmp_path / "t.wav", seconds=0.5)
    out = tmp_path / "float.wav"
    subprocess.run(["sox", str(src), "-e", "floating-point", "-b", "32", "-c", "4", str(out)], check=True)
    assert audio.load(out).seconds == pytest.approx(0.5, abs=0.01)


@pytest.mark.parametrize("content", [b"hello, not audio", bytes(range(256)) * 20])
def test_unreadable_files_are_a_poel_error_with_a_conversion_hint(tmp_path, content):
    path = tmp_path / "bad.wav"
    path.write_bytes(content)
    with pytest.raises(PoelError, match="cannot read bad.wav") as info:
        audio.load(path)
    assert "sox" in info.value.hint


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(PoelError, match="does not exist"):
        audio.load(tmp_path / "nope.wav")
    with pytest.raises(PoelError, match="is a directory"):
        audio.load(tmp_path)


def test_silence_is_refused_before_decoding(tmp_path):
    clip = audio.load(_tone(tmp_path / "quiet.wav", seconds=2.0, amplitude=20))  # about -64 dBFS
    with pytest.raises(PoelError, match="silent"):
        clip.require_sound()
    empty = audio.Clip(np.zeros(0, dtype=np.int16), "empty")
    with pytest.raises(PoelError, match="no audio"):
        empty.require_sound()


def test_trimming_keeps_the_sound_and_a_margin():
    quiet = np.zeros(16000, dtype=np.int16)  # 1 s
    t = np.arange(8000) / 16000
    loud = (8000 * np.sin(2 * np.pi * 300 * t)).astype(np.int16)  # 0.5 s
    clip = audio.Clip(np.concatenate([quiet, loud, quiet]), "x").trimmed(margin=0.1)
    assert clip.seconds == pytest.approx(0.5 + 2 * 0.1, abs=0.03)
    assert clip.sound_seconds() == pytest.approx(0.5, abs=0.03)


def test_recording_length_is_checked_and_a_missing_device_explains_itself():
    with pytest.raises(PoelError, match="out of range"):
        audio.record(0.01)
    try:
        clip = audio.record(0.3)
    except PoelError as exc:  # no PortAudio, no PyAudio, or no input device on this machine
        assert exc.hint
    else:  # a machine with a microphone records the asked length
        assert clip.samples.dtype == np.int16 and clip.seconds == pytest.approx(0.3, abs=0.05)


def test_an_empty_file_and_a_truncated_wav_are_refused(tmp_path):
    empty = tmp_path / "empty.wav"
    empty.write_bytes(b"")
    with pytest.raises(PoelError, match=r"is empty \(0 bytes\)"):
        audio.load(empty)
    whole = _tone(tmp_path / "whole.wav", seconds=1.0)
    cut = tmp_path / "cut.wav"
    cut.write_bytes(whole.read_bytes()[:10000])  # the header still promises 1 s of samples
    with pytest.raises(PoelError, match="is truncated") as info:
        audio.load(cut)
    assert "32000 bytes" in info.value.message
    assert audio.load(whole).seconds == pytest.approx(1.0)


def test_a_streamed_wav_with_an_unknown_length_is_read(tmp_path):
    data = bytearray(_tone(tmp_path / "t.wav", seconds=0.5).read_bytes())
    data[40:44] = (0xFFFFFFFF).to_bytes(4, "little")  # what a writer that cannot seek back leaves
    streamed = tmp_path / "streamed.wav"
    streamed.write_bytes(bytes(data))
    audio._require_complete(streamed)  # not refused as truncated
