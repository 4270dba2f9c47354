"""Annotated JPEGs: each detection's box and a class/score tag drawn on the image."""

from __future__ import annotations

import cv2
import numpy as np

# One colour per class name (RGB), readable on grey concrete and steel.
COLOURS = {"bolt": (40, 220, 60), "crack": (230, 40, 40), "spall": (60, 90, 255), "exposed_rebar": (255, 210, 0),
           "efflorescence": (235, 60, 235), "corrosion": (0, 220, 230)}


def annotate(rgb: np.ndarray, boxes: np.ndarray, labels: list[str], scores: np.ndarray, *, quality: int = 88) -> bytes:
    """JPEG bytes of the image with its detections drawn (line width and text scale follow the image size)."""
    img = np.ascontiguousarray(rgb[..., ::-1])
    t = max(1, round(max(img.shape[:2]) / 900))
    fs = 0.4 * t
    for b, lab, s in sorted(zip(boxes, labels, scores, strict=True), key=lambda z: z[2]):
        c = COLOURS.get(lab, (255, 255, 255))[::-1]
        x0, y0, x1, y1 = (int(round(v)) for v in b)
        cv2.rectangle(img, (x0, y0), (x1, y1), c, t, cv2.LINE_AA)
        text = f"{lab} {s:.2f}"
        (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, fs, 1)
        ty = y0 - 2 if y0 - th - 4 >= 0 else y1 + th + 2
        cv2.rectangle(img, (x0, ty - th - 2), (x0 + tw + 2, ty + 2), c, -1)
        cv2.putText(img, text, (x0 + 1, ty), cv2.FONT_HERSHEY_SIMPLEX, fs, (0, 0, 0), 1, cv2.LINE_AA)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()
