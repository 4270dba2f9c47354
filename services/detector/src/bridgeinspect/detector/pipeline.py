"""Detection over images with one or more checked graphs: tiles or letterbox, batches, per-class thresholds,
NMS per class and model (or across), merging across tiles. Pure numpy over decoded images; no storage."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from .boxes import nms
from .engine import DetectorGraph
from .tiling import Letterbox, Window, cut_by_inner_edge, letterbox, merge_windows, tile_windows


@dataclass(frozen=True)
class ModelRun:
    """One graph with the thresholds this request runs it with; class_ids maps its output index to a class id
    (an int the caller defines, e.g. the proto ObjectClass); classes outside `wanted` are dropped."""

    key: str
    graph: DetectorGraph
    class_ids: tuple[int, ...]
    thresholds: np.ndarray  # (nc,) score thresholds per output index
    nms_iou: float
    max_detections: int
    wanted: frozenset[int]


@dataclass(frozen=True)
class DetectSettings:
    """Tile side in original pixels (0: the whole image letterboxed), overlap fraction, batch size, class-agnostic
    NMS across classes and models."""

    tile_px: int = 0
    overlap: float = 0.2
    batch_size: int = 4
    class_agnostic: bool = False
    agnostic_iou: float = 0.7


@dataclass
class ImageResult:
    """Detections of one image in original pixels, best first."""

    image_id: str
    width: int
    height: int
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))
    scores: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    class_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    models: list[str] = field(default_factory=list)
    error: str = ""


def windows_for(width: int, height: int, settings: DetectSettings) -> list[Window]:
    if settings.tile_px <= 0:
        return [Window(0, 0, width, height)]
    return tile_windows(width, height, settings.tile_px, settings.overlap)


def detect(images: Iterable[tuple[str, np.ndarray | str]], runs: list[ModelRun], settings: DetectSettings
           ) -> Iterator[ImageResult]:
    """Yields one ImageResult per input in input order. An input given as a string is an image that failed to
    decode (the string says why) and passes through as a failed result; the others are (H, W, 3) RGB.

    Windows (tiles, or whole letterboxed images) of consecutive images share network batches of
    `settings.batch_size`, so at most about that many decoded images are held at once."""
    group: list[tuple[str, np.ndarray | str]] = []
    windows = 0
    for item in images:
        group.append(item)
        if not isinstance(item[1], str):
            h, w = item[1].shape[:2]
            windows += len(windows_for(w, h, settings))
        if windows >= max(1, settings.batch_size):
            yield from _detect_group(group, runs, settings)
            group, windows = [], 0
    if group:
        yield from _detect_group(group, runs, settings)


def _detect_group(group: list[tuple[str, np.ndarray | str]], runs: list[ModelRun], settings: DetectSettings
                  ) -> list[ImageResult]:
    jobs = [(k, win) for k, (_, rgb) in enumerate(group) if not isinstance(rgb, str)
            for win in windows_for(rgb.shape[1], rgb.shape[0], settings)]
    per_model: list[dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]]] = []
    bs = max(1, settings.batch_size)
    for run in runs:
        g = run.graph
        found: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]] = {}
        for start in range(0, len(jobs), bs):
            chunk = jobs[start:start + bs]
            placed = [letterbox(group[k][1], win, g.input_width, g.input_height) for k, win in chunk]  # type: ignore[arg-type]
            x = np.stack([p[0] for p in placed]).transpose(0, 3, 1, 2).astype(np.float32) / 255.0
            for (k, win), (_, lb), raw in zip(chunk, placed, g.run(x, run.thresholds), strict=True):
                h, w = group[k][1].shape[:2]  # type: ignore[union-attr]
                b = lb.to_image(raw.boxes, win)
                tiled = settings.tile_px > 0 and (win.x1 - win.x0 < w or win.y1 - win.y0 < h)
                cut = cut_by_inner_edge(b, win, w, h) if tiled else np.zeros(len(b), bool)
                found.setdefault(k, []).append((b, raw.scores, raw.classes, cut))
        per_model.append(found)
    out = []
    for k, (image_id, rgb) in enumerate(group):
        if isinstance(rgb, str):
            out.append(ImageResult(image_id, 0, 0, error=rgb))
            continue
        out.append(_assemble(image_id, rgb.shape[1], rgb.shape[0], [pm.get(k, []) for pm in per_model], runs,
                             settings))
    return out


def _assemble(image_id: str, w: int, h: int, parts: list[list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]],
              runs: list[ModelRun],
              settings: DetectSettings) -> ImageResult:
    all_b, all_s, all_c, all_g = [], [], [], []
    for mi, (run, found) in enumerate(zip(runs, parts, strict=True)):
        if not found:
            continue
        b, s, c, cu = (np.concatenate([f[i] for f in found]) for i in range(4))
        ok = (b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1])
        ids = np.asarray(run.class_ids, np.int64)[c] if len(c) else np.zeros(0, np.int64)
        ok &= np.isin(ids, sorted(run.wanted))
        b, s, ids, cu = b[ok], s[ok], ids[ok], cu[ok]
        b, s, kept = merge_windows(b, s, ids, cu, iou_threshold=run.nms_iou)
        ids = ids[kept]
        top = np.argsort(-s, kind="stable")[: run.max_detections]
        all_b.append(b[top])
        all_s.append(s[top])
        all_c.append(ids[top])
        all_g.append(np.full(len(top), mi))
    if not all_b:
        return ImageResult(image_id, w, h)
    b, s, c, gi = (np.concatenate(v) for v in (all_b, all_s, all_c, all_g))
    if settings.class_agnostic and len(b):
        keep = nms(b, s, settings.agnostic_iou)
        b, s, c, gi = b[keep], s[keep], c[keep], gi[keep]
    order = np.argsort(-s, kind="stable")
    return ImageResult(image_id, w, h, b[order], s[order], c[order], [runs[i].key for i in gi[order]])


def letterbox_of(rgb: np.ndarray, graph: DetectorGraph) -> tuple[np.ndarray, Letterbox]:
    """The whole image placed in the graph's input (for callers that batch images themselves)."""
    h, w = rgb.shape[:2]
    return letterbox(rgb, Window(0, 0, w, h), graph.input_width, graph.input_height)
