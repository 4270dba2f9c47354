"""Letterboxing and sliced (tiled) inference geometry, and merging detections across overlapping tiles.

Sliced inference after Akyon et al., SAHI (2022): overlapping square tiles of the original image, each resized
to the network input, detections mapped back and merged; boxes cut by a tile's inner edge are joined with the
same object's other parts by intersection over the smaller box rather than IoU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .boxes import box_area, nms

PAD_VALUE = 114  # grey, as YOLOv8 letterboxes
EDGE_PX = 2.0  # a box this close to a tile's inner edge was cut by it


@dataclass(frozen=True)
class Window:
    """A region of the original image, pixels [x0, x1) x [y0, y1)."""

    x0: int
    y0: int
    x1: int
    y1: int


@dataclass(frozen=True)
class Letterbox:
    """How a window was placed in the network input: scale (input px per image px) and padding (input px)."""

    scale: float
    pad_x: float
    pad_y: float

    def to_image(self, boxes: np.ndarray, window: Window) -> np.ndarray:
        """Boxes in input pixels back to original-image pixels, clipped to the window."""
        b = boxes.astype(np.float64).copy()
        b[:, [0, 2]] = (b[:, [0, 2]] - self.pad_x) / self.scale + window.x0
        b[:, [1, 3]] = (b[:, [1, 3]] - self.pad_y) / self.scale + window.y0
        b[:, [0, 2]] = b[:, [0, 2]].clip(window.x0, window.x1)
        b[:, [1, 3]] = b[:, [1, 3]].clip(window.y0, window.y1)
        return b.astype(np.float32)


def _starts(size: int, tile: int, overlap: float) -> list[int]:
    if size <= tile:
        return [0]
    step = tile * (1.0 - overlap)
    n = math.ceil((size - tile) / step) + 1
    return sorted({round(i * (size - tile) / (n - 1)) for i in range(n)})


def tile_windows(width: int, height: int, tile: int, overlap: float) -> list[Window]:
    """Square windows of side `tile` covering the image, neighbours overlapping by at least `overlap`."""
    return [Window(x, y, min(x + tile, width), min(y + tile, height))
            for y in _starts(height, tile, overlap) for x in _starts(width, tile, overlap)]


def letterbox(rgb: np.ndarray, window: Window, out_w: int, out_h: int) -> tuple[np.ndarray, Letterbox]:
    """The window resized into (out_h, out_w, 3) keeping its aspect, centred on grey."""
    crop = rgb[window.y0:window.y1, window.x0:window.x1]
    h, w = crop.shape[:2]
    s = min(out_w / w, out_h / h)
    nw, nh = max(1, round(w * s)), max(1, round(h * s))
    if (nw, nh) != (w, h):
        crop = cv2.resize(crop, (nw, nh), interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR)
    px, py = (out_w - nw) // 2, (out_h - nh) // 2
    canvas = np.full((out_h, out_w, 3), PAD_VALUE, np.uint8)
    canvas[py:py + nh, px:px + nw] = crop
    return canvas, Letterbox(s, float(px), float(py))


def cut_by_inner_edge(boxes: np.ndarray, window: Window, width: int, height: int) -> np.ndarray:
    """(K,) bool: the box touches an edge of its window that lies inside the image (a neighbour sees more)."""
    cut = np.zeros(len(boxes), bool)
    if window.x0 > 0:
        cut |= boxes[:, 0] <= window.x0 + EDGE_PX
    if window.y0 > 0:
        cut |= boxes[:, 1] <= window.y0 + EDGE_PX
    if window.x1 < width:
        cut |= boxes[:, 2] >= window.x1 - EDGE_PX
    if window.y1 < height:
        cut |= boxes[:, 3] >= window.y1 - EDGE_PX
    return cut


def merge_windows(boxes: np.ndarray, scores: np.ndarray, groups: np.ndarray, cut: np.ndarray, *,
                  iou_threshold: float, ios_threshold: float = 0.6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Detections of all windows of one image merged: NMS within each group, then each surviving box that a
    window edge cut is joined (union box, higher score) with the same group's boxes covering it by at least
    `ios_threshold` of the smaller box. Returns boxes, scores and the indices of the kept originals."""
    keep = nms(boxes, scores, iou_threshold, groups=groups)
    b, s, g, c = boxes[keep].copy(), scores[keep].copy(), groups[keep], cut[keep]
    alive = np.ones(len(keep), bool)
    for i in np.argsort(-s):
        if not alive[i]:
            continue
        others = np.flatnonzero(alive & (g == g[i]) & (c | c[i]))
        others = others[others != i]
        if not len(others):
            continue
        lt = np.maximum(b[i, :2], b[others, :2])
        rb = np.minimum(b[i, 2:], b[others, 2:])
        inter = np.prod(np.clip(rb - lt, 0, None), 1)
        smaller = np.minimum(box_area(b[[i]])[0], box_area(b[others]))
        join = others[inter / np.maximum(smaller, 1e-9) >= ios_threshold]
        for j in join:
            b[i, :2] = np.minimum(b[i, :2], b[j, :2])
            b[i, 2:] = np.maximum(b[i, 2:], b[j, 2:])
            s[i] = max(s[i], s[j])
            alive[j] = False
    return b[alive], s[alive], keep[alive]
