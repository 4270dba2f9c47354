"""The sparse pipeline's COLMAP database (seed 000, COLMAP): cameras, image rows and ENU pose priors written,
SIFT features extracted, and image pairs matched and verified, in chunks that report progress and bound the
matcher's memory."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pycolmap

from .matching import Strategy, plan_pairs

if TYPE_CHECKING:
    from .sparse import CameraPrior, InputImage, Progress, SparseOptions

EXTRACT_CHUNK = 8  # images per extraction call (progress granularity)
MATCH_CHUNKS = 10
# Pairs per matching call, at most: COLMAP's matcher caches the features of every image a call touches (up to
# its block size, 1,225 images), so calls of pairs / MATCH_CHUNKS grow its memory with the capture
# (bench/bench_scale.py: 1,000 images, 1,345 pairs a call: +129 MiB over extraction; 337 pairs a call: +55 MiB).
MATCH_MAX_PAIRS = 300


def write_cameras(db: pycolmap.Database, priors: dict[str, CameraPrior]) -> dict[str, int]:
    ids = {}
    for cid, p in priors.items():
        cam = pycolmap.Camera.create_from_model_name(0, p.model, p.params[0], p.width, p.height)
        cam.params = np.asarray(p.params, float).tolist()
        cam.has_prior_focal_length = p.source in ("hint", "exif_sensor", "camera_db", "exif_35mm")
        ids[cid] = db.write_camera(cam)
    return ids


def write_images(db: pycolmap.Database, images: list[InputImage], colmap_cam: dict[str, int]) -> None:
    """Image rows (with a rig per camera and a frame per image) in capture order, before extraction.

    COLMAP's extractor numbers an image when its writer thread gets it, so with several threads the ids of a
    chunk come out in whatever order the threads finished (three runs of the 33-image splice-plate ring: three
    different orders). The mapper breaks its ties by image id (initial pair, next image), so the same photos
    mapped differently from run to run. Images already in the database keep their id; the extractor only adds
    their keypoints and descriptors."""
    rigs: dict[int, int] = {}
    for im in images:
        cam = colmap_cam[im.camera_id]
        sensor = pycolmap.sensor_t(pycolmap.SensorType.CAMERA, cam)
        if cam not in rigs:
            rig = pycolmap.Rig()
            rig.add_ref_sensor(sensor)
            rigs[cam] = db.write_rig(rig)
        image_id = db.write_image(pycolmap.Image(name=im.file_name, camera_id=cam))
        frame = pycolmap.Frame()
        frame.rig_id = rigs[cam]
        frame.add_data_id(pycolmap.data_t(sensor, image_id))
        db.write_frame(frame)


def extract(database: Path, image_dir: Path, images: list[InputImage], colmap_cam: dict[str, int],
            options: SparseOptions, progress: Progress) -> None:
    eo = pycolmap.FeatureExtractionOptions()
    eo.num_threads = options.threads
    eo.max_image_size = options.max_image_size_px
    eo.sift.max_num_features = options.max_features
    eo.sift.peak_threshold = options.sift_peak_threshold
    eo.sift.first_octave = options.sift_first_octave
    eo.sift.domain_size_pooling = options.sift_domain_size_pooling
    eo.use_gpu = pycolmap.has_cuda
    by_cam: dict[str, list[str]] = {}
    for im in images:
        by_cam.setdefault(im.camera_id, []).append(im.file_name)
    done = 0
    progress("feature_extraction", 0, len(images), f"extracting SIFT features from {len(images)} images")
    for cid, names in by_cam.items():
        ro = pycolmap.ImageReaderOptions()
        ro.existing_camera_id = colmap_cam[cid]
        for k in range(0, len(names), EXTRACT_CHUNK):
            chunk = names[k : k + EXTRACT_CHUNK]
            pycolmap.extract_features(database, image_dir, image_names=chunk, camera_mode=pycolmap.CameraMode.SINGLE,
                                      reader_options=ro, extraction_options=eo)
            done += len(chunk)
            progress("feature_extraction", done, len(images), f"features of {done} of {len(images)} images")


def write_priors(db: pycolmap.Database, images: list[InputImage], options: SparseOptions) -> None:
    """Replace the WGS84 priors COLMAP reads from EXIF with ENU ones (the caller's GPS may override EXIF)."""
    db.clear_pose_priors()
    cov = np.diag([options.gps_sigma_h_m**2, options.gps_sigma_h_m**2, options.gps_sigma_v_m**2])
    for im in images:
        if im.position_enu is None:
            continue
        row = db.read_image_with_name(im.file_name)
        if row is None:
            continue
        prior = pycolmap.PosePrior()
        prior.corr_data_id = pycolmap.data_t(pycolmap.sensor_t(pycolmap.SensorType.CAMERA, row.camera_id), row.image_id)
        prior.position = np.asarray(im.position_enu, float)
        prior.position_covariance = cov
        prior.coordinate_system = pycolmap.PosePriorCoordinateSystem.CARTESIAN
        db.write_pose_prior(prior)


def matching_options(options: SparseOptions, min_inliers: int = 0) -> tuple[pycolmap.FeatureMatchingOptions,
                                                                             pycolmap.TwoViewGeometryOptions]:
    mo = pycolmap.FeatureMatchingOptions()
    mo.num_threads = options.threads
    mo.use_gpu = pycolmap.has_cuda
    vo = pycolmap.TwoViewGeometryOptions()
    vo.ransac.random_seed = options.seed
    if min_inliers:
        vo.min_num_inliers = min_inliers
    return mo, vo


def match_named_pairs(database: Path, work: Path, pairs: list[tuple[str, str]], options: SparseOptions,
                      progress: Progress, min_inliers: int = 0, stage: str = "matching") -> None:
    """Match and verify image pairs given by file name, in calls of at most MATCH_MAX_PAIRS pairs; pairs the
    database already holds are skipped by COLMAP."""
    mo, vo = matching_options(options, min_inliers)
    total = len(pairs)
    step = max(1, min(-(-total // MATCH_CHUNKS), MATCH_MAX_PAIRS))
    for k in range(0, total, step):
        path = work / f"pairs_{k:07d}.txt"
        path.write_text("".join(f"{a} {b}\n" for a, b in pairs[k : k + step]))
        po = pycolmap.ImportedPairingOptions()
        po.match_list_path = path
        pycolmap.match_image_pairs(database, matching_options=mo, pairing_options=po, verification_options=vo)
        path.unlink()
        progress(stage, min(k + step, total), total, f"matched {min(k + step, total)} of {total} pairs")


def match_images(database: Path, work: Path, images: list[InputImage], strategy: Strategy,
                 options: SparseOptions, progress: Progress, positions: np.ndarray) -> tuple[int, np.ndarray]:
    mo, vo = matching_options(options)
    if strategy is Strategy.VOCAB_TREE:
        po = pycolmap.VocabTreePairingOptions()
        po.vocab_tree_path = options.vocab_tree_path
        po.num_threads = options.threads
        progress("matching", 0, 0, "vocabulary-tree retrieval and matching")
        pycolmap.match_vocabtree(database, matching_options=mo, pairing_options=po, verification_options=vo)
        return -1, np.zeros(len(images), dtype=int)
    pairs, labels = plan_pairs(strategy, positions, options.pairing)
    names = [im.file_name for im in images]
    total = len(pairs)
    progress("matching", 0, total, f"{total} pairs ({strategy.value}), {len(set(labels.tolist()))} GPS clusters")
    match_named_pairs(database, work, [(names[i], names[j]) for i, j in pairs], options, progress)
    return total, labels
