"""Evaluation videos: the goal image beside the episode's frames, success marked, encoded by imageio.

A *media directory* holds what one evaluation recorded, in one format for
``poel eval RUN --video DIR`` and for the evaluations during training
(``RUN/media/step_<step>/``), so ``poel report`` reads both::

    DIR/videos.json              manifest: run, step, format, and one entry per episode
    DIR/<goal>_goal.png          the scene in the goal's target state
    DIR/<goal>_ep<k>_final.png   the episode's final frame
    DIR/<goal>_ep<k>.mp4|.gif    the filmed episodes: goal | frame, a caption bar with the outcome

MP4 (H.264, yuv420p) is written through imageio's FFMPEG plugin with the
ffmpeg binary that the imageio-ffmpeg wheel ships; GIF through imageio's
Pillow plugin. Both are the optional ``poel-core[media]`` dependency.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import ConfigError

from ..run.evaluate import EpisodeMedia, Goal

FORMATS = ("mp4", "gif")
MANIFEST = "videos.json"
FPS = 10
HOLD_S = 1.0  # the final frame is held this long, so the outcome can be seen
BAR = 16  # caption bar height in pixels
GAP = 8  # white gap between the goal image and the frame
SUCCESS_RGB = (20, 140, 50)
FAIL_RGB = (190, 30, 30)


def _even16(n: int) -> int:
    """``n`` rounded up to a multiple of 16 (H.264 macro blocks; no rescaling by ffmpeg)."""
    return -(-n // 16) * 16


def compose(goal_image: np.ndarray, frame: np.ndarray, caption: str, success: bool, t: int | None) -> np.ndarray:
    """One video frame (H', W', 3) uint8: goal image | frame, and below them a caption bar.

    The bar is green for a successful episode and red for a failed one, and
    names the goal, the step and the outcome, so each frame says what the
    episode was asked and whether it got there.
    """
    from PIL import Image, ImageDraw

    h, w = frame.shape[:2]
    width, height = _even16(2 * w + GAP), _even16(h + BAR)
    canvas = np.full((height, width, 3), 255, np.uint8)
    canvas[:h, :w] = goal_image
    canvas[:h, w + GAP:2 * w + GAP] = frame
    colour = SUCCESS_RGB if success else FAIL_RGB
    canvas[h:, :] = colour
    image = Image.fromarray(canvas)
    draw = ImageDraw.Draw(image)
    step = f" t={t}" if t is not None else ""
    draw.text((3, h + 2), f"{caption}{step}: {'SUCCESS' if success else 'failed'}", fill="white")
    draw.rectangle((0, 0, 27, 11), fill=(0, 0, 0))
    draw.text((2, 0), "goal", fill="white")
    return np.asarray(image)


def episode_frames(media: EpisodeMedia, fps: int = FPS) -> np.ndarray:
    """The composed frames of one episode (T + hold, H', W', 3), the final frame held ``HOLD_S`` seconds."""
    caption = f"{media.goal} ep{media.episode}"
    frames = [compose(media.goal_image, f, caption, media.success, t) for t, f in enumerate(media.frames)]
    frames += [frames[-1]] * int(HOLD_S * fps)
    return np.stack(frames)


def write_video(path: Path, frames: np.ndarray, fps: int = FPS) -> Path:
    """Encode ``frames`` (T, H, W, 3) uint8 as MP4 or GIF by ``path``'s suffix (through a temporary file)."""
    try:
        import imageio.v3 as iio
    except ImportError:
        raise ConfigError("writing videos needs imageio and imageio-ffmpeg",
                          "pip install 'poel-core[media]'") from None
    fmt = path.suffix.lstrip(".")
    if fmt not in FORMATS:
        raise ConfigError(f"unknown video format {fmt!r}", f"choose one of: {', '.join(FORMATS)}")
    tmp = path.with_name(".tmp_" + path.name)
    if fmt == "mp4":
        iio.imwrite(tmp, frames, plugin="FFMPEG", extension=".mp4", fps=fps, codec="libx264",
                    pixelformat="yuv420p", macro_block_size=16, ffmpeg_log_level="error")
    else:
        iio.imwrite(tmp, frames, plugin="pillow", extension=".gif", duration=int(1000 / fps), loop=0)
    os.replace(tmp, path)
    return path


def _png(path: Path, rgb: np.ndarray) -> str:
    from PIL import Image

    Image.fromarray(rgb).save(path)
    return path.name


@dataclass
class MediaRecorder:
    """A :class:`poel_trainer.run.evaluate.Recorder` that keeps every episode it is given, for :func:`save`.

    ``film``: which episodes get every frame, as ``(goal_index, goal, episode) -> bool``;
    by default every episode.
    """

    size: int | None = None
    chooser: Callable[[int, Goal, int], bool] | None = None
    episodes: list[EpisodeMedia] = field(default_factory=list)

    def film(self, goal_index: int, goal: Goal, episode: int) -> bool:
        return True if self.chooser is None else bool(self.chooser(goal_index, goal, episode))

    def add(self, media: EpisodeMedia) -> None:
        self.episodes.append(media)


def first_of_each_category(limit: int = 4) -> Callable[[int, Goal, int], bool]:
    """A chooser that films the first episode of the first goal of each category (at most ``limit``)."""
    seen: dict[str, int] = {}

    def choose(goal_index: int, goal: Goal, episode: int) -> bool:
        if episode != 0:
            return False
        if goal.category not in seen and len(seen) < limit:
            seen[goal.category] = goal_index
        return seen.get(goal.category) == goal_index

    return choose


def encoder_available() -> bool:
    """True when imageio and its ffmpeg binary (imageio-ffmpeg) can be imported."""
    try:
        import imageio.v3  # noqa: F401
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


def prepare_dir(directory: str | Path) -> Path:
    """Create ``directory`` (a clear error when it cannot be), so a bad path fails before the evaluation."""
    out = Path(directory)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create video directory {str(out)!r}: {exc.strerror or exc}",
                          "choose a directory you can write to") from None
    return out


def save(directory: str | Path, episodes: Sequence[EpisodeMedia], fmt: str | None = "mp4",
         info: dict[str, Any] | None = None) -> Path:
    """Write a media directory (see the module docstring); returns the manifest's path.

    A video is written for each episode with more than its final frame
    (none when ``fmt`` is None). The manifest is written last, so a
    directory with a manifest is complete.
    """
    if fmt is not None and fmt not in FORMATS:
        raise ConfigError(f"unknown video format {fmt!r}", f"choose one of: {', '.join(FORMATS)}")
    out = prepare_dir(directory)
    entries, goal_pngs = [], {}
    for ep in episodes:
        if ep.goal not in goal_pngs:
            goal_pngs[ep.goal] = _png(out / f"{ep.goal}_goal.png", ep.goal_image)
        stem = f"{ep.goal}_ep{ep.episode}"
        video = None
        if fmt is not None and len(ep.frames) > 1:
            video = write_video(out / f"{stem}.{fmt}", episode_frames(ep)).name
        entries.append({"goal": ep.goal, "category": ep.category, "episode": ep.episode, "success": bool(ep.success),
                        "frames": int(len(ep.frames)), "size": list(ep.frames.shape[1:3]),
                        "goal_image": goal_pngs[ep.goal], "final_frame": _png(out / f"{stem}_final.png", ep.frames[-1]),
                        "video": video})
    manifest = out / MANIFEST
    tmp = manifest.with_suffix(".tmp")
    tmp.write_text(json.dumps({**(info or {}), "format": fmt, "fps": FPS, "hold_frames": int(HOLD_S * FPS),
                               "episodes": entries}, indent=2))
    os.replace(tmp, manifest)
    return manifest


def load(directory: str | Path) -> dict[str, Any] | None:
    """A media directory's manifest (with ``dir`` set to its path), or None when it has none."""
    path = Path(directory) / MANIFEST
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError:
        return None
    data["dir"] = str(path.parent)
    return data


def latest_training_media(run_dir: str | Path) -> dict[str, Any] | None:
    """The newest complete ``RUN/media/step_*`` recorded by an evaluation during training."""
    media = Path(run_dir) / "media"
    for d in sorted(media.glob("step_*"), reverse=True) if media.is_dir() else []:
        found = load(d)
        if found is not None:
            return found
    return None


def save_training(run_dir: str | Path, step: int, episodes: Sequence[EpisodeMedia], log: Any) -> Path:
    """An evaluation during training: ``RUN/media/step_<step>/`` (MP4s when imageio is installed) and TensorBoard.

    ``log`` is the run's :class:`poel_trainer.run.metrics.MetricsLog`.
    """
    log.episodes(step, episodes)
    fmt = "mp4" if encoder_available() else None
    return save(Path(run_dir) / "media" / f"step_{step:010d}", episodes, fmt, {"run": str(run_dir), "step": step})
