"""The photos of every finding of a report: the best views of each (photos.rank_views, choose_photos), cropped
in image order so each source image is decoded once while its crops are cut. Images come through a `fetch`
callable and photos leave through a `put` callable, so this module knows no storage.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from PIL import Image

from .document import Report, ReportPhoto
from .elements import FloatArray
from .photos import PhotoChoice, View, ViewArrays, choose_photos, crop_photo, rank_views

IMAGE_CACHE = 12  # decoded source images kept while cropping
Ref = TypeVar("Ref")  # what `put` returns for a photo (the service: an ArtifactRef)


@dataclass(frozen=True)
class PhotoPlan:
    """One photo to cut: the finding, its rank among that finding's photos and the view."""

    finding_id: str
    rank: int
    choice: PhotoChoice


def plan_photos(report: Report, views: list[View], count: int,
                sight: Callable[[FloatArray, FloatArray], FloatArray] | None = None) -> list[PhotoPlan]:
    """The photos to cut, in source-image order. A finding's own image ids (the detections') are searched
    first; a finding without them, or seen in none of them, is looked for in every view. sight: the line of
    sight test of photos.rank_views, when a surface is known."""
    by_id = {v.image_id: v for v in views}
    every = ViewArrays.of(views)
    plans = []
    for f in report.findings:
        pts = f.outline if len(f.outline) else f.position[None, :]
        candidates = [by_id[i] for i in f.image_ids if i in by_id]
        ranked = rank_views(pts, f.normal, candidates, sight) if candidates else []
        if not ranked:
            ranked = rank_views(pts, f.normal, every, sight)
        for k, choice in enumerate(choose_photos(ranked, count, by_id)):
            plans.append(PhotoPlan(f.finding_id, k, choice))
    return sorted(plans, key=lambda p: (p.choice.image_id, p.finding_id, p.rank))


def cut_photos(report: Report, plans: list[PhotoPlan], *, fetch: Callable[[str], bytes], put: Callable[[str, bytes], Ref],
               margin: float, progress: Callable[[int, int, PhotoPlan], None] | None = None) -> dict[str, list[Ref]]:
    """Crop every planned photo into report.photos (best first) and hand each JPEG to put(name, data); returns
    per finding id what put returned, in the same order."""
    cache: dict[str, Image.Image] = {}
    cut: dict[str, list[tuple[int, ReportPhoto, Ref]]] = {}
    for n, p in enumerate(plans):
        image_id = p.choice.image_id
        if image_id not in cache:
            if len(cache) >= IMAGE_CACHE:
                cache.pop(next(iter(cache)))
            cache[image_id] = Image.open(io.BytesIO(fetch(image_id)))
        jpeg = crop_photo(cache[image_id], p.choice.box, margin=margin, label=f"{p.finding_id} {image_id}")
        ref = put(f"photos/{p.finding_id}-{p.rank + 1}.jpg", jpeg)
        photo = ReportPhoto(image_id, jpeg, p.choice.gsd_mm_per_px, p.choice.angle_deg)
        cut.setdefault(p.finding_id, []).append((p.rank, photo, ref))
        if progress is not None:
            progress(n + 1, len(plans), p)
    out = {}
    for fid, items in cut.items():
        items.sort(key=lambda t: t[0])
        report.photos[fid] = [photo for _, photo, _ in items]
        out[fid] = [ref for _, _, ref in items]
    return out
