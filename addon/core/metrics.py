"""How far an image is from a reference: error metrics and heat maps (numpy only).

    error_metrics(image, reference, mask)      RMSE and maximum, linear values, shared pixels
    heat_map(image, reference, mask, scale)    |difference| as a colour ramp

Images are (h, w, 3) float linear radiance (a fourth channel is ignored), row 0 at the top,
as the rasterizer makes them.
"""

from __future__ import annotations

import numpy as np


def error_metrics(image, reference, mask=None) -> dict:
    """RMSE and maximum absolute difference in linear values over the pixels of ``mask``
    (e.g. covered in both), all three channels: {'rmse', 'max', 'pixels'}. No pixel in
    common gives NaN errors (JSON null), never a division by zero."""
    image = np.asarray(image, np.float64)[..., :3]
    reference = np.asarray(reference, np.float64)[..., :3]
    if image.shape != reference.shape:
        raise ValueError(f"image {image.shape} and reference {reference.shape} differ in size")
    mask = np.ones(image.shape[:2], bool) if mask is None else np.asarray(mask, bool)
    count = int(mask.sum())
    if count == 0:
        return {"rmse": float("nan"), "max": float("nan"), "pixels": 0}
    diff = image[mask] - reference[mask]
    return {"rmse": float(np.sqrt(np.mean(diff * diff))), "max": float(np.abs(diff).max()),
            "pixels": count}


def heat_ramp(t) -> np.ndarray:
    """[0, 1] -> (..., 3) uint8: black, red, yellow, white (an "inferno"-like ramp)."""
    t = np.clip(np.nan_to_num(np.asarray(t, np.float64)), 0.0, 1.0)[..., None]
    stops = np.array([[0, 0, 0], [180, 20, 20], [250, 200, 40], [255, 255, 255]], np.float64)
    x = t * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)[..., 0]
    f = x - i[..., None]
    return np.round(stops[i] * (1 - f) + stops[i + 1] * f).astype(np.uint8)


def heat_map(image, reference, mask, scale: float) -> np.ndarray:
    """(h, w, 3) uint8: the largest channel of |image - reference| divided by ``scale`` on
    the heat ramp where ``mask``; dark blue-grey elsewhere (not compared)."""
    diff = np.abs(np.asarray(image, np.float64)[..., :3]
                  - np.asarray(reference, np.float64)[..., :3]).max(axis=-1)
    out = heat_ramp(diff / scale if scale > 0 else diff * 0)
    out[~np.asarray(mask, bool)] = (40, 44, 52)
    return out
