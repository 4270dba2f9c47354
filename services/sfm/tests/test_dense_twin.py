"""CPU dense reconstruction of the splice-plate twin capture (33 images, 640 x 480, every view a reference)
against the twin's true surface: the issue #5 acceptance measures at test size. The 1024 x 768 acceptance
(the dataset's resolution, where the missing bolt's hole is a gap) runs in bench/bench_sfm.py."""

from __future__ import annotations

import numpy as np
import pycolmap
import pytest

from bridgeinspect.sfm.dense import Cloud
from bridgeinspect.sfm.georegistration import umeyama
from bridgeinspect.sfm.sparse import camera_centres, to_sim3d


@pytest.fixture(scope="module")
def splice_dense(splice_run, tmp_path_factory) -> tuple[pycolmap.Reconstruction, Cloud, list[tuple[int, int]]]:
    from bridgeinspect.sfm import dense, surface

    cap, got = splice_run.cap, splice_run.got
    rec = pycolmap.Reconstruction(splice_run.res.models[0].reconstruction)
    cen = camera_centres(rec)
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    rec.transform(to_sim3d(umeyama(np.array(list(cen.values())), cap.centres[idx])))  # into the twin's frame
    done: list[tuple[int, int]] = []
    cloud = dense.densify(rec, splice_run.image_dir, tmp_path_factory.mktemp("dense-twin"),
                          dense.DenseOptions(neighbor_views=4, threads=2), progress=lambda d, n, m: done.append((d, n)))
    return rec, surface.clean(cloud), done


@pytest.mark.slow
# pytest's 600 s guard is for hangs: this is the longest item (SGBM on every view, both ways), and with its own
# sparse run it passed 600 s at a load of 11-13 on 2 cores. The guard must not turn a busy machine into a failure.
@pytest.mark.timeout(1800)
def test_dense_accuracy_completeness_and_hole_at_640(splice_dense) -> None:
    from dense_truth import dense_metrics

    rec, cloud, done = splice_dense
    assert done[-1] == (rec.num_reg_images(), rec.num_reg_images())
    m = dense_metrics(cloud.points, np.array(list(camera_centres(rec).values())))
    acc, comp = m["accuracy_curve"], m["completeness_curve"]
    # Measured: 95.4 % within 5 mm, 100 % within 10 mm; completeness 85.5 % at 5 mm, 95.1 % at 10 mm.
    assert acc["5mm"] > 0.92 and acc["10mm"] > 0.995, m
    assert comp["5mm"] > 0.8 and comp["10mm"] > 0.9, m
    # Measured -1.5 to -1.75 mm: the sparse model's own points lie about 1.2 mm behind the surface (its refined
    # distortion and the camera-centre alignment), stereo adds a few tenths of a millimetre.
    from dense_truth import signed_distances, splice_truth

    sd = signed_distances(np.array([p.xyz for p in rec.points3D.values()]), splice_truth())
    sparse_offset_mm = float(np.median(sd[np.abs(sd) < 0.02])) * 1000
    assert abs(m["median_signed_error_mm"] - sparse_offset_mm) < 1.0, (m, sparse_offset_mm)
    assert abs(m["median_signed_error_mm"]) < 2.5, m
    # At 2.9 mm per pixel the 24 mm hole (8 px) is thinned (about half the plate's density), not a gap.
    hole = m["missing_bolt_holes"][0]
    assert hole["hole_over_control"] < 0.9, hole
    assert np.allclose(np.linalg.norm(cloud.normals, axis=1), 1.0, atol=1e-3)
