"""Training samples from the twin's detector datasets: native-resolution crops, class-balanced.

A crop is centred on an object about as often as its class is rare across the dataset, otherwise placed
uniformly, then scaled by a random factor so the network sees objects at tile scale (1:1) and at the scale of a
whole frame letterboxed to its input. Images stay in memory as JPEG bytes and are decoded per crop.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

CLASSES = ("bolt", "crack", "spall", "exposed_rebar", "efflorescence", "corrosion")


@dataclass
class LabelledImage:
    """One image of a dataset: its encoded bytes, size and boxes (K, 4) xyxy pixels with classes (K,)."""

    name: str
    jpeg: bytes
    width: int
    height: int
    boxes: np.ndarray
    classes: np.ndarray


def read_yolo_labels(path: Path, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """YOLO txt (class cx cy w h, normalised) to xyxy pixel boxes and class indices."""
    rows = np.loadtxt(path, ndmin=2) if path.exists() and path.stat().st_size else np.zeros((0, 5))
    cls = rows[:, 0].astype(np.int64)
    cx, cy, w, h = rows[:, 1] * width, rows[:, 2] * height, rows[:, 3] * width, rows[:, 4] * height
    return np.stack((cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2), 1).astype(np.float32), cls


def load_dataset(root: Path, *, limit: int | None = None) -> list[LabelledImage]:
    """Every image of a dataset folder written by quality-sim (images/, labels_yolo/), sorted by name."""
    out: list[LabelledImage] = []
    for img in sorted((root / "images").glob("*.jpg"))[:limit]:
        data = img.read_bytes()
        with Image.open(io.BytesIO(data)) as pil:  # the header alone gives the size
            w, h = pil.size
        boxes, cls = read_yolo_labels(root / "labels_yolo" / f"{img.stem}.txt", w, h)
        out.append(LabelledImage(img.name, data, w, h, boxes, cls))
    return out


@dataclass(frozen=True)
class CropPolicy:
    """How crops are drawn: output size (px), scale range (output px per source px), share centred on objects."""

    size: int = 320
    scale_min: float = 0.6
    scale_max: float = 2.0  # up to 2x: the twin's bolts are often 5-8 px at native resolution
    object_centred: float = 0.75
    min_box_px: float = 3.0
    min_kept_fraction: float = 0.45  # of a box's area inside the crop, else the box is dropped (and greyed)
    hsv_gain: tuple[float, float, float] = (0.015, 0.5, 0.35)
    flip: float = 0.5


class CropSampler:
    """Draws (image HxWx3 uint8 RGB, boxes (K, 4) xyxy px, classes (K,)) crops with a seeded generator."""

    def __init__(self, images: list[LabelledImage], policy: CropPolicy, seed: int) -> None:
        self.images, self.policy = images, policy
        self.rng = np.random.default_rng(seed)
        self.objects = np.array([(i, k) for i, im in enumerate(images) for k in range(len(im.classes))], np.int64)
        cls = np.concatenate([im.classes for im in images]) if images else np.zeros(0, np.int64)
        freq = np.bincount(cls, minlength=len(CLASSES)).astype(np.float64)
        # Inverse square-root frequency: rare classes are seen more often without starving the bolts.
        w = 1.0 / np.sqrt(np.maximum(freq, 1.0))
        self.object_weights = w[cls] / w[cls].sum() if len(cls) else np.zeros(0)

    def sample(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, rng = self.policy, self.rng
        scale = float(np.exp(rng.uniform(np.log(p.scale_min), np.log(p.scale_max))))
        src = p.size / scale  # crop side in source pixels
        if len(self.objects) and rng.random() < p.object_centred:
            i, k = self.objects[rng.choice(len(self.objects), p=self.object_weights)]
            im = self.images[i]
            bx = im.boxes[k]
            cx = rng.uniform(bx[0], bx[2]) + rng.normal(0, src / 6)
            cy = rng.uniform(bx[1], bx[3]) + rng.normal(0, src / 6)
        else:
            im = self.images[rng.integers(len(self.images))]
            cx, cy = rng.uniform(0, im.width), rng.uniform(0, im.height)
        x0 = float(np.clip(cx - src / 2, min(0.0, im.width - src), max(0.0, im.width - src)))
        y0 = float(np.clip(cy - src / 2, min(0.0, im.height - src), max(0.0, im.height - src)))
        bgr = cv2.imdecode(np.frombuffer(im.jpeg, np.uint8), cv2.IMREAD_COLOR)
        if bgr is None:
            raise ValueError("a training image does not decode as JPEG")
        m = np.array([[scale, 0, -x0 * scale], [0, scale, -y0 * scale]], np.float32)
        crop = cv2.warpAffine(bgr, m, (p.size, p.size), flags=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=(114, 114, 114))
        boxes = (im.boxes - np.array([x0, y0, x0, y0], np.float32)) * scale
        clipped = np.clip(boxes, 0, p.size)
        area = np.prod(np.maximum(boxes[:, 2:] - boxes[:, :2], 1e-6), 1)
        kept_area = np.prod(np.maximum(clipped[:, 2:] - clipped[:, :2], 0), 1)
        wh = clipped[:, 2:] - clipped[:, :2]
        visible = kept_area > 0
        keep = (kept_area / area >= p.min_kept_fraction) & (wh.min(1) >= p.min_box_px)
        # A box mostly cut away is neither a positive nor a fair negative: grey it out.
        for b in clipped[visible & ~keep].astype(np.int32):
            crop[b[1]:b[3], b[0]:b[2]] = 114
        crop = self._colour(crop)
        boxes, cls = clipped[keep], im.classes[keep]
        if rng.random() < p.flip:
            crop = crop[:, ::-1]
            boxes = np.stack((p.size - boxes[:, 2], boxes[:, 1], p.size - boxes[:, 0], boxes[:, 3]), 1)
        return np.ascontiguousarray(crop[..., ::-1]), boxes.astype(np.float32), cls

    def _colour(self, bgr: np.ndarray) -> np.ndarray:
        """Random hue, saturation and value gains (the exposure and white balance of another flight)."""
        g = self.rng.uniform(-1, 1, 3) * np.array(self.policy.hsv_gain) + 1
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
        lut_h = ((np.arange(256) * g[0]) % 180).astype(np.uint8)
        lut_s = np.clip(np.arange(256) * g[1], 0, 255).astype(np.uint8)
        lut_v = np.clip(np.arange(256) * g[2], 0, 255).astype(np.uint8)
        hsv = cv2.merge((cv2.LUT(hsv[..., 0], lut_h), cv2.LUT(hsv[..., 1], lut_s), cv2.LUT(hsv[..., 2], lut_v)))
        return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


def collate(samples: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Crops to a float32 batch (B, 3, S, S) in [0, 1] and targets (T, 6): image index, class, x1 y1 x2 y2."""
    x = np.stack([s[0] for s in samples]).transpose(0, 3, 1, 2).astype(np.float32) / 255.0
    rows = [np.concatenate((np.full((len(c), 1), i, np.float32), c[:, None].astype(np.float32), b), 1)
            for i, (_, b, c) in enumerate(samples)]
    t = np.concatenate(rows) if rows else np.zeros((0, 6), np.float32)
    return x, t
