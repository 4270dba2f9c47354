"""Split-merge for large captures (after OpenDroneMap's split-merge): the images are cut into spatially compact
sub-models of at most ``max_images`` images, each grown by ``overlap`` images of its neighbours, every sub-model
is mapped on its own (``image_names`` restricts COLMAP's mapper and its database cache to those images, so
memory follows the sub-model, not the capture), and the pieces are merged through the images they share
(``merge.py``) and bundle adjusted together.

The split is pure geometry on GPS positions in local ENU metres (capture order where an image has none), so a
coordinator can compute it, hand each sub-model to a different replica and merge what comes back; see the
service README for how replicas share the work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class Submodel:
    index: int
    core: list[int]  # image indices (capture order) this sub-model owns
    overlap: list[int]  # indices borrowed from neighbouring sub-models, shared for the merge

    @property
    def images(self) -> list[int]:
        return sorted(self.core + self.overlap)


def _bisect(idx: np.ndarray, xy: np.ndarray, max_images: int) -> list[np.ndarray]:
    """Halve along the longer horizontal extent at the median until every part fits: balanced, compact parts
    whose borders cut the capture across its long axis (a bridge is long and narrow)."""
    if len(idx) <= max_images:
        return [idx]
    p = xy[idx]
    centre = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - centre, full_matrices=False)
    along = (p - centre) @ vt[0]
    order = np.argsort(along, kind="stable")
    # Parts of equal size: a 1.1 x capture gives two of 0.55, not one full and one sliver.
    parts = int(np.ceil(len(idx) / max_images))
    cut = len(idx) * (parts // 2) // parts
    return _bisect(idx[order[:cut]], xy, max_images) + _bisect(idx[order[cut:]], xy, max_images)


def split(positions: np.ndarray, max_images: int, overlap: int) -> list[Submodel]:
    """Sub-models of at most `max_images` own images (positions: (N, 3) ENU metres, NaN where unknown), each with
    up to `overlap` images of every neighbouring sub-model: the ones nearest to its own images."""
    n = len(positions)
    if max_images <= 0 or n <= max_images:
        return [Submodel(0, list(range(n)), [])]
    ok = np.isfinite(positions).all(axis=1)
    if ok.sum() < max(3, 0.5 * n):  # little GPS: consecutive runs of the capture order
        parts = int(np.ceil(n / max_images))
        bounds = np.linspace(0, n, parts + 1).round().astype(int)
        cores = [np.arange(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        out = []
        for k, c in enumerate(cores):
            borrowed: list[int] = []
            if k > 0:
                borrowed += list(cores[k - 1][-overlap:]) if overlap else []
            if k < len(cores) - 1:
                borrowed += list(cores[k + 1][:overlap]) if overlap else []
            out.append(Submodel(k, [int(i) for i in c], sorted(int(i) for i in borrowed)))
        return out
    # Images without GPS take the previous located image's position (the drone was near it).
    src = np.maximum.accumulate(np.where(ok, np.arange(n), -1))
    src[src < 0] = np.flatnonzero(ok)[0]
    xy = positions[src, :2]
    cores = _bisect(np.arange(n), xy, max_images)
    label = np.empty(n, int)
    for k, c in enumerate(cores):
        label[c] = k
    trees = [cKDTree(xy[c]) for c in cores]
    spacing = float(np.median(cKDTree(xy).query(xy, k=2)[0][:, 1])) if n > 1 else 1.0
    out = []
    for k, c in enumerate(cores):
        borrowed = []
        if overlap:
            for j, other in enumerate(cores):
                if j == k:
                    continue
                d, _ = trees[k].query(xy[other], k=1)
                # A neighbour is a part whose nearest image lies within a few image spacings of this one.
                if d.min() > max(5.0 * spacing, 1e-6):
                    continue
                borrowed += [int(other[i]) for i in np.argsort(d, kind="stable")[:overlap]]
        out.append(Submodel(k, [int(i) for i in c], sorted(set(borrowed))))
    return out
