"""The sparse pipeline on small synthetic captures of the digital twin (rendered once, cached under /tmp)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sparse_runs import TWIN_ORIGIN, errors, run_capture

from bridgeinspect.sfm import export
from bridgeinspect.sfm.matching import PairingOptions, Strategy
from bridgeinspect.sfm.quality import combined_stats, digest, report_png
from bridgeinspect.sfm.sparse import SparseOptions, camera_centres


def test_splice_plate_registers_and_is_accurate(splice_run) -> None:
    cap, got, res, stages = splice_run.cap, splice_run.got, splice_run.res, splice_run.stages
    assert res.strategy is Strategy.EXHAUSTIVE  # auto below 60 images
    assert len(res.models) == 1
    rec = res.models[0].reconstruction
    stats = combined_stats([rec])
    assert stats["registered_images"] >= 0.95 * len(cap.names)
    assert stats["mean_reprojection_error_px"] < 1.0
    assert stats["mean_track_length"] > 3
    rmse, err, est, gt = errors(cap, got, rec)
    assert rmse < 0.05, f"camera centres {rmse * 100:.1f} cm RMSE after similarity alignment"
    # Shared radial camera: one camera, focal length near the truth (480 px at 640 x 480).
    assert rec.num_cameras() == 1
    cam = next(iter(rec.cameras.values()))
    assert cam.model_name == "RADIAL" and abs(cam.mean_focal_length() - cap.camera["fx"]) < 0.02 * cap.camera["fx"]
    # Georegistered to ENU from GPS with 1 m (horizontal) / 2 m (vertical) noise: metres, not centimetres.
    geo = res.models[0].georegistration
    assert geo is not None and geo.inlier_count >= 20 and geo.rmse_m < 3.5
    assert np.sqrt(((est - gt) ** 2).sum(1).mean()) < 1.5  # absolute, in the twin's ENU frame
    assert {"feature_extraction", "matching", "mapping", "georegistration"} <= set(stages)


def test_database_ids_follow_the_capture_order(splice_run) -> None:
    """The mapper breaks ties by image id: ids must not depend on which extraction thread finished first."""
    import pycolmap

    db = pycolmap.Database.open(splice_run.work / "sfm" / "database.db")
    try:
        by_id = [im.name for im in sorted(db.read_all_images(), key=lambda im: im.image_id)]
    finally:
        db.close()
    assert by_id == [im.file_name for im in splice_run.got.images]


def test_same_images_same_model_at_any_thread_count(ring17_runs) -> None:
    """Bit-identical models from 1 and 4 threads (extraction and matching use them; mapping runs on one)."""
    one, four = ring17_runs[1].res, ring17_runs[4].res
    assert [len(one.models), len(four.models)] == [1, 1]
    assert one.models[0].registered_names == four.models[0].registered_names
    assert len(one.models[0].registered_names) >= 16
    assert digest([one.models[0].reconstruction]) == digest([four.models[0].reconstruction])


def test_ring_of_17_is_one_model_whatever_the_seed(ring17_runs, tmp_path: Path) -> None:
    """The 17-view ring's database mapped with six RANSAC seeds: one model every time, every image once.

    Before issue #12 (ids in capture order, COLMAP's models as they came) 18 of 20 seeds gave a second, 2-image
    model: a seed whose camera went bogus, which COLMAP keeps as its first model whatever its size, and whose two
    images the full model registered again."""
    from dataclasses import replace

    from bridgeinspect.sfm import sparse

    run = ring17_runs[1]
    options = SparseOptions(threads=2)
    refine = sparse.refinement(run.got.priors, {cid: k + 1 for k, cid in enumerate(run.got.priors)},
                               options.refine_intrinsics)
    for seed in range(6):
        recs = sparse._map(run.work / "sfm" / "database.db", run.image_dir, tmp_path / f"map{seed}",
                           replace(options, seed=seed), refine, run.res.gps_prior_used, len(run.got.images),
                           lambda *a: None)
        sizes = [r.num_reg_images() for r in recs]
        assert len(recs) == 1 and sizes[0] >= 16, (seed, sizes)


def test_cameras_document_and_report(splice_run, tmp_path: Path) -> None:
    cap, got, res = splice_run.cap, splice_run.got, splice_run.res
    m = res.models[0]
    doc = export.cameras_document(m.reconstruction, image_ids=got.image_ids, camera_ids={1: "cam"},
                                  frame=TWIN_ORIGIN, georegistration=m.georegistration)
    assert len(doc["images"]) == m.reconstruction.num_reg_images()
    e = doc["images"][0]
    r, t, c = np.array(e["rotation_matrix"]), np.array(e["translation"]), np.array(e["centre_enu"])
    assert np.allclose(-r.T @ t, c, atol=1e-9)
    assert e["image_id"] in cap.names and e["camera_id"] == "cam"
    assert abs(e["centre_wgs84"]["latitude_deg"] - TWIN_ORIGIN.latitude_deg) < 1e-3
    assert doc["cameras"][0]["model"] == "RADIAL" and len(doc["cameras"][0]["params"]) == 5
    tar = export.sparse_model_tar(m.reconstruction, tmp_path / "m", tmp_path / "m.tar")
    import tarfile

    with tarfile.open(tar) as tf:
        assert {"cameras.bin", "images.bin", "points3D.bin"} <= set(tf.getnames())
    xyz, rgb = export.sparse_points(m.reconstruction)
    ply = export.write_ply(tmp_path / "s.ply", xyz, rgb)
    assert ply.read_bytes().startswith(b"ply") and len(xyz) == m.reconstruction.num_points3D()
    png = report_png([np.array([e["centre_enu"] for e in doc["images"]])], [None], "t")
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_girder_span_gps_clustered(tmp_path: Path) -> None:
    """40 images of one bay line and the next at 640 x 480, seed 002's GPS-clustered matching with priors."""
    run = run_capture("girder-span", tmp_path, {"count": 40}, strategy=Strategy.GPS_CLUSTERED,
                      pairing=PairingOptions(window=10, cluster_count=3))
    cap, got, res = run.cap, run.got, run.res
    assert res.strategy is Strategy.GPS_CLUSTERED and res.gps_prior_used
    assert len(set(res.cluster_labels.tolist())) == 3
    assert res.pair_count < 40 * 39 // 2  # fewer pairs than exhaustive
    registered = sum(m.reconstruction.num_reg_images() for m in res.models)
    assert registered >= 0.9 * len(cap.names)
    if len(res.models) > 1 or any(m.merged_from for m in res.models):
        assert any("split into" in w for w in res.warnings)  # a split is always reported
    rmse, err, _, _ = errors(cap, got, res.models[0].reconstruction)
    assert rmse < 0.5, f"largest model: {rmse:.2f} m RMSE after alignment"


def test_cpu_dense_splice_plate_against_the_twin(splice_run, tmp_path: Path) -> None:
    """CPU SGBM dense cloud of 8 reference views, in the twin's frame, against its true surface."""
    import open3d as o3d
    import pycolmap
    from synthetic_captures import true_mesh

    from bridgeinspect.sfm import dense, surface
    from bridgeinspect.sfm.georegistration import umeyama
    from bridgeinspect.sfm.sparse import to_sim3d

    cap, got, res = splice_run.cap, splice_run.got, splice_run.res
    rec = pycolmap.Reconstruction(res.models[0].reconstruction)
    cen = camera_centres(rec)
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    rec.transform(to_sim3d(umeyama(np.array(list(cen.values())), cap.centres[idx])))
    done: list[int] = []
    cloud = dense.densify(rec, splice_run.image_dir, tmp_path,
                          dense.DenseOptions(neighbor_views=4, threads=2, max_reference_views=8),
                          progress=lambda d, n, m: done.append(d))
    assert cloud is not None and done[-1] == 8
    cloud = surface.clean(cloud)
    assert len(cloud.points) > 10000 and cloud.colors.dtype == np.uint8
    assert np.allclose(np.linalg.norm(cloud.normals, axis=1), 1.0, atol=1e-3)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(true_mesh("splice-plate")))
    dist = scene.compute_distance(o3d.core.Tensor(cloud.points.astype(np.float32))).numpy()
    assert (dist < 0.010).mean() > 0.995 and (dist < 0.005).mean() > 0.9
    # Completeness over the plate face eight views see. Depth edges and openings are eroded so that the plate is
    # not smeared into the bolt holes, which costs coverage near every bolt head. The model is the same every run
    # (issue #12): 79.4 % at 5 mm, 92.8 % at 10 mm. Over RANSAC seeds 0-9 (bench/repeat_study.py --seeds
    # --dense-views 8: equally valid models, the spread another machine's rounding could give) 79.0-80.9 % and
    # 91.9-93.5 %; the bounds sit 4 points below the worst seed.
    from dense_truth import dense_metrics, signed_distances, splice_truth

    m = dense_metrics(cloud.points, np.array(list(camera_centres(rec).values())))
    assert m["completeness_curve"]["10mm"] > 0.88 and m["completeness_5mm"] > 0.75, m
    # The sparse model's own points lie behind the true surface (its refined distortion and the camera-centre
    # alignment), stereo within a few tenths of a millimetre of them. Seeds 0-9: the sparse points -0.40 to
    # -0.55 mm, the dense cloud -0.24 to -0.53 mm, the two at most 0.16 mm apart (seed 0: -0.55 / -0.53 mm).
    sparse = np.array([p.xyz for p in rec.points3D.values()])
    sd = signed_distances(sparse, splice_truth())
    sparse_offset_mm = float(np.median(sd[np.abs(sd) < 0.02])) * 1000
    assert abs(m["median_signed_error_mm"] - sparse_offset_mm) < 0.5, (m, sparse_offset_mm)
    assert abs(m["median_signed_error_mm"]) < 1.5, m
    path, triangles = surface.mesh(cloud, tmp_path / "mesh.ply", depth=8)
    assert triangles > 1000 and path.read_bytes().startswith(b"ply")
