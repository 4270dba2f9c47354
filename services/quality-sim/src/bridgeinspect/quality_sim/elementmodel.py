"""EvaluatePlan's a-priori model (seed 002): a triangle mesh split into elements, built from the twin, or as
blocks (deck and piers over a ground plane) from a region, and split to the paper's target element count.
Local ENU metres."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .twin.bridges import Bridge

FloatArray = NDArray[np.float64]


@dataclass
class ElementModel:
    """A triangle mesh whose faces each belong to one element (index into element_ids)."""

    vertices: FloatArray
    faces: NDArray[np.int64]
    face_element: NDArray[np.int64]
    element_ids: list[str]
    component: list[str] = field(default_factory=list)  # kind per element ("ground", "deck", ...) or ""

    def __post_init__(self) -> None:
        if not self.component:
            self.component = [""] * len(self.element_ids)

    def face_geometry(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Face centroids, unit normals, areas."""
        v = self.vertices[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        a = 0.5 * np.linalg.norm(n, axis=1)
        return v.mean(1), n / np.maximum(2 * a, 1e-18)[:, None], a

    def element_geometry(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Area-weighted centroid, mean unit normal and area per element."""
        c, n, a = self.face_geometry()
        e = len(self.element_ids)
        # Weighted bincounts are float64 (numpy's stubs say int).
        area = np.bincount(self.face_element, a, e).astype(float)
        cent = np.stack([np.bincount(self.face_element, a * c[:, k], e) for k in range(3)], 1).astype(float) / np.maximum(area, 1e-12)[:, None]
        nrm = np.stack([np.bincount(self.face_element, a * n[:, k], e) for k in range(3)], 1).astype(float)
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        return cent, nrm, area


def model_from_twin(bridge: Bridge) -> ElementModel:
    """The twin's own elements (45 for preset seed002-project1, as in seed 002)."""
    m = bridge.mesh
    ids = [e.name for e in bridge.elements]
    index = {e.id: k for k, e in enumerate(bridge.elements)}
    fe = np.array([index[int(i)] for i in m.element_ids], np.int64)
    return ElementModel(m.vertices.astype(float), m.faces.astype(np.int64), fe, ids, [e.type for e in bridge.elements])


def _prism(poly: FloatArray, z0: float, z1: float) -> tuple[FloatArray, NDArray[np.int64]]:
    """Closed prism over a counter-clockwise polygon (fan-triangulated caps, convex polygons)."""
    n = len(poly)
    v = np.vstack([np.c_[poly, np.full(n, z0)], np.c_[poly, np.full(n, z1)]])
    f = [[0, i + 1, i] for i in range(1, n - 1)] + [[n, n + i, n + i + 1] for i in range(1, n - 1)]
    for i in range(n):
        j = (i + 1) % n
        f += [[i, j, n + j], [i, n + j, n + i]]
    return v, np.array(f, np.int64)


def block_model(region_enu: FloatArray, piers_enu: list[FloatArray], *, deck_top_m: float, deck_bottom_m: float,
                ground_margin_m: float = 15.0) -> ElementModel:
    """Deck slab over the region, pier prisms up to the deck's underside, and a ground plane (ENU, ground z = 0)."""
    def ccw(p: FloatArray) -> FloatArray:
        p = np.asarray(p, float)[:, :2]
        area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
        return p if area > 0 else p[::-1]

    parts = [_prism(ccw(region_enu), deck_bottom_m, deck_top_m)] + [_prism(ccw(p), 0.0, deck_bottom_m) for p in piers_enu]
    lo, hi = np.min(region_enu[:, :2], 0) - ground_margin_m, np.max(region_enu[:, :2], 0) + ground_margin_m
    gv = np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0], [lo[0], hi[1], 0]], float)
    parts.append((gv, np.array([[0, 1, 2], [0, 2, 3]], np.int64)))
    ids = ["deck"] + [f"pier-{i + 1}" for i in range(len(piers_enu))] + ["ground"]
    kinds = ["deck"] + ["pier_column"] * len(piers_enu) + ["ground"]
    verts, faces, fe, off = [], [], [], 0
    for k, (v, f) in enumerate(parts):
        verts.append(v)
        faces.append(f + off)
        fe.append(np.full(len(f), k))
        off += len(v)
    return ElementModel(np.vstack(verts), np.vstack(faces), np.concatenate(fe), ids, kinds)


def _subdivide(v: FloatArray, f: NDArray[np.int64], fe: NDArray[np.int64],
               max_area: float) -> tuple[FloatArray, NDArray[np.int64], NDArray[np.int64]]:
    for _ in range(24):
        t = v[f]
        area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
        big = area > max_area
        if not big.any():
            break
        fb = f[big]
        tb = v[fb]
        el = np.stack([np.linalg.norm(tb[:, 1] - tb[:, 2], axis=1), np.linalg.norm(tb[:, 2] - tb[:, 0], axis=1),
                       np.linalg.norm(tb[:, 0] - tb[:, 1], axis=1)], 1).argmax(1)  # edge opposite vertex k
        roll = np.stack([np.roll(row, -k) for row, k in zip(fb, el, strict=True)])  # k first: edge (1,2) longest
        mid = 0.5 * (v[roll[:, 1]] + v[roll[:, 2]])
        mi = np.arange(len(v), len(v) + len(mid))
        v = np.vstack([v, mid])
        new = np.vstack([np.c_[roll[:, 0], roll[:, 1], mi], np.c_[roll[:, 0], mi, roll[:, 2]]])
        f = np.vstack([f[~big], new])
        fe = np.concatenate([fe[~big], fe[big], fe[big]])
    return v, f, fe


def split_target_count(model: ElementModel, count: int = 45, *, seed: int = 0) -> ElementModel:
    """About `count` fragments of similar area and orientation (seed 002: 45). Ground elements get one fragment
    in fifteen; the rest are shared among the other elements by area (each at least one), and each element is
    split by area-weighted k-means over face centroid and normal."""
    _, _, area = model.element_geometry()
    ground = np.array([c == "ground" for c in model.component])
    n_ground = max(1, count // 15) if ground.any() else 0
    rest = max(count - n_ground, int((~ground).sum()))
    share = np.zeros(len(area), int)
    if ground.any():
        share[ground] = np.maximum(1, np.round(n_ground * area[ground] / area[ground].sum())).astype(int)
    w = area * ~ground
    share[~ground] = np.maximum(1, np.floor(rest * w[~ground] / max(w.sum(), 1e-12))).astype(int)
    while share[~ground].sum() < rest:  # largest remainders first
        k = int(np.argmax(np.where(~ground, w / share - 0.0, -1)))
        share[k] += 1
    v, f, fe = _subdivide(model.vertices, model.faces, model.face_element, max(area.sum() / (count * 40), 1e-4))
    sub = ElementModel(v, f, fe, model.element_ids, model.component)
    c, n, a = sub.face_geometry()
    out_fe = np.zeros(len(f), np.int64)
    ids: list[str] = []
    kinds: list[str] = []
    rng = np.random.default_rng(seed)
    for e, k in enumerate(share):
        idx = np.flatnonzero(fe == e)
        if len(idx) == 0:
            continue
        k = int(min(k, len(idx)))
        scale = max(float(np.ptp(c[idx], axis=0).max()), 1e-6)
        feat = np.c_[c[idx] / scale, 0.5 * n[idx]]
        wts = a[idx]
        centres = feat[[int(rng.choice(len(idx), p=wts / wts.sum()))]]
        for _ in range(1, k):  # farthest-point seeding, deterministic given the first
            d = ((feat[:, None, :] - centres[None]) ** 2).sum(-1).min(1)
            centres = np.vstack([centres, feat[int(np.argmax(d * wts))]])
        for _ in range(12):
            lab = ((feat[:, None, :] - centres[None]) ** 2).sum(-1).argmin(1)
            for j in range(k):
                m = lab == j
                if m.any():
                    centres[j] = (feat[m] * wts[m, None]).sum(0) / wts[m].sum()
        lab = ((feat[:, None, :] - centres[None]) ** 2).sum(-1).argmin(1)
        used = np.unique(lab)
        remap = {int(j): len(ids) + r for r, j in enumerate(used)}
        out_fe[idx] = [remap[int(j)] for j in lab]
        base = model.element_ids[e]
        ids += [f"{base}-{r + 1}" if len(used) > 1 else base for r in range(len(used))]
        kinds += [model.component[e]] * len(used)
    return ElementModel(v, f, out_fe, ids, kinds)
