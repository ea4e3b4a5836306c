"""TensorBoard logging through tensorboardX's maintained ``SummaryWriter``.

A run logs scalars (every ``run.log_every`` steps) and, at each evaluation,
the goal image beside the final frame of every goal and a short animated GIF
of a few evaluation episodes. tensorboardX writes the event files (it needs
no TensorFlow or torch); it is an optional dependency (``poel-core[media]``):
without it a run still writes ``metrics.jsonl`` and says once that ``tb/`` is
skipped.

A resumed run repeats the steps after its checkpoint, so :func:`trim_after`
rewrites the existing event files without the events beyond the checkpoint's
step, as ``metrics.jsonl`` is trimmed, and every step appears once.
"""

from __future__ import annotations

import io
import itertools
import math
import os
import struct
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

_warned = False
_writers = itertools.count()


def available() -> bool:
    """True when tensorboardX can be imported."""
    try:
        import tensorboardX  # noqa: F401
    except ImportError:
        return False
    return True


def open_writer(directory: Path) -> TensorBoardLog | None:
    """A writer for ``directory``, or None (with a one-time notice) when tensorboardX is missing."""
    global _warned
    if available():
        return TensorBoardLog(directory)
    if not _warned:
        print("note: tensorboardX is not installed, so no TensorBoard files are written "
              "(pip install 'poel-core[media]')", file=sys.stderr)
        _warned = True
    return None


class TensorBoardLog:
    """Scalars, goal-vs-final images and evaluation GIFs of one run, in ``directory``."""

    def __init__(self, directory: Path) -> None:
        from tensorboardX import SummaryWriter

        directory.mkdir(parents=True, exist_ok=True)
        self.directory = directory
        # tensorboardX names the file by the second and opens it with "wb": a writer started within the same
        # second as an earlier one (a quick resume) would empty that file, so the name also carries pid and count
        # (a nanosecond clock first, zero-padded, so the files also sort in the order they were written)
        suffix = f".{time.time_ns():020d}.{os.getpid()}.{next(_writers)}"
        self.writer = SummaryWriter(logdir=str(directory), flush_secs=30, filename_suffix=suffix)

    def scalars(self, step: int, values: Mapping[str, float]) -> None:
        """One scalar per finite number in ``values`` at ``step``."""
        for tag, value in values.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
                self.writer.add_scalar(tag, float(value), int(step))
        self.writer.flush()

    def image(self, step: int, tag: str, rgb: np.ndarray) -> None:
        """An RGB image (H, W, 3) uint8."""
        self.writer.add_image(tag, np.asarray(rgb, dtype=np.uint8), int(step), dataformats="HWC")

    def gif(self, step: int, tag: str, frames: np.ndarray, fps: int = 10) -> None:
        """An animated GIF of ``frames`` (T, H, W, 3) uint8 in the images dashboard.

        TensorBoard shows a GIF-encoded image summary as a moving picture
        (tensorboardX's own ``add_video`` does the same but needs moviepy);
        the GIF is encoded by Pillow.
        """
        from tensorboardX.proto.summary_pb2 import Summary

        frames = np.asarray(frames, dtype=np.uint8)
        t, h, w, _ = frames.shape
        image = Summary.Image(height=h, width=w, colorspace=3, encoded_image_string=encode_gif(frames, fps))
        self.writer._get_file_writer().add_summary(Summary(value=[Summary.Value(tag=tag, image=image)]), int(step))

    def flush(self) -> None:
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


def encode_gif(frames: np.ndarray, fps: int = 10) -> bytes:
    """GIF bytes of ``frames`` (T, H, W, 3) uint8, looping."""
    from PIL import Image

    images = [Image.fromarray(f) for f in np.asarray(frames, dtype=np.uint8)]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return buf.getvalue()


# ---------------------------------------------------------------- trimming on resume
def _records(data: bytes) -> Iterator[bytes]:
    """The records of a TFRecord file (8-byte length, CRC, payload, CRC); stops at a torn or damaged one.

    The CRCs are checked with tensorboardX's own ``masked_crc32c``.
    """
    from tensorboardX.record_writer import masked_crc32c

    pos = 0
    while pos + 12 <= len(data):
        header = data[pos:pos + 8]
        (n,) = struct.unpack("<Q", header)
        end = pos + 12 + n + 4
        if end > len(data) or struct.unpack_from("<I", data, pos + 8)[0] != masked_crc32c(header):
            return
        payload = data[pos + 12:pos + 12 + n]
        if struct.unpack_from("<I", data, pos + 12 + n)[0] != masked_crc32c(payload):
            return
        yield payload
        pos = end


#: Suffix of a file being trimmed; one left by a kill during a trim is removed by the next trim.
_TMP = ".trim-tmp"


def trim_after(directory: Path, step: int) -> int:
    """Drop every event with a step after ``step`` from the event files in ``directory``; returns how many.

    Each file is rewritten through a temporary file and ``os.replace``, so a
    kill during the trim leaves either the old or the trimmed file. A file
    left with nothing but its version header is removed.
    """
    if not directory.is_dir() or not available():
        return 0
    from tensorboardX.proto.event_pb2 import Event
    from tensorboardX.record_writer import RecordWriter

    dropped = 0
    for left in directory.glob(f"events.out.tfevents.*{_TMP}"):  # a trim killed before its rename
        left.unlink()
    for path in sorted(p for p in directory.glob("events.out.tfevents.*") if not p.name.endswith(_TMP)):
        kept, n_events, cut = [], 0, 0
        for rec in _records(path.read_bytes()):
            event = Event.FromString(rec)
            if event.HasField("file_version"):
                kept.append(rec)
            elif event.step <= step:
                kept.append(rec)
                n_events += 1
            else:
                cut += 1
        dropped += cut
        if not n_events:
            path.unlink()
            continue
        tmp = path.with_name(path.name + _TMP)
        writer = RecordWriter(str(tmp))
        for rec in kept:
            writer.write(rec)
        writer.close()
        os.replace(tmp, path)
    return dropped


def event_steps(directory: Path) -> list[tuple[int, str]]:
    """``(step, tag)`` of every summary value in ``directory``'s event files, in file order (for checks)."""
    from tensorboardX.proto.event_pb2 import Event

    out: list[tuple[int, str]] = []
    for path in sorted(directory.glob("events.out.tfevents.*")):
        for rec in _records(path.read_bytes()):
            event = Event.FromString(rec)
            out.extend((int(event.step), v.tag) for v in event.summary.value)
    return out


def goal_vs_final(goal_image: np.ndarray, final: np.ndarray, gap: int = 2) -> np.ndarray:
    """The goal image and the final frame side by side, (H, 2W + gap, 3) uint8, a white gap between."""
    h = goal_image.shape[0]
    spacer = np.full((h, gap, 3), 255, np.uint8)
    return np.concatenate([goal_image, spacer, final], axis=1)


def log_episodes(tb: TensorBoardLog, step: int, episodes: Sequence[Any]) -> None:
    """Per goal ``goal_vs_final/<goal>`` (first episode), and ``eval_video/<goal>`` for episodes with frames."""
    seen: set[str] = set()
    for ep in episodes:
        if ep.goal not in seen:
            tb.image(step, f"goal_vs_final/{ep.goal}", goal_vs_final(ep.goal_image, ep.frames[-1]))
            seen.add(ep.goal)
        if len(ep.frames) > 1:
            tb.gif(step, f"eval_video/{ep.goal}", np.stack([goal_vs_final(ep.goal_image, f) for f in ep.frames]))
    tb.flush()
