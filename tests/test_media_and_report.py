"""TensorBoard media, evaluation videos and the report page, on a real (random-agent) PyBullet run.

The report test renders the page in Debian's headless Chromium (``make test``
installs the ``chromium`` package) and compares what the browser drew in the
figure and table regions with the images the page embeds.
"""

from __future__ import annotations

import base64
import io
import itertools
import json
import re
import shutil
import struct
import subprocess
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image
from poel_trainer.report import video
from poel_trainer.run import RunOptions, run
from poel_trainer.run import tensorboard as tb
from poel_trainer.run.evaluate import EpisodeMedia
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from poel_core.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
GOALS = ["posture_home", "posture_left", "reach_blue", "push_blue_0", "place_blue_left_box_over"]
EPISODE_LENGTH = 20  # the smoke preset's


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> Path:
    """60 random-agent steps on PyBullet, evaluated (with media) at the end on five goals."""
    logdir = tmp_path_factory.mktemp("media") / "run"
    run(RunOptions(sim="pybullet", agent="random", preset="smoke", steps=60, logdir=str(logdir), progress=False,
                   overrides=[f"run.eval_goals={json.dumps(GOALS)}"]))
    return logdir


@pytest.fixture(scope="module")
def videos(smoke_run) -> Path:
    """``poel eval RUN --episodes 2 --video RUN/videos`` through the CLI entry point."""
    assert main(["eval", str(smoke_run), "--episodes", "2", "--video", str(smoke_run / "videos")]) == 0
    return smoke_run / "videos"


# ---------------------------------------------------------------- TensorBoard
def _accumulator(directory: Path) -> EventAccumulator:
    acc = EventAccumulator(str(directory), size_guidance={"scalars": 0, "images": 0})
    acc.Reload()
    return acc


def test_evaluation_media_is_readable_by_tensorboards_own_reader(smoke_run):
    acc = _accumulator(smoke_run / "tb")
    images = set(acc.Tags()["images"])
    assert {f"goal_vs_final/{g}" for g in GOALS} <= images
    # one filmed episode per category: the first goal of posture, reaching, pushing, pick & place
    assert {t for t in images if t.startswith("eval_video/")} == {
        "eval_video/posture_home", "eval_video/reach_blue", "eval_video/push_blue_0",
        "eval_video/place_blue_left_box_over"}
    pair = acc.Images("goal_vs_final/reach_blue")[0]
    assert pair.step == 60
    png = Image.open(io.BytesIO(pair.encoded_image_string))
    assert png.size == (2 * 64 + 2, 64)  # goal | 2 px gap | final frame, at the scene camera's 64 px
    gif = Image.open(io.BytesIO(acc.Images("eval_video/reach_blue")[0].encoded_image_string))
    assert gif.format == "GIF" and gif.n_frames == EPISODE_LENGTH + 1
    assert [e.step for e in acc.Scalars("eval/all")] == [60]
    manifest = json.loads((smoke_run / "media" / "step_0000000060" / "videos.json").read_text())
    assert [e["goal"] for e in manifest["episodes"]] == GOALS


def test_trim_drops_later_events_and_a_torn_record(tmp_path):
    log = tb.TensorBoardLog(tmp_path)
    for step in range(1, 6):
        log.scalars(step, {"loss": float(step), "nan": float("nan")})
    log.image(4, "img", np.zeros((8, 8, 3), np.uint8))
    log.close()
    path = next(tmp_path.glob("events.out.tfevents.*"))
    with open(path, "ab") as f:  # what a kill mid-write leaves: a header promising more bytes than follow
        f.write(struct.pack("<Q", 1000) + b"\0" * 20)
    assert tb.trim_after(tmp_path, 3) == 3  # the scalars of steps 4 and 5 and the image of step 4
    acc = _accumulator(tmp_path)
    assert [e.step for e in acc.Scalars("loss")] == [1, 2, 3]
    assert "nan" not in acc.Tags()["scalars"] and acc.Tags()["images"] == []
    assert sorted({s for s, _ in tb.event_steps(tmp_path)}) == [1, 2, 3]


def test_a_trim_killed_before_its_rename_does_not_block_the_next_one(tmp_path):
    log = tb.TensorBoardLog(tmp_path)
    for step in range(1, 6):
        log.scalars(step, {"loss": float(step)})
    log.close()
    path = next(tmp_path.glob("events.out.tfevents.*"))
    shutil.copy(path, path.with_name(path.name + tb._TMP))  # what a SIGKILL inside a trim leaves
    assert tb.trim_after(tmp_path, 2) == 3
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    assert [e.step for e in _accumulator(tmp_path).Scalars("loss")] == [1, 2]


def test_a_writer_started_in_the_same_second_keeps_the_earlier_file(tmp_path, monkeypatch):
    monkeypatch.setattr(tb, "_writers", itertools.count(9))  # writer 9 then 10: a plain counter sorts "10" first
    for step in (1, 2):  # as a resume right after a stop: tensorboardX alone would reuse the name and empty it
        log = tb.TensorBoardLog(tmp_path)
        log.scalars(step, {"x": float(step)})
        log.close()
    assert [e.step for e in _accumulator(tmp_path).Scalars("x")] == [1, 2]


# ---------------------------------------------------------------- videos
def test_eval_video_writes_one_decodable_video_per_goal_episode(videos):
    manifest = json.loads((videos / "videos.json").read_text())
    episodes = manifest["episodes"]
    assert [(e["goal"], e["episode"]) for e in episodes] == [(g, k) for g in GOALS for k in (0, 1)]
    hold = manifest["hold_frames"]
    for e in episodes:
        frames = iio.imread(videos / e["video"], plugin="FFMPEG")
        assert frames.shape == (EPISODE_LENGTH + 1 + hold, 144, 272, 3), e["video"]  # 128 px goal | frame, bar
        bar = frames[-1, 134:140, 200:260].reshape(-1, 3).mean(0)  # caption bar, right of the text
        expected = video.SUCCESS_RGB if e["success"] else video.FAIL_RGB
        assert np.abs(bar - expected).max() < 40, (e["video"], bar)
        assert Image.open(videos / e["goal_image"]).size == (128, 128)
        # the video's goal half is the goal image; its final frame is the saved final frame (lossy codec)
        goal = np.asarray(Image.open(videos / e["goal_image"]), dtype=float)
        final = np.asarray(Image.open(videos / e["final_frame"]), dtype=float)
        assert np.abs(frames[-1, :128, :128] - goal).mean() < 8
        assert np.abs(frames[-1, :128, 136:264] - final).mean() < 8


def test_gif_format_and_bad_video_input(smoke_run, tmp_path, capsys):
    out = tmp_path / "gif"
    assert main(["eval", str(smoke_run), "--video", str(out), "--video-format", "gif", "--video-size", "64"]) == 0
    gif = Image.open(out / "reach_blue_ep0.gif")
    assert gif.size == (144, 80)  # 64 px goal | frame; every frame differs (its caption names the step) ...
    assert gif.n_frames == EPISODE_LENGTH + 1
    durations = []
    for i in range(gif.n_frames):
        gif.seek(i)
        durations.append(gif.info["duration"])
    assert sum(durations) == (EPISODE_LENGTH + 1 + video.HOLD_S * video.FPS) * 1000 / video.FPS  # ... but the held
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["eval", str(smoke_run), "--video", str(blocker / "sub")]) == 2
    assert main(["eval", str(smoke_run), "--video", str(tmp_path / "v"), "--video-size", "4"]) == 2
    err = capsys.readouterr().err
    assert "cannot create video directory" in err and "--video-size 4" in err
    assert not (tmp_path / "v").exists()


def test_compose_marks_the_outcome():
    img = np.zeros((32, 32, 3), np.uint8)
    ep = EpisodeMedia("reach_blue", "reaching", 0, True, img, np.zeros((3, 32, 32, 3), np.uint8))
    frames = video.episode_frames(ep)
    assert frames.shape == (3 + 10, 48, 80, 3)  # 2 x 32 + 8 gap -> 80; 32 + 16 bar -> 48
    assert tuple(frames[0, 45, 70]) == video.SUCCESS_RGB
    failed = video.compose(img, img, "x", False, 0)
    assert tuple(failed[45, 70]) == video.FAIL_RGB


# ---------------------------------------------------------------- report
_PROBE = """<script>
window.addEventListener("load", async () => {
  const v = document.querySelector("video");
  if (v && v.readyState < 2) await new Promise(r => { v.onloadeddata = r; v.onerror = r; setTimeout(r, 4000); });
  const box = s => { const e = document.querySelector(s); if (!e) return null; const r = e.getBoundingClientRect();
    return {x: r.x + scrollX, y: r.y + scrollY, w: r.width, h: r.height, nw: e.naturalWidth || 0}; };
  const out = {height: document.documentElement.scrollHeight, curves: box("#curves img"), focus: box("#focus img"),
    groups: box("#groups"), goals: box("#goals"), goal: box("img.goal"), final: box("img.final"),
    rows: document.querySelectorAll("#goals tr").length,
    video: v ? {w: v.videoWidth, h: v.videoHeight, ready: v.readyState} : null};
  const pre = document.createElement("pre"); pre.id = "probe"; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def _chromium(*args: str) -> str:
    exe = shutil.which("chromium")
    assert exe, "Debian's chromium is not installed ('make test' installs it: apt-get install chromium)"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--force-device-scale-factor=1",
           "--mute-audio", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True).stdout


def _data_image(page: str, element_id: str) -> Image.Image:
    """The PNG embedded in the ``<figure id=element_id>`` of the page."""
    m = re.search(rf'<figure id="{element_id}"><img[^>]*src="data:image/png;base64,([^"]+)"', page)
    return Image.open(io.BytesIO(base64.b64decode(m.group(1)))).convert("RGB")


def _crop(shot: Image.Image, box: dict) -> np.ndarray:
    x, y, w, h = (round(box[k]) for k in ("x", "y", "w", "h"))
    return np.asarray(shot.crop((x, y, x + w, y + h)).convert("RGB"), dtype=float)


def test_report_renders_figures_table_and_video_in_headless_chromium(smoke_run, videos, tmp_path):
    out = tmp_path / "report.html"
    assert main(["report", str(smoke_run), "-o", str(out)]) == 0
    page = out.read_text()
    probe_page = tmp_path / "probe.html"
    probe_page.write_text(page.replace("</body>", _PROBE + "</body>"))
    dom = _chromium("--window-size=1300,1000", "--virtual-time-budget=8000", "--dump-dom", probe_page.as_uri())
    layout = json.loads(re.search(r'<pre id="probe">([^<]+)</pre>', dom).group(1))
    shot_path = tmp_path / "shot.png"
    _chromium(f"--window-size=1300,{layout['height']}", f"--screenshot={shot_path}", out.as_uri())
    shot = Image.open(shot_path).convert("RGB")
    for fig in ("curves", "focus"):
        box = layout[fig]
        source = _data_image(page, fig)
        assert box["nw"] == source.size[0], f"{fig}: the browser could not decode the embedded figure"
        drawn = _crop(shot, box)
        expected = np.asarray(source.resize(drawn.shape[1::-1], Image.BILINEAR), dtype=float)
        assert drawn.std() > 20, f"{fig} region is blank"
        # measured: 0.8 and 0.0 here; the other figure in the same box differs by 9, a white box by 4 to 6
        assert np.abs(drawn - expected).mean() < 3, f"{fig}: the screenshot does not show the figure"
    assert layout["rows"] == 1 + 24  # header + the 24 goals
    # first row: posture_home's goal image and final frame, 128 px shown at 96 px (measured: 0.9 and 0.8 here;
    # posture_left's goal image, the nearest wrong picture, differs by 3.5)
    for key, name in (("goal", "posture_home_goal.png"), ("final", "posture_home_ep0_final.png")):
        source = Image.open(videos / name).convert("RGB").resize((96, 96), Image.NEAREST)
        assert np.abs(_crop(shot, layout[key]) - np.asarray(source, dtype=float)).mean() < 2, key
    table = _crop(shot, layout["groups"])
    assert (table.mean(2) < 100).mean() > 0.01, "no text in the results table"
    assert layout["video"] == {"w": 272, "h": 144, "ready": layout["video"]["ready"]}
    assert layout["video"]["ready"] >= 2, "the browser did not decode the embedded MP4"


def test_report_falls_back_to_the_training_evaluations_media(smoke_run, tmp_path):
    from poel_trainer.report.page import build

    bare = tmp_path / "run"
    shutil.copytree(smoke_run, bare, ignore=shutil.ignore_patterns("videos", "replay", "checkpoints"))
    page = build(bare)
    assert "step_0000000060: 5 episodes, 4 videos" in page  # the first episode of one goal per category
    assert page.count("<video ") == 4 and page.count('class="px final"') == len(GOALS)


def test_report_of_the_committed_grid(tmp_path):
    grid = ROOT / "docs" / "results" / "grid-cpu-100k"
    out = tmp_path / "grid.html"
    assert main(["report", str(grid), "-o", str(out)]) == 0
    page = out.read_text()
    runs = re.search(r'<table id="runs">.*?</table>', page, re.S).group(0)
    assert runs.count("<tr><td>lexa</td>") == 3 and runs.count("<tr><td>poel [blue_cube]</td>") == 3
    assert page.count('class="px goal"') == 24  # goal images rendered by PyBullet (an export has no frames)
    seeds = [json.loads(sorted((grid / f"lexa-s{s}" / "eval").glob("step_*.json"))[-1].read_text())["goals"]
             for s in range(3)]
    row = re.search(r"<td>posture_right</td>.*?</tr>", page).group(0)
    cells = re.findall(r'class="success"[^>]*>([^<]+)<', row)
    assert cells[0] == f"{np.mean([s['posture_right'] for s in seeds]):.2f}"
    agreement = re.search(r'<table id="agreement">.*?</table>', page, re.S).group(0)
    assert agreement.count("<tr><td>lexa</td><td>") == 4  # posture, reaching, pushing, pick_place


def test_report_bad_input(tmp_path, capsys):
    assert main(["report", str(tmp_path), "-o", str(tmp_path / "r.html")]) == 2
    assert "neither a run directory nor a directory of runs" in capsys.readouterr().err
    assert not (tmp_path / "r.html").exists()
    grid = ROOT / "docs" / "results" / "grid-cpu-100k"
    assert main(["report", str(grid), "-o", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
