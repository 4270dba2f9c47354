"""A small two-girder bridge made of boxes, sampled on its surfaces with outward normals: plain arrays with
known per-point classes for the segmentation tests (the twin's clouds are the study's, too slow for a unit test).
"""

from __future__ import annotations

import numpy as np

from bridgeinspect.mapper.regiongrowing import BEARING, CROSS_FRAME, DECK, GIRDER, GROUND, PIER

# (class, element id, lo, hi) in metres; x along the bridge
BOXES = [
    (DECK, 0, (0.0, -3.0, 4.0), (16.0, 3.0, 4.22)),
    (GIRDER, 1, (0.3, -1.65, 3.0), (15.7, -1.35, 4.0)),
    (GIRDER, 2, (0.3, 1.35, 3.0), (15.7, 1.65, 4.0)),
    *[(CROSS_FRAME, 3 + k, (x - 0.01, -1.35, 3.1), (x + 0.01, 1.35, 3.9)) for k, x in enumerate((4.0, 12.0))],
    (PIER, 5, (7.5, -2.0, 0.0), (8.5, 2.0, 2.9)),
    (BEARING, 6, (7.7, -1.7, 2.9), (8.0, -1.3, 3.0)),
    (BEARING, 7, (7.7, 1.3, 2.9), (8.0, 1.7, 3.0)),
]
GROUND_BOX = (GROUND, 8, (-2.0, -8.0, -0.01), (18.0, 8.0, 0.0))


def box_cloud(spacing_m: float = 0.04, noise_m: float = 0.002, seed: int = 0
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Points (N,3), normals, colours (uint8), class and element id per point."""
    rng = np.random.default_rng(seed)
    pts, nrm, cls, eid = [], [], [], []
    for c, e, lo, hi in [*BOXES, GROUND_BOX]:
        lo, hi = np.array(lo), np.array(hi)
        for ax in range(3):
            for side in (0, 1):
                if c == GROUND and not (ax == 2 and side == 1):
                    continue  # only the ground's top
                a, b = [k for k in range(3) if k != ax]
                area = (hi[a] - lo[a]) * (hi[b] - lo[b])
                n = rng.poisson(area / spacing_m**2)
                p = lo + rng.random((n, 3)) * (hi - lo)
                p[:, ax] = hi[ax] if side else lo[ax]
                nv = np.zeros((n, 3))
                nv[:, ax] = 1.0 if side else -1.0
                pts.append(p)
                nrm.append(nv)
                cls.append(np.full(n, c))
                eid.append(np.full(n, e))
    p = np.concatenate(pts) + rng.normal(0, noise_m, (sum(len(x) for x in pts), 3))
    cl = np.concatenate(cls)
    col = np.where(cl[:, None] == GROUND, [90, 110, 60], [150, 150, 150]).astype(np.uint8)
    return p, np.concatenate(nrm), col, cl, np.concatenate(eid)


TYPES = {0: "deck", 1: "steel_girder", 2: "steel_girder", 3: "cross_frame", 4: "cross_frame", 5: "pier_wall",
         6: "bearing", 7: "bearing", 8: "ground"}
