"""Sparse reconstruction on pycolmap 4.x: SIFT extraction, matching by strategy, geometric verification,
incremental (or global) mapping with a radial camera shared per physical camera, GPS pose priors, and
georegistration of every model to local ENU.

Features and matches live in the COLMAP database on disk (``work/database.db``, written by ``features.py``),
never all in RAM. When the
images split into several models every model is returned, largest first, and the split is reported: pieces
that share registered images, or many verified matches, are merged (``merge.py``) and re-triangulated; the rest
(flight lines that see no common surface, say) are returned as they are, each georegistered on its own.

Intrinsics: a focal length known from a hint or EXIF is held through mapping, and a camera the caller
calibrated (a hint with distortion) is held entirely (SparseOptions.refine_intrinsics); a straight flight line
over a flat soffit cannot separate focal length from depth, and a refined focal length drifts and splits it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pycolmap

from . import features, join, reregister
from .features import match_named_pairs as match_named_pairs
from .georegistration import GeoFit, Similarity, level_roll, residual_stats, robust_similarity
from .images import ImageInfo
from .intrinsics import Calibration, refine_intrinsics
from .mapping import MAPPER_THREADS as MAPPER_THREADS  # the mapping names are still importable from sparse
from .mapping import MapperSettings, incremental_options, map_images, refinement
from .mapping import Progress as Progress
from .mapping import Refinement as Refinement
from .mapping import _map as _map
from .matching import PairingOptions, Strategy, resolve
from .merge import PieceJoin
from .splitmerge import Submodel, split
from .submodels import DispatchResult, SubmodelJob, SubmodelPlan, map_in_process
from .timing import Timings

log = logging.getLogger(__name__)

# How the sub-models of a split are mapped: in-process one after another (submodels.map_in_process), or handed to
# peer replicas by the service layer (submodels.map_with_peers over its gRPC peer).
SubmodelMapping = Callable[[SubmodelPlan], DispatchResult]
GPS_PRIOR_MIN_EXTENT = 5.0  # GPS priors only where the GPS extent exceeds 5 x its horizontal sigma


class SparseError(Exception):
    """The sparse pipeline cannot produce a model (too few images, nothing registered)."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason
        self.message = message


@dataclass(frozen=True)
class CameraPrior:
    """Intrinsics prior of one physical camera in COLMAP's parameter order for `model`."""

    camera_id: str
    model: str  # COLMAP model name, e.g. "RADIAL"
    width: int
    height: int
    params: tuple[float, ...]
    source: str  # "hint", "exif_sensor", "camera_db", "exif_35mm", "default"
    fixed: bool = False  # True when the caller gave calibrated intrinsics (focal length and distortion): held in mapping


@dataclass(frozen=True)
class InputImage:
    """One image ready for COLMAP: its upright file (name within the images folder) and its camera."""

    image_id: str
    file_name: str
    info: ImageInfo
    camera_id: str
    position_enu: np.ndarray | None = None  # GPS in local ENU metres


@dataclass(frozen=True)
class SparseOptions:
    strategy: Strategy = Strategy.AUTO
    pairing: PairingOptions = PairingOptions()
    max_image_size_px: int = 3200
    max_features: int = 8192
    mapper: str = "incremental"  # or "global"
    use_gps_prior: bool = True
    gps_sigma_h_m: float = 3.0
    gps_sigma_v_m: float = 5.0
    georegister: bool = True
    georegistration_max_error_m: float = 3.0
    threads: int = -1
    vocab_tree_path: str = ""
    min_model_size: int = 3
    seed: int = 0
    # Concrete and painted steel are low in contrast: a lower SIFT peak threshold than COLMAP's (0.0067) keeps
    # weakly textured views connected. SIFT starts at the image's own resolution (first octave 0), not COLMAP's
    # doubled one (-1): on the twin's 640 x 480 girder captures the doubled octave adds ~1,400 features per image
    # that almost never match, and costs 4-5 x the extraction and matching time for the same inliers.
    sift_peak_threshold: float = 0.002
    sift_first_octave: int = 0
    sift_domain_size_pooling: bool = False  # DSP-SIFT: ~30 % more inliers on low texture, ~3 x extraction time
    init_min_inliers: int = 50
    abs_pose_min_inliers: int = 10
    abs_pose_min_inlier_ratio: float = 0.1
    # Image pairs with fewer verified inliers are left out of mapping (they stay in the database and may still
    # merge models, where a similarity over many 3D points must agree). Repeated girders, bays and cross frames
    # give false pairs with up to ~22 inliers that glue one flight line onto the next; true pairs that weak
    # add little that the neighbouring pairs do not.
    mapper_min_matches: int = 25
    # Triangulate points seen in two images too: along a flight line with 75 % forward overlap most tracks are
    # two or three views long, and the two-view ones hold the line straight (girder-span: 0.06 m against 0.13 m
    # camera RMSE, the worst camera 0.13 m against 0.29 m).
    two_view_tracks: bool = True
    # "auto": the focal length is held where the prior is known (a caller's hint or EXIF focal length and sensor),
    # a hinted camera with distortion is held entirely, the rest is refined. A drone's straight flight line over a
    # flat soffit cannot tell focal length from depth: refined, it drifts by 2 x and more and breaks the model.
    # "all" refines every camera; "none" holds them all.
    refine_intrinsics: str = "auto"
    merge: bool = True  # merge models sharing images; False returns every model as it is (each image in one only)
    # Split-merge (splitmerge.py): more images than this are mapped as GPS-compact sub-models of at most this
    # many images, each with `submodel_overlap_images` of every neighbour's nearest images, then merged through
    # those. The mapper's database cache then holds one sub-model's features and matches, not the capture's.
    max_images_per_submodel: int = 1500
    submodel_overlap_images: int = 30
    # Pieces left apart by merging: matched across (spatial neighbours, looser thresholds, GPS-checked) and, where
    # they still share nothing, tied by GPS into one model under pose priors (join.py). False: every piece returned.
    join_pieces: bool = True


@dataclass
class SparseModel:
    reconstruction: pycolmap.Reconstruction
    merged_from: list[int] = field(default_factory=list)
    georegistration: GeoFit | None = None
    joins: list[PieceJoin] = field(default_factory=list)  # how each of the mapper's pieces came into this model
    # Images a piece's GPS fit rejected in the GPS tie, taken out before the joint adjustment (reregister.py)
    gps_rejected: list[str] = field(default_factory=list)

    @property
    def registered_names(self) -> set[str]:
        return {im.name for im in self.reconstruction.images.values() if im.has_pose}


@dataclass
class SparseResult:
    models: list[SparseModel]
    strategy: Strategy
    pair_count: int
    cluster_labels: np.ndarray
    gps_prior_used: bool
    no_features: list[str]  # file names without features
    warnings: list[str] = field(default_factory=list)
    calibrations: list[Calibration] = field(default_factory=list)  # the largest model's cameras against their priors
    # Images a GPS fit rejected that could not be re-placed against their model: file name -> why (reregister.py)
    left_out: dict[str, str] = field(default_factory=dict)


def default_camera_prior(camera_id: str, info: ImageInfo, model: str = "RADIAL") -> CameraPrior:
    """The prior of a camera from EXIF focal length and sensor size, else 1.2 x the longer side."""
    f, source = info.focal_length_px()
    return CameraPrior(camera_id, model, info.width, info.height, params_for(model, f, f, info.width / 2, info.height / 2),
                       source)


def params_for(model: str, fx: float, fy: float, cx: float, cy: float,
               distortion: Sequence[float] = ()) -> tuple[float, ...]:
    """COLMAP parameters of `model` from pinhole terms and distortion (k1, k2, p1, p2, k3)."""
    d = list(distortion) + [0.0] * (5 - len(distortion))
    k1, k2, p1, p2, k3 = d[:5]
    f = (fx + fy) / 2
    table = {
        "SIMPLE_PINHOLE": (f, cx, cy), "PINHOLE": (fx, fy, cx, cy), "SIMPLE_RADIAL": (f, cx, cy, k1),
        "RADIAL": (f, cx, cy, k1, k2), "OPENCV": (fx, fy, cx, cy, k1, k2, p1, p2),
        "FULL_OPENCV": (fx, fy, cx, cy, k1, k2, p1, p2, k3, 0.0, 0.0, 0.0),
    }
    if model not in table:
        raise ValueError(f"unsupported camera model {model!r}")
    return tuple(float(x) for x in table[model])


def camera_centres(rec: pycolmap.Reconstruction) -> dict[str, np.ndarray]:
    """Camera centre per registered image name, in the reconstruction's frame."""
    return {im.name: np.asarray(im.projection_center(), float) for im in rec.images.values() if im.has_pose}


def to_sim3d(t: Similarity) -> pycolmap.Sim3d:
    return pycolmap.Sim3d(t.scale, pycolmap.Rotation3d(t.rotation), t.translation.reshape(3, 1))


def georegister(model: SparseModel, gps_by_name: dict[str, np.ndarray], options: SparseOptions) -> str | None:
    """Fit and apply the robust similarity to ENU; returns a warning when it cannot be done.

    A model whose cameras lie on one flight line leaves the rotation about that line to GPS noise; it is levelled
    by the cameras' image axes instead (georegistration.level_roll)."""
    rec = model.reconstruction
    images = [im for im in rec.images.values() if im.has_pose and im.name in gps_by_name]
    if len(images) < 3:
        return f"{len(images)} registered images with GPS: too few to georegister (3 needed)"
    src = np.array([im.projection_center() for im in images], float)
    dst = np.array([gps_by_name[im.name] for im in images], float)
    fit = robust_similarity(src, dst, max_error_m=options.georegistration_max_error_m, seed=options.seed, adaptive=True)
    if fit is None:
        return "georegistration failed: fewer than 3 GPS positions agree within the inlier threshold"
    rot = np.array([im.cam_from_world().rotation.matrix() for im in images])
    sigma = float(np.hypot(options.gps_sigma_h_m, options.gps_sigma_v_m) / np.sqrt(2))
    leveled = level_roll(fit.transform, src, rot[:, 0, :], rot[:, 1, :], sigma)
    if leveled is not fit.transform:
        res = dst - leveled.apply(src)
        rmse, h, v = residual_stats(res[fit.inliers])
        fit = GeoFit(leveled, fit.inliers, rmse, h, v, res)
    fit = replace(fit, names=tuple(im.name for im in images))
    rec.transform(to_sim3d(fit.transform))
    model.georegistration = fit
    return None


def _map_submodels(parts: list[Submodel], images: list[InputImage], database: Path, image_dir: Path, work: Path,
                   settings: MapperSettings, progress: Progress, strategy: SubmodelMapping
                   ) -> tuple[list[pycolmap.Reconstruction], DispatchResult]:
    """Map every sub-model on its own (each is the unit one replica runs; `strategy` says where) and return all
    their pieces for merging, largest first."""
    jobs = [SubmodelJob(p.index, tuple(images[i].file_name for i in p.images)) for p in parts]
    offsets = dict(zip((j.index for j in jobs), np.cumsum([0] + [len(j.image_names) for j in jobs])[:-1], strict=True))
    total = sum(len(j.image_names) for j in jobs)

    def map_local(job: SubmodelJob, sub_progress: Progress) -> list[pycolmap.Reconstruction]:
        def scaled(stage: str, k: int, n: int, message: str) -> None:
            sub_progress(stage, k, n, f"sub-model {job.index + 1} of {len(jobs)}: {message}")

        got = map_images(database, image_dir, work / "sparse" / f"sub{job.index:03d}", settings,
                         list(job.image_names), scaled)
        log.info("sub-model %d: %d images, %s registered", job.index, len(job.image_names),
                 "+".join(str(r.num_reg_images()) for r in got) or "none")
        return got

    def in_order(job: SubmodelJob, sub_progress: Progress) -> list[pycolmap.Reconstruction]:
        # In-process the sub-models run one after another: progress counts on from the ones before.
        def shifted(stage: str, k: int, n: int, message: str) -> None:
            progress(stage, int(offsets[job.index]) + k, total, message)

        return map_local(job, shifted)

    if strategy is map_in_process:
        plan = SubmodelPlan(jobs, database, settings, in_order, lambda rec: None, progress)
    else:
        plan = SubmodelPlan(jobs, database, replace(settings, extract_colors=False), map_local,
                            lambda rec: rec.extract_colors_for_all_images(str(image_dir)), progress)
    result = strategy(plan)
    recs = [r for got in result.reconstructions for r in got]
    return sorted(recs, key=lambda r: -r.num_reg_images()), result


def run_sparse(images: list[InputImage], priors: dict[str, CameraPrior], work: Path, image_dir: Path,
               options: SparseOptions, *, timings: Timings | None = None, progress: Progress | None = None,
               submodel_mapping: SubmodelMapping = map_in_process) -> SparseResult:
    """The sparse pipeline over `images` (capture order) whose upright files are in image_dir; the sub-models of
    a split are mapped by `submodel_mapping` (in-process by default; the global mapper always in-process)."""
    timings = timings or Timings()
    progress = progress or (lambda *a: None)
    if len(images) < 2:
        raise SparseError("TOO_FEW_IMAGES", f"{len(images)} usable images; at least 2 are needed")
    work.mkdir(parents=True, exist_ok=True)
    database = work / "database.db"
    database.unlink(missing_ok=True)
    warnings: list[str] = []
    positions = np.array([im.position_enu if im.position_enu is not None else [np.nan] * 3 for im in images], float)
    gps_share = float(np.isfinite(positions).all(axis=1).mean())
    strategy = resolve(options.strategy, len(images), gps_share)
    if strategy is Strategy.VOCAB_TREE and not options.vocab_tree_path:
        fallback = resolve(Strategy.AUTO, max(len(images), 60), gps_share)
        warnings.append(f"no vocabulary tree file given and none bundled; matched {fallback.value} instead")
        strategy = fallback
    if strategy in (Strategy.SPATIAL, Strategy.GPS_CLUSTERED) and gps_share < 0.5:
        warnings.append(f"only {gps_share:.0%} of images carry GPS; {strategy.value} matching falls back to sequential")
        strategy = Strategy.SEQUENTIAL

    with timings.step("feature_extraction"):
        db = pycolmap.Database.open(database)
        colmap_cam = features.write_cameras(db, priors)
        features.write_images(db, images, colmap_cam)
        db.close()
        features.extract(database, image_dir, images, colmap_cam, options, progress)
        db = pycolmap.Database.open(database)
        no_features = [im.file_name for im in images
                       if (row := db.read_image_with_name(im.file_name)) is None or db.num_keypoints_for_image(row.image_id) == 0]
        features.write_priors(db, images, options)
        db.close()
    ok = np.isfinite(positions).all(axis=1)
    extent = float(np.ptp(positions[ok][:, :2], axis=0).max()) if ok.sum() >= 2 else 0.0
    use_prior = options.use_gps_prior and ok.sum() >= 3 and extent > GPS_PRIOR_MIN_EXTENT * options.gps_sigma_h_m
    if options.use_gps_prior and not use_prior and ok.sum() >= 3:
        warnings.append(f"GPS priors not used in mapping: the GPS extent ({extent:.1f} m) is under "
                        f"{GPS_PRIOR_MIN_EXTENT:g} x the horizontal sigma ({options.gps_sigma_h_m:g} m)")
    with timings.step("matching"):
        pair_count, labels = features.match_images(database, work, images, strategy, options, progress, positions)
    with timings.step("mapping"):
        refine = refinement(priors, colmap_cam, options.refine_intrinsics)
        parts = split(positions, options.max_images_per_submodel, options.submodel_overlap_images)
        if len(parts) == 1:
            recs = _map(database, image_dir, work / "sparse", options, refine, use_prior, len(images), progress)
        else:
            where_to = map_in_process if options.mapper == "global" else submodel_mapping
            recs, dispatch = _map_submodels(parts, images, database, image_dir, work,
                                            MapperSettings(options, refine, use_prior), progress, where_to)
            sizes = ", ".join(f"{len(p.core)}+{len(p.overlap)}" for p in parts)
            warnings.append(f"split-merge: {len(images)} images mapped as {len(parts)} sub-models "
                            f"(own+shared images: {sizes}), merged through the shared images")
            if where_to is not map_in_process:
                where = ", ".join(f"{p.index}: {p.where}" + (f" after {len(p.errors)} failed attempt(s)" if p.errors
                                                             else "") for p in dispatch.placements)
                warnings.append(f"split-merge: sub-models mapped across replicas ({where})")
    recs = [r for r in recs if r.num_reg_images() > 0]
    if not recs:
        raise SparseError("NO_MODEL", f"no model could be initialised from {len(images)} images "
                          f"({pair_count} pairs matched); the images may not overlap")
    gps_by_name = {im.file_name: im.position_enu for im in images if im.position_enu is not None}
    with timings.step("merge"):
        models, merge_warnings = join.merge_step(
            recs, len(parts) > 1, database, image_dir, work, gps_by_name, options,
            incremental_options(options, refine, use_prior), progress,
            lambda pairs, n: match_named_pairs(database, work, pairs, options, progress, min_inliers=n, stage="merge"))
        warnings.extend(merge_warnings)
    calibrations: list[Calibration] = []
    with timings.step("intrinsics"):
        for k, m in enumerate(models):
            progress("bundle_adjustment", k, len(models), "intrinsics under their priors")
            got = refine_intrinsics(m.reconstruction, priors, colmap_cam, options.refine_intrinsics)
            calibrations = calibrations or got
    if len(models) > 1 and options.georegister and options.merge and options.join_pieces and gps_by_name:
        with timings.step("gps_tie"):
            progress("georegistration", 0, len(models), f"tying {len(models)} pieces by GPS")
            models, tie_warnings = join.tie_by_gps(models, gps_by_name, options, georegister)
            warnings.extend(tie_warnings)
    if len(models) > 1:
        sizes = ", ".join(str(m.reconstruction.num_reg_images()) for m in models)
        warnings.append(f"{len(models)} models ({sizes} images) share no image, too few verified matches and no "
                        "GPS tie; all are returned, each georegistered on its own where it can be")
    if options.georegister:
        with timings.step("georegistration"):
            progress("georegistration", 0, len(models), "robust similarity to local ENU")
            left_out: dict[str, str] = {}
            registered = set().union(*(m.registered_names for m in models))
            # the mapper's unregistered images with GPS get the same try against the largest model (the repaired
            # share's seam photos onto the soffit were 4 of its 5)
            late = [im.file_name for im in images if im.file_name in gps_by_name and im.file_name not in registered
                    and im.file_name not in no_features]
            for k, m in enumerate(models):
                w = georegister(m, gps_by_name, options)
                if w:
                    warnings.append(f"model {k}: {w}")
                    continue
                # join errors were in the model's units
                m.joins = [replace(j, expected_error=j.expected_error * m.georegistration.transform.scale)
                           for j in m.joins]
                found, dropped = settle_rejected(m, database, gps_by_name, options, late if k == 0 else [])
                warnings.extend(f"model {k}: {f}" for f in found)
                left_out.update(dropped)
    else:
        left_out = {}
    return SparseResult(models, strategy, pair_count, labels, bool(use_prior), no_features, warnings, calibrations,
                        left_out)


def settle_rejected(model: SparseModel, database: Path, gps_by_name: dict[str, np.ndarray], options: SparseOptions,
                    unregistered: Sequence[str] = ()) -> tuple[list[str], dict[str, str]]:
    """The images a georegistered model's GPS fit (or the GPS tie before it) rejected, each re-placed against
    the model or left unregistered (reregister.replace), and the same try for `unregistered` images (the
    mapper's leftovers, which stay unregistered quietly where it fails); the fit is made again with the placed
    ones. Returns findings and the rejected images left out (name -> why)."""
    fit = model.georegistration
    assert fit is not None
    rejected = set(model.gps_rejected) | set(reregister.rejected_names(fit))
    names = sorted(rejected) + sorted(set(unregistered) - rejected)
    model.gps_rejected = []
    if not names:
        return [], {}
    gate = reregister.gate_m(fit, join.gps_sigma_3d(options.gps_sigma_h_m, options.gps_sigma_v_m))
    got = reregister.replace(model.reconstruction, database, names, gps_by_name, gate, options.gps_sigma_h_m,
                             options.gps_sigma_v_m, seed=options.seed)
    why = {n: "rejected by the GPS fit" if n in rejected else "not registered by the mapper" for n in names}
    findings = [f"image {r.name} {why[r.name]}: placed against the model ({r.reason}, {r.inliers} inliers), now "
                f"{r.gps_error_m:.3f} m from its GPS" + (f", moved {r.moved_m:.2f} m" if np.isfinite(r.moved_m) else "")
                if r.placed else f"image {r.name} rejected by the GPS fit and left unregistered: {r.reason}"
                for r in got if r.placed or r.name in rejected]
    if georegister(model, gps_by_name, options) is None:  # residuals again, re-placed images in (the fit moves ~0)
        again = model.georegistration
        assert again is not None
        model.joins = [replace(j, expected_error=j.expected_error * again.transform.scale) for j in model.joins]
        first, second = fit.transform, again.transform  # reported as one similarity from the mapper's frame
        model.georegistration = replace(again, transform=Similarity(
            first.scale * second.scale, second.rotation @ first.rotation,
            second.scale * second.rotation @ first.translation + second.translation))
    else:
        model.georegistration = fit
    return findings, {r.name: r.reason for r in got if not r.placed and r.name in rejected}

