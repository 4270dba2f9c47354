"""Per-pixel pieces of CPU dense stereo on plain arrays: the disparity window SGBM searches, the pixels a
disparity map should not be trusted at, and the median of several depth maps."""

from __future__ import annotations

import cv2
import numpy as np

MAX_DISPARITIES = 512  # the most disparities one SGBM search covers here (its cost grows with them)


def search_window(width: int, lo: float, hi: float, sparse: np.ndarray) -> tuple[int, int] | None:
    """(minDisparity, numDisparities) covering [lo, hi], numDisparities a multiple of 16 inside a canvas `width`
    wide (less half a block); None when no search fits. A range wider than SGBM's MAX_DISPARITIES (a deep scene: the
    Sceaux pairs span 640 px and more) is cut to the window holding most of the sparse points' disparities
    `sparse`, not to its near end."""
    dmin = int(np.floor(lo))
    ndisp = int(max(int(np.ceil((hi - dmin) / 16.0)) * 16, 16))
    if ndisp > MAX_DISPARITIES:
        starts = np.arange(dmin, dmin + ndisp - MAX_DISPARITIES + 1, 8)
        d = np.sort(sparse)
        held = np.searchsorted(d, starts + MAX_DISPARITIES) - np.searchsorted(d, starts)
        dmin, ndisp = int(starts[int(np.argmax(held))]), MAX_DISPARITIES
    room = width - 8 - dmin
    if room < 16:
        return None
    return dmin, min(ndisp, room // 16 * 16)


def unreliable(disp: np.ndarray, jump: float, erosion: int, min_gap: int = 5) -> np.ndarray:
    """Pixels to drop: within a pixel of an invalid pixel or of a disparity step above `jump` inside a 3 x 3
    window (mixed pixels at bolt heads and plate edges), and within erosion + 1 pixels of an invalid area at
    least min_gap pixels across (an occlusion or an opening such as an empty bolt hole, into which block
    matching fattens the plate; single left-right failures in texture are not worth that margin)."""
    valid = np.isfinite(disp)
    k3 = np.ones((3, 3), np.uint8)
    hi = cv2.dilate(np.where(valid, disp, -1e6).astype(np.float32), k3)
    lo = cv2.erode(np.where(valid, disp, 1e6).astype(np.float32), k3)
    near = cv2.dilate((~valid | (hi - lo > jump)).astype(np.uint8), k3)
    gaps = cv2.morphologyEx((~valid).astype(np.uint8), cv2.MORPH_OPEN, np.ones((min_gap, min_gap), np.uint8))
    r = erosion + 1
    return (np.asarray(near) | np.asarray(cv2.dilate(gaps, np.ones((2 * r + 1, 2 * r + 1), np.uint8)))) > 0


def nan_median(stack: np.ndarray) -> np.ndarray:
    """np.nanmedian over axis 0 (NaN where every value is), by one sort: NaNs sort last. nanmedian takes a slow path
    and warns once per all-NaN pixel, most of a photo's sky; on a 2,000 px view it cost 32 s of the view's 417."""
    if len(stack) == 1:
        return stack[0]
    s = np.sort(stack, axis=0)
    n = np.isfinite(s).sum(0)
    lo = np.take_along_axis(s, np.maximum((n - 1) // 2, 0)[None], 0)[0]
    hi = np.take_along_axis(s, (n // 2)[None], 0)[0]
    return np.where(n > 0, (lo + hi) / 2, np.nan).astype(stack.dtype)
