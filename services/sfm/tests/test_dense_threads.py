"""The CPU dense cloud is the same at any thread count: reference views are independent, OpenCV runs one thread
per worker (SGBM's 3-way mode stripes rows over OpenCV's threads, so that matters), and the cloud is assembled in
view order."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def test_dense_cloud_is_the_same_at_any_thread_count(splice_run, tmp_path: Path) -> None:
    from bridgeinspect.sfm import dense

    rec = splice_run.res.models[0].reconstruction
    clouds = [dense.densify(rec, splice_run.image_dir, tmp_path / f"t{t}",
                            dense.DenseOptions(neighbor_views=4, threads=t, max_reference_views=5)) for t in (1, 2, 3)]
    assert len(clouds[0].points) > 10000
    for c in clouds[1:]:
        assert np.array_equal(c.points, clouds[0].points) and np.array_equal(c.colors, clouds[0].colors)
        assert np.array_equal(c.normals, clouds[0].normals)
    fast = [dense.densify(rec, splice_run.image_dir, tmp_path / f"fast{t}",
                          dense.DenseOptions(threads=t, max_reference_views=3, sgbm_mode="3way")) for t in (1, 2)]
    assert len(fast[0].points) > 5000 and np.array_equal(fast[0].points, fast[1].points)
