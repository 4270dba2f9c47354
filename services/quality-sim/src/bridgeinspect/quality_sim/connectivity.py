"""Connectivity of a capture (issue #15): whether consecutive missions and neighbouring flight lines see enough
common surface, from directions close enough for features to match, that structure from motion can tie them
into one model.

Seed 002 plans for it (the 45-degree top row of each side mission, gradual heading transitions between
missions "for accurate 3D reconstruction") but gives no measure. Here two groups of frames are linked by the
frame pairs, one frame of each, that overlap (their common visible surface is at least `min_pair_overlap` of the
smaller frame's) and look within `max_angle_deg` of each other; the link's
share is the surface that such pairs see in common over the surface the smaller group sees. A flight line whose
links are all near zero comes back from sfm as its own piece, tied to the rest by GPS only.

Pure numpy/scipy: visibility comes in as a sparse frames x surface-elements matrix (evaluation.evaluate's
cells_seen: 1 m voxels of the ray hits, so the measure does not depend on the mesh's tessellation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import sparse

# Between two frames' optical axes: seed 002 turns the top row of each side mission to 45 degrees so that it
# ties the side to the deck; SIFT on textured planes matches to about that obliquity.
MAX_ANGLE_DEG = 45.0
MIN_PAIR_OVERLAP = 0.2  # common visible area over the smaller frame's visible area
MIN_SHARE = 0.1  # a link below this is reported as weak


@dataclass(frozen=True)
class Link:
    kind: str  # "consecutive_missions", "other_missions" or "neighbouring_lines"
    a: str  # group labels: mission id, or "mission/row"
    b: str
    shared_area_m2: float  # surface seen in common by linking frame pairs
    smaller_area_m2: float  # surface seen by the group that sees less
    share: float  # shared / smaller; 0 when either group sees nothing
    frame_pairs: int  # linking frame pairs


def group_pairs(missions: list[str], rows: list[int], *, other_missions: bool = False,
                seen: sparse.csr_matrix | None = None) -> list[tuple[str, str, str, NDArray[np.int64], NDArray[np.int64]]]:
    """(kind, label a, label b, frames of a, frames of b): consecutive missions in flight order, and within each
    mission its rows in order (each row with the next one). With `other_missions`, also every pair of missions
    not flown one after the other whose frames see some surface cell in common (`seen`, frames x cells): the
    left and right side missions of a deck are consecutive but face away from each other, and are tied through
    the top and bottom missions, which are not consecutive to both."""
    m = np.asarray(missions, dtype=object)
    r = np.asarray(rows, dtype=np.int64)
    order = list(dict.fromkeys(missions))
    out = []
    for a, b in zip(order, order[1:], strict=False):
        out.append(("consecutive_missions", a, b, np.flatnonzero(m == a), np.flatnonzero(m == b)))
    if other_missions:
        cells = {x: np.asarray(seen[np.flatnonzero(m == x)].sum(0)).ravel() > 0 for x in order} if seen is not None else {}
        for i, a in enumerate(order):
            for b in order[i + 2:]:
                if seen is None or (cells[a] & cells[b]).any():
                    out.append(("other_missions", a, b, np.flatnonzero(m == a), np.flatnonzero(m == b)))
    for mission in order:
        in_m = m == mission
        rs = sorted(set(r[in_m].tolist()))
        for ra, rb in zip(rs, rs[1:], strict=False):
            out.append(("neighbouring_lines", f"{mission}/{ra}", f"{mission}/{rb}",
                        np.flatnonzero(in_m & (r == ra)), np.flatnonzero(in_m & (r == rb))))
    return out


def link(seen: sparse.csr_matrix, axes: NDArray[np.float64], face_area: NDArray[np.float64], a: NDArray[np.int64],
         b: NDArray[np.int64], *, max_angle_deg: float = MAX_ANGLE_DEG,
         min_pair_overlap: float = MIN_PAIR_OVERLAP) -> tuple[float, float, int]:
    """(shared area m^2, smaller group's area m^2, linking frame pairs) of frame groups `a` and `b`.

    seen: (frames, faces) boolean visibility; axes: (frames, 3) unit optical axes; face_area: (faces,) m^2."""
    sa, sb = seen[a].astype(np.float64), seen[b].astype(np.float64)
    area_a = float(face_area[np.asarray(sa.sum(0)).ravel() > 0].sum())
    area_b = float(face_area[np.asarray(sb.sum(0)).ravel() > 0].sum())
    smaller = min(area_a, area_b)
    if smaller <= 0:
        return 0.0, smaller, 0
    common = (sa.multiply(face_area[None, :]).tocsr() @ sb.T).toarray()  # (|a|, |b|) common visible area
    own_a = np.asarray(sa @ face_area).ravel()
    own_b = np.asarray(sb @ face_area).ravel()
    small = np.minimum(own_a[:, None], own_b[None, :])
    cos = axes[a] @ axes[b].T
    pairs = (common >= min_pair_overlap * np.maximum(small, 1e-12)) & (common > 0) & (cos >= np.cos(np.radians(max_angle_deg)) - 1e-9)
    if not pairs.any():
        return 0.0, smaller, 0
    # Faces seen by both frames of some linking pair: a face of frame i in a, also seen by a frame j in b that i
    # links to.
    reach = (sparse.csr_matrix(pairs.astype(np.float64)) @ sb).tocsr()
    shared = np.asarray(sa.multiply(reach > 0).sum(0)).ravel() > 0
    return float(face_area[shared].sum()), smaller, int(pairs.sum())


def connectivity(seen: sparse.csr_matrix, axes: NDArray[np.float64], face_area: NDArray[np.float64],
                 missions: list[str], rows: list[int], *, other_missions: bool = False, **kw: float) -> list[Link]:
    """Every link of group_pairs, measured."""
    out = []
    for kind, la, lb, a, b in group_pairs(missions, rows, other_missions=other_missions, seen=seen):
        shared, smaller, n = link(seen, axes, face_area, a, b, **kw)
        out.append(Link(kind, la, lb, shared, smaller, shared / smaller if smaller > 0 else 0.0, n))
    return out


def plan_connectivity(cells_seen: sparse.csr_matrix, rotations: NDArray[np.float64], cell_m: float,
                      missions: list[str], rows: list[int]) -> list[Link]:
    """Links of a plan from the evaluation's surface cells seen per frame (frames, cells; voxels of edge cell_m
    metres, each counted as cell_m^2 of surface) and the frames' world-to-camera rotations (frames, 3, 3)."""
    axes = np.asarray(rotations, float)[:, 2, :]  # the optical axis in world coordinates
    area = np.full(cells_seen.shape[1], cell_m**2)
    return connectivity(cells_seen.tocsr(), axes, area, missions, rows, other_missions=True)
