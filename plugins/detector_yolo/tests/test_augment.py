"""Image-space jitter: labels follow the pixels, colours keep their names."""

from __future__ import annotations

import numpy as np
from poel_detector_oracle import mask_box
from poel_detector_yolo.augment import Jitter, colour_jitter, jitter_frame, similarity, warp


def scene() -> tuple[np.ndarray, np.ndarray]:
    rgb = np.full((64, 64, 3), 150, np.uint8)
    seg = -np.ones((64, 64), np.int32)
    rgb[20:30, 10:18] = (220, 30, 30)
    seg[20:30, 10:18] = 0
    return rgb, seg


def test_identity_warp_changes_nothing():
    rgb, seg = scene()
    M = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert np.array_equal(warp(rgb, M), rgb)
    assert np.array_equal(warp(seg, M, nearest=True), seg)


def test_pure_shift_moves_the_box():
    rgb, seg = scene()
    M = np.array([[1.0, 0.0, -3.0], [0.0, 1.0, 2.0]])  # output (x, y) samples input (x - 3, y + 2)
    moved = warp(seg, M, nearest=True)
    assert mask_box(moved == 0) == (13.0, 18.0, 21.0, 28.0)


def test_camera_jitter_keeps_labels_on_the_pixels():
    rgb, seg = scene()
    rng = np.random.default_rng(0)
    for _ in range(20):
        M = similarity(rng, 64, 64)
        out_rgb, out_seg = warp(rgb, M), warp(seg, M, nearest=True)
        inside = out_seg == 0
        assert inside.sum() > 40
        assert out_rgb[inside][:, 0].mean() > 180  # the red pixels are where the label says


def test_colour_jitter_keeps_red_red():
    rgb, _ = scene()
    rng = np.random.default_rng(1)
    for _ in range(50):
        out = colour_jitter(rgb, rng).astype(int)
        patch = out[22:28, 12:16].reshape(-1, 3).mean(axis=0)
        assert patch[0] > 1.5 * patch[1] and patch[0] > 1.5 * patch[2]
        assert out.shape == rgb.shape


def test_jitter_frame_varies_and_can_be_clean():
    rgb, seg = scene()
    rng = np.random.default_rng(2)
    outs = [jitter_frame(rgb, seg, rng) for _ in range(30)]
    changed = sum(not np.array_equal(o[0], rgb) for o in outs)
    assert 15 <= changed < 30  # some untouched (Jitter.clean), most not
    r, s = jitter_frame(rgb, seg, rng, Jitter(clean=1.0))
    assert r is rgb and s is seg
