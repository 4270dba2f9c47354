"""H1 pairs read in one vectorised call match the per-pair filtration look-ups they replaced (alpha and Rips)."""

from __future__ import annotations

import gudhi
import numpy as np
import pytest

from bridgeinspect.bolt_tda.homology import _pairs_to_arrays


def _plate_with_holes(n: int = 3000) -> np.ndarray:
    rng = np.random.default_rng(7)
    p = rng.uniform(0, 0.3, (n, 2))
    holes = np.array([[0.08, 0.08], [0.2, 0.1], [0.15, 0.22]])
    return p[np.linalg.norm(p[:, None] - holes[None], axis=2).min(1) > 0.012]


def _looked_up(st: gudhi.SimplexTree, to_scale, cap: float) -> tuple[np.ndarray, ...]:
    h1 = [(b, d) for b, d in st.persistence_pairs() if len(b) == 2]
    fb = to_scale(np.array([st.filtration(b) for b, _ in h1]))
    fd = np.array([st.filtration(d) if d else np.inf for _, d in h1])
    deaths = np.where(np.isfinite(fd), to_scale(np.where(np.isfinite(fd), fd, 0.0)), cap)
    keep = deaths > fb
    return fb[keep], deaths[keep]


@pytest.mark.parametrize("kind", ["alpha", "rips"])
def test_vectorised_pairs_equal_the_look_ups(kind: str) -> None:
    pts = _plate_with_holes()
    if kind == "alpha":
        st = gudhi.AlphaComplex(points=pts, precision="fast").create_simplex_tree(max_alpha_square=0.02**2)
        to_scale = lambda f: np.sqrt(np.maximum(f, 0.0))  # noqa: E731
    else:
        st = gudhi.RipsComplex(points=pts, max_edge_length=0.02).create_simplex_tree(max_dimension=2)
        to_scale = lambda f: np.asarray(f) / 2.0  # noqa: E731
    st.compute_persistence(homology_coeff_field=2, persistence_dim_max=False)
    b, d, _, _ = _pairs_to_arrays(st, to_scale, 0.02)
    b0, d0 = _looked_up(st, to_scale, 0.02)
    assert len(b) > 100 and np.array_equal(b, b0) and np.array_equal(d, d0)
    assert (d - b).max() > 0.009  # the three holes are there
