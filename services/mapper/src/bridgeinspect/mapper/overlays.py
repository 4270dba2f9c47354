"""Per-image overlays of Algorithm 1 (seed 002 Fig. 12a): the original boxes (kept green, removed red), the
boxes back-projected from other views (thin yellow) and the boxes mapping added (magenta), as PNG."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from .boxes import SOURCE_ADDED
from .mapping import SetResult

KEPT, REMOVED, PROJECTED, ADDED = (40, 200, 60), (230, 40, 40), (240, 220, 40), (240, 60, 240)


def _rect(img: NDArray[np.uint8], b: NDArray[np.float64], colour: tuple[int, int, int], width: int) -> None:
    p0 = (int(round(b[0])), int(round(b[1])))
    p1 = (int(round(b[2])), int(round(b[3])))
    cv2.rectangle(img, p0, p1, colour, width, lineType=cv2.LINE_AA)


def overlay_png(image: NDArray[np.uint8], res: SetResult, view: int) -> bytes:
    """The image (RGB) with one view's original, back-projected and final boxes drawn on it."""
    img = image.copy()
    scale = max(1, round(max(img.shape[:2]) / 1000))
    for b in res.projections.box[res.projections.view == view]:
        _rect(img, b, PROJECTED, scale)
    rows = np.flatnonzero(res.work.view == view)
    for r in rows:
        _rect(img, res.work.box[r], KEPT if res.kept[r] else REMOVED, 2 * scale)
    added = (res.final.view == view) & (res.final.source == SOURCE_ADDED)
    for b in res.final.box[added]:
        _rect(img, b, ADDED, 2 * scale)
    ok, png = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("the overlay could not be encoded as PNG")
    return png.tobytes()
