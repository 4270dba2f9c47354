"""Shortest representative cycles of significant H1 classes (seed 000 §3.5). Lengths in metres.

For a class born at scale b and killed by triangle T at scale d, the cycle is drawn in the complex filtered
at the interval's midpoint m = (b + d) / 2, as the shortest closed path there that winds once round the void.

Why not simply the shortest path between the ends of the birth edge (without that edge)? Under the elder rule
the birth edge is only the *last* edge to close *some* loop round the void, and on a noisy plate at scale b that
loop can run round dozens of noise holes that die soon after, so the edge may lie far from the void. The void
itself is marked by T: T is not yet in the complex at m, so T's centroid c lies in the void. A ray is cast from
c in the plate plane and the search runs on a double cover of the graph whose sheet flips at every edge that
crosses the ray; a path from (x, sheet 0) to (x, sheet 1) is a closed walk crossing the ray an odd number of
times, i.e. round c. Seeds are T's vertices and the birth edge's ends (which the brief's rule would use when
they are near); the shortest such cycle wins. Only vertices near the void take part, keeping searches small.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .homology import H1Diagram


@dataclass
class Cycle:
    """A representative cycle: vertex ids of the diagram's complex, its plane polygon and fitted circle."""

    feature: int
    vertices: np.ndarray  # (k,) vertex ids, in order round the cycle
    polygon_uv: np.ndarray  # (k, 2) in-plane coordinates (metres)
    centre_uv: np.ndarray  # (2,) circle-fit centre, in-plane (metres)
    diameter_m: float  # circle-fit diameter
    length_m: float  # cycle length


def fit_circle(uv: np.ndarray) -> tuple[np.ndarray, float]:
    """Algebraic (Kasa) least-squares circle through 2D points: centre (2,) and radius (metres)."""
    x, y = uv[:, 0], uv[:, 1]
    a = np.column_stack([x, y, np.ones_like(x)])
    rhs = x**2 + y**2
    sol, *_ = np.linalg.lstsq(a, rhs, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    r = float(np.sqrt(max(sol[2] + cx**2 + cy**2, 0.0)))
    return np.array([cx, cy]), r


def shortest_cycle(
    diagram: H1Diagram,
    feature: int,
    *,
    plane_uv: np.ndarray,
    weights_xyz: np.ndarray | None = None,
) -> Cycle | None:
    """Shortest cycle of H1 class ``feature`` at its interval's midpoint, or None if none closes.

    ``plane_uv`` gives each complex vertex's in-plane coordinates (the ray test); ``weights_xyz`` the
    coordinates whose Euclidean lengths weight the edges (defaults to ``plane_uv``).
    """
    xyz = plane_uv if weights_xyz is None else weights_xyz
    a, b = (int(v) for v in diagram.birth_edges[feature])
    mid = 0.5 * (diagram.births_m[feature] + diagram.deaths_m[feature])
    tri = diagram.death_triangles[feature]
    centre = plane_uv[tri].mean(axis=0) if (tri >= 0).all() else 0.5 * (plane_uv[a] + plane_uv[b])
    radius = 2.5 * diagram.deaths_m[feature] + 2.0 * mid
    near = np.linalg.norm(plane_uv - centre, axis=1) <= radius
    e = diagram.edges
    keep = (diagram.edge_scale_m <= mid) & near[e[:, 0]] & near[e[:, 1]]
    e = e[keep]
    local = np.flatnonzero(near)
    remap = -np.ones(len(plane_uv), np.int64)
    remap[local] = np.arange(len(local))
    i, j = remap[e[:, 0]], remap[e[:, 1]]
    n = len(local)
    w = np.linalg.norm(xyz[e[:, 0]] - xyz[e[:, 1]], axis=1) + 1e-12

    def crosses(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        # Segment p-q crosses the ray from `centre` along +u.
        dp, dq = p - centre, q - centre
        straddle = (dp[:, 1] > 0) != (dq[:, 1] > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = dp[:, 1] / (dp[:, 1] - dq[:, 1])
        x = dp[:, 0] + t * (dq[:, 0] - dp[:, 0])
        return straddle & (x > 0)

    cr = crosses(plane_uv[e[:, 0]], plane_uv[e[:, 1]])
    # Double cover: sheet s of vertex k is node k + s * n; a crossing edge joins opposite sheets.
    src = np.concatenate([i, i + n])
    dst = np.concatenate([np.where(cr, j + n, j), np.where(cr, j, j + n)])
    ww = np.concatenate([w, w])
    g = coo_matrix((ww, (src, dst)), shape=(2 * n, 2 * n)).tocsr()
    g = g.maximum(g.T)
    seeds = [int(remap[v]) for v in ([*tri.tolist(), a, b] if (tri >= 0).all() else [a, b]) if remap[v] >= 0]
    seeds = sorted(set(seeds))
    dist, pred = dijkstra(g, directed=False, indices=seeds, return_predecessors=True)
    loop = np.array([dist[k, s + n] for k, s in enumerate(seeds)])
    if not np.isfinite(loop).any():
        return None
    k = int(np.argmin(loop))
    start, target = seeds[k], seeds[k] + n
    path = [target]
    while path[-1] != start:
        path.append(int(pred[k, path[-1]]))
        if path[-1] < 0:
            return None
    verts = local[np.array(path[:-1][::-1]) % n]
    poly = plane_uv[verts]
    length = float(loop[k])
    if len(verts) >= 3:
        centre_fit, r = fit_circle(poly)
    else:  # pragma: no cover - a cycle has at least three vertices
        centre_fit, r = poly.mean(axis=0), 0.0
    return Cycle(feature, verts, poly, centre_fit, 2 * r, length)
