"""The sparse pipeline on small synthetic captures of the digital twin (rendered once, cached under /tmp)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from synthetic_captures import capture

from bridgeinspect.sfm import export
from bridgeinspect.sfm.georegistration import EnuFrame, alignment_rmse
from bridgeinspect.sfm.matching import PairingOptions, Strategy
from bridgeinspect.sfm.pipeline import ImageSource, intake
from bridgeinspect.sfm.quality import combined_stats, report_png
from bridgeinspect.sfm.sparse import SparseOptions, camera_centres, run_sparse

TWIN_ORIGIN = EnuFrame(-33.8166, 150.8710, 30.0)


def _run(name: str, tmp: Path, **kw) -> tuple:
    cap = capture(name, **kw.pop("capture", {}))
    srcs = [ImageSource(n, (lambda p, n=n: shutil.copyfile(cap.images / n, p)), ".jpg") for n in cap.names]
    got = intake(srcs, tmp / "images", frame=TWIN_ORIGIN)
    if name == "splice-plate":
        _SPLICE_IMAGES[:] = [tmp / "images"]
    stages: list[str] = []
    res = run_sparse(got.images, got.priors, tmp / "sfm", tmp / "images", SparseOptions(threads=2, **kw),
                     progress=lambda s, d, n, m: stages.append(s))
    return cap, got, res, stages


def _errors(cap, got, rec) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:  # noqa: ANN001
    cen = camera_centres(rec)
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    est, gt = np.array(list(cen.values())), cap.centres[idx]
    rmse, err = alignment_rmse(est, gt)
    return rmse, err, est, gt


@pytest.fixture(scope="module")
def splice(tmp_path_factory):  # noqa: ANN201
    return _run("splice-plate", tmp_path_factory.mktemp("splice"), capture={"count": 33})


def test_splice_plate_registers_and_is_accurate(splice) -> None:  # noqa: ANN001
    cap, got, res, stages = splice
    assert res.strategy is Strategy.EXHAUSTIVE  # auto below 60 images
    assert len(res.models) == 1
    rec = res.models[0].reconstruction
    stats = combined_stats([rec])
    assert stats["registered_images"] >= 0.95 * len(cap.names)
    assert stats["mean_reprojection_error_px"] < 1.0
    assert stats["mean_track_length"] > 3
    rmse, err, est, gt = _errors(cap, got, rec)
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


def test_database_ids_follow_the_capture_order(splice) -> None:  # noqa: ANN001
    """The mapper breaks ties by image id: ids must not depend on which extraction thread finished first."""
    import pycolmap

    cap, got, res, _ = splice
    db = pycolmap.Database.open(_SPLICE_IMAGES[0].parent / "sfm" / "database.db")
    try:
        by_id = [im.name for im in sorted(db.read_all_images(), key=lambda im: im.image_id)]
    finally:
        db.close()
    assert by_id == [im.file_name for im in got.images]


def _ring17(tmp: Path, threads: int) -> tuple:
    """The contract test's 17 images (every other of the 33-image ring) through the sparse pipeline."""
    cap = capture("splice-plate", count=33)
    names = cap.names[::2]
    srcs = [ImageSource(n, (lambda p, n=n: shutil.copyfile(cap.images / n, p)), ".jpg") for n in names]
    got = intake(srcs, tmp / "images", frame=TWIN_ORIGIN)
    res = run_sparse(got.images, got.priors, tmp / "sfm", tmp / "images", SparseOptions(threads=threads))
    return got, res


def test_same_images_same_model_at_any_thread_count(tmp_path: Path) -> None:
    """Bit-identical models from 1 and 4 threads (extraction and matching use them; mapping runs on one)."""
    from bridgeinspect.sfm.quality import digest

    runs = [_ring17(tmp_path / str(t), t) for t in (1, 4)]
    assert [len(res.models) for _, res in runs] == [1, 1]
    assert runs[0][1].models[0].registered_names == runs[1][1].models[0].registered_names
    assert digest([runs[0][1].models[0].reconstruction]) == digest([runs[1][1].models[0].reconstruction])


def test_ring_of_17_is_one_model_whatever_the_seed(tmp_path: Path) -> None:
    """The 17-view ring's database mapped with six RANSAC seeds: one model every time, every image once.

    Before issue #12 (ids in capture order, COLMAP's models as they came) 18 of 20 seeds gave a second, 2-image
    model: a seed whose camera went bogus, which COLMAP keeps as its first model whatever its size, and whose two
    images the full model registered again."""
    from dataclasses import replace

    from bridgeinspect.sfm import sparse

    got, res = _ring17(tmp_path, 2)
    options = SparseOptions(threads=2)
    refine = sparse.refinement(got.priors, {cid: k + 1 for k, cid in enumerate(got.priors)}, options.refine_intrinsics)
    for seed in range(6):
        recs = sparse._map(tmp_path / "sfm" / "database.db", tmp_path / "images", tmp_path / f"map{seed}",
                           replace(options, seed=seed), refine, res.gps_prior_used, len(got.images), lambda *a: None)
        sizes = [r.num_reg_images() for r in recs]
        assert len(recs) == 1 and sizes[0] >= 16, (seed, sizes)


def test_cameras_document_and_report(splice, tmp_path: Path) -> None:  # noqa: ANN001
    cap, got, res, _ = splice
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
    cap, got, res, _ = _run("girder-span", tmp_path, capture={"count": 40}, strategy=Strategy.GPS_CLUSTERED,
                              pairing=PairingOptions(window=10, cluster_count=3))
    assert res.strategy is Strategy.GPS_CLUSTERED and res.gps_prior_used
    assert len(set(res.cluster_labels.tolist())) == 3
    assert res.pair_count < 40 * 39 // 2  # fewer pairs than exhaustive
    registered = sum(m.reconstruction.num_reg_images() for m in res.models)
    assert registered >= 0.9 * len(cap.names)
    if len(res.models) > 1 or any(m.merged_from for m in res.models):
        assert any("split into" in w for w in res.warnings)  # a split is always reported
    rmse, err, _, _ = _errors(cap, got, res.models[0].reconstruction)
    assert rmse < 0.5, f"largest model: {rmse:.2f} m RMSE after alignment"


def test_cpu_dense_splice_plate_against_the_twin(splice, tmp_path: Path) -> None:  # noqa: ANN001
    """CPU SGBM dense cloud of 8 reference views, in the twin's frame, against its true surface."""
    import open3d as o3d
    from synthetic_captures import true_mesh

    from bridgeinspect.sfm import dense, surface
    from bridgeinspect.sfm.georegistration import umeyama
    from bridgeinspect.sfm.sparse import to_sim3d

    cap, got, res, _ = splice
    rec = pycolmap_copy(res.models[0].reconstruction)
    cen = camera_centres(rec)
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    rec.transform(to_sim3d(umeyama(np.array(list(cen.values())), cap.centres[idx])))
    done: list[int] = []
    cloud = dense.densify(rec, _image_dir(res), tmp_path,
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
    # not smeared into the bolt holes, which costs coverage near every bolt head: measured 77 % at 5 mm and
    # 90-91 % at 10 mm with eight views (85 % / 95 % with every view, asserted in test_dense_twin.py).
    from dense_truth import dense_metrics, signed_distances, splice_truth

    m = dense_metrics(cloud.points, np.array(list(camera_centres(rec).values())))
    assert m["completeness_curve"]["10mm"] > 0.8 and m["completeness_5mm"] > 0.7, m
    # The sparse model's own points lie about 1.2 mm behind the true surface (its refined distortion and the
    # camera-centre alignment); stereo adds -0.5 to -0.7 mm to that at 640 x 480. Measured: -1.7 to -1.9 mm.
    sparse = np.array([p.xyz for p in rec.points3D.values()])
    sd = signed_distances(sparse, splice_truth())
    sparse_offset_mm = float(np.median(sd[np.abs(sd) < 0.02])) * 1000
    assert abs(m["median_signed_error_mm"] - sparse_offset_mm) < 1.0, (m, sparse_offset_mm)
    assert abs(m["median_signed_error_mm"]) < 2.5, m
    path, triangles = surface.mesh(cloud, tmp_path / "mesh.ply", depth=8)
    assert triangles > 1000 and path.read_bytes().startswith(b"ply")


def pycolmap_copy(rec):  # noqa: ANN001, ANN201
    import pycolmap

    return pycolmap.Reconstruction(rec)


def _image_dir(res) -> Path:  # noqa: ANN001
    return _SPLICE_IMAGES[0]


_SPLICE_IMAGES: list[Path] = []
