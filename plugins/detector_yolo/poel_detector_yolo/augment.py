"""Appearance jitter done on the image, so it works with every simulator backend.

The Simulator protocol renders one fixed camera under the backend's own
lights; to keep the detector from learning one picture, the dataset writer
varies lighting (gain, gamma, a shading gradient), colour (per-channel gain),
sensor noise, sharpness, and the camera itself (a small similarity warp of
image and segmentation together, so labels follow the pixels).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Jitter:
    """Ranges of every random appearance change (all relative, 0 disables)."""

    brightness: float = 0.3  # global gain in [1 - b, 1 + b]
    channel: float = 0.08  # per-channel gain (small: colour names must survive)
    gamma: float = 0.25  # exponent in [1 - g, 1 + g]
    shading: float = 0.2  # linear light gradient across the image, +-
    noise: float = 6.0  # max std of Gaussian noise (grey levels)
    blur: float = 0.2  # probability of a 3x3 box blur
    lowres: float = 0.1  # probability of down- then up-sampling by 2 (a cheap camera)
    shift: float = 0.04  # camera jitter: translation, fraction of the image size
    zoom: float = 0.06  # camera jitter: scale in [1 - z, 1 + z]
    rotate_deg: float = 2.0  # camera jitter: roll
    clean: float = 0.15  # probability of leaving an image untouched


def colour_jitter(rgb: np.ndarray, rng: np.random.Generator, j: Jitter = Jitter()) -> np.ndarray:
    """Lighting, colour, noise and blur changes of an (H, W, 3) uint8 image."""
    img = rgb.astype(np.float32) / 255.0  # (H, W, 3)
    h, w = img.shape[:2]
    gain = rng.uniform(1 - j.brightness, 1 + j.brightness) * rng.uniform(1 - j.channel, 1 + j.channel, 3)
    img = img * gain.astype(np.float32)
    if j.shading:
        gx, gy = rng.uniform(-j.shading, j.shading, 2)
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        img = img * (1 + gx * (xx / w - 0.5) + gy * (yy / h - 0.5))[..., None]
    img = np.clip(img, 0, 1) ** rng.uniform(1 - j.gamma, 1 + j.gamma)
    if rng.random() < j.blur:
        pad = np.pad(img, ((1, 1), (1, 1), (0, 0)), mode="edge")
        img = sum(pad[dy : dy + h, dx : dx + w] for dy in range(3) for dx in range(3)) / 9.0
    if rng.random() < j.lowres and h % 2 == 0 and w % 2 == 0:
        small = img.reshape(h // 2, 2, w // 2, 2, 3).mean(axis=(1, 3))
        img = small.repeat(2, axis=0).repeat(2, axis=1)
    img = img * 255.0 + rng.normal(0, rng.uniform(0, j.noise), img.shape)
    return np.clip(img, 0, 255).round().astype(np.uint8)


def similarity(rng: np.random.Generator, width: int, height: int, j: Jitter = Jitter()) -> np.ndarray:
    """A random 2x3 matrix mapping output pixel centres to input pixel coordinates."""
    s = rng.uniform(1 - j.zoom, 1 + j.zoom)
    a = np.deg2rad(rng.uniform(-j.rotate_deg, j.rotate_deg))
    tx, ty = rng.uniform(-j.shift, j.shift, 2) * (width, height)
    c = np.array([width / 2, height / 2])
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]) / s
    return np.column_stack([R, c - R @ (c + (tx, ty))])  # (2, 3): in = R (out - c - t) + c


def warp(image: np.ndarray, M: np.ndarray, nearest: bool = False) -> np.ndarray:
    """Resample ``image`` (H, W[, C]) at the input coordinates ``M`` gives for each output pixel.

    Pixels that map outside take the nearest edge value (the scene extends
    beyond the image, so a black border would be a give-away).
    """
    h, w = image.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64) + 0.5  # output pixel centres
    sx = M[0, 0] * xx + M[0, 1] * yy + M[0, 2] - 0.5  # (H, W) input coords, pixel-index units
    sy = M[1, 0] * xx + M[1, 1] * yy + M[1, 2] - 0.5
    if nearest:
        ix = np.clip(np.rint(sx), 0, w - 1).astype(int)
        iy = np.clip(np.rint(sy), 0, h - 1).astype(int)
        return image[iy, ix]
    x0 = np.clip(np.floor(sx), 0, w - 1).astype(int)
    y0 = np.clip(np.floor(sy), 0, h - 1).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx = np.clip(sx - x0, 0, 1)[..., None]
    fy = np.clip(sy - y0, 0, 1)[..., None]
    img = image.astype(np.float32)
    if img.ndim == 2:
        img = img[..., None]
    top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    bottom = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    out = top * (1 - fy) + bottom * fy
    out = out[..., 0] if image.ndim == 2 else out
    return np.clip(out.round(), 0, 255).astype(image.dtype) if image.dtype == np.uint8 else out.astype(image.dtype)


def jitter_frame(
    rgb: np.ndarray, segmentation: np.ndarray, rng: np.random.Generator, j: Jitter = Jitter()
) -> tuple[np.ndarray, np.ndarray]:
    """Camera then colour jitter of an image and its segmentation; may return them unchanged."""
    if rng.random() < j.clean:
        return rgb, segmentation
    h, w = rgb.shape[:2]
    if j.shift or j.zoom or j.rotate_deg:
        M = similarity(rng, w, h, j)
        rgb, segmentation = warp(rgb, M), warp(segmentation, M, nearest=True)
    return colour_jitter(rgb, rng, j), segmentation
