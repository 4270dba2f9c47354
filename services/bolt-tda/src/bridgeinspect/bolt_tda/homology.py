"""Persistent homology of a connection cloud (seed 000 §3.4.1): H1 diagrams with their birth/death simplices.

Three complexes, all through gudhi:
- ``alpha3d``: the paper's Alpha complex of the 3D cloud;
- ``alpha2d``: the Alpha complex of the front layer projected onto the plate plane (far cheaper: a 2D Delaunay
  triangulation instead of a 3D one, and about a fifth of the simplices);
- ``rips``: a Vietoris-Rips baseline (benchmarks only; its cost grows with the neighbourhood size).

Scale: gudhi's Alpha filtration is the squared circumradius; diagrams here are in *radius* units (metres,
the square root), so a round hole of radius r dies at about r whatever the density. For Rips the scale is half
the edge length, for comparability.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import gudhi
import numpy as np

# Filtration values (squared radius for alpha, edge length for Rips) -> scale in metres, vectorised.
ToScale = Callable[[np.ndarray], np.ndarray]


@dataclass
class H1Diagram:
    """H1 persistence pairs in radius units (metres) and the simplices that create and kill them."""

    complex_name: str
    births_m: np.ndarray  # (k,)
    deaths_m: np.ndarray  # (k,) capped at max_scale_m for classes alive at the end of the filtration
    birth_edges: np.ndarray  # (k, 2) vertex ids of the edge that creates each class
    death_triangles: np.ndarray  # (k, 3) vertex ids of the triangle that kills it; -1 if it never dies
    n_points: int
    n_simplices: int
    seconds: float
    max_scale_m: float
    points: np.ndarray = field(repr=False)  # (n, d) coordinates the complex was built on
    source_index: np.ndarray = field(repr=False)  # (n,) row of each vertex in the caller's array
    edges: np.ndarray = field(repr=False)  # (E, 2) every edge of the complex
    edge_scale_m: np.ndarray = field(repr=False)  # (E,) edge filtration in radius units

    @property
    def lifetimes_m(self) -> np.ndarray:
        """Death minus birth (metres)."""
        return self.deaths_m - self.births_m


def _pairs_to_arrays(st: gudhi.SimplexTree, to_scale: ToScale, max_scale_m: float,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """H1 pairs as arrays: births and deaths (scale units), birth edges, death triangles (-1 when none).

    Filtration values are gathered raw and converted to scale units in one vectorised call: converting each
    pair's two values with numpy scalars cost more than the persistence computation itself.
    """
    h1 = [(b, d) for b, d in st.persistence_pairs() if len(b) == 2]
    bed = [b for b, _ in h1]
    dtri = [d if len(d) == 3 else (-1, -1, -1) for _, d in h1]
    # gudhi lists a dimension's intervals in the order of its pairs (the same stored pairs): one vectorised call
    # instead of two filtration look-ups per pair (0.06 s, against 0.01-0.02, of about 1 CPU s per benchmark connection).
    iv = st.persistence_intervals_in_dimension(1).reshape(-1, 2)
    if len(iv) == len(h1):
        fb, fd = iv[:, 0], iv[:, 1]
    else:
        fb = [st.filtration(b) for b, _ in h1]
        fd = [st.filtration(d) if d else np.inf for _, d in h1]
    births = to_scale(np.asarray(fb, float))
    fd_arr = np.asarray(fd, float)
    deaths = np.where(np.isfinite(fd_arr), to_scale(np.where(np.isfinite(fd_arr), fd_arr, 0.0)), max_scale_m)
    keep = deaths > births
    return (
        births[keep], deaths[keep],
        np.asarray(bed, np.int64).reshape(-1, 2)[keep], np.asarray(dtri, np.int64).reshape(-1, 3)[keep],
    )


def _edges(st: gudhi.SimplexTree, to_scale: ToScale) -> tuple[np.ndarray, np.ndarray]:
    sk = [(s, f) for s, f in st.get_skeleton(1) if len(s) == 2]
    if not sk:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    e = np.array([s for s, _ in sk], np.int64)
    f = to_scale(np.array([f for _, f in sk], float))
    return e, f


def unique_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points with exact duplicates removed (so complex vertex ids are row indices), and the rows kept."""
    _, idx = np.unique(points, axis=0, return_index=True)
    idx = np.sort(idx)
    return points[idx], idx


def alpha_h1(points: np.ndarray, *, max_scale_m: float, complex_name: str | None = None) -> H1Diagram:
    """H1 diagram of the Alpha complex of 2D or 3D ``points`` up to radius ``max_scale_m`` (metres).

    Capping the filtration keeps only hole-sized features (and saves time): larger loops, such as the spaces
    between neighbouring bolt heads in 3D, are never born.
    """
    t0 = time.perf_counter()
    pts, src = unique_points(np.asarray(points, float))
    ac = gudhi.AlphaComplex(points=pts, precision="fast")
    st = ac.create_simplex_tree(max_alpha_square=max_scale_m**2)
    st.compute_persistence(homology_coeff_field=2, persistence_dim_max=False)
    to_scale = lambda f: np.sqrt(np.maximum(f, 0.0))  # noqa: E731 - squared radius -> radius
    b, d, be, dt = _pairs_to_arrays(st, to_scale, max_scale_m)
    edges, escale = _edges(st, to_scale)
    name = complex_name or f"alpha{pts.shape[1]}d"
    return H1Diagram(name, b, d, be, dt, len(pts), st.num_simplices(), time.perf_counter() - t0, max_scale_m, pts, src, edges, escale)


def rips_h1(points: np.ndarray, *, max_scale_m: float) -> H1Diagram:
    """H1 diagram of the Vietoris-Rips complex (edges up to 2 * max_scale_m long), for benchmarks."""
    t0 = time.perf_counter()
    pts, src = unique_points(np.asarray(points, float))
    rc = gudhi.RipsComplex(points=pts, max_edge_length=2 * max_scale_m)
    st = rc.create_simplex_tree(max_dimension=2)
    st.compute_persistence(homology_coeff_field=2, persistence_dim_max=False)
    to_scale = lambda f: np.asarray(f) / 2.0  # noqa: E731 - edge length -> half length
    b, d, be, dt = _pairs_to_arrays(st, to_scale, max_scale_m)
    edges, escale = _edges(st, to_scale)
    return H1Diagram("rips", b, d, be, dt, len(pts), st.num_simplices(), time.perf_counter() - t0, max_scale_m, pts, src, edges, escale)
