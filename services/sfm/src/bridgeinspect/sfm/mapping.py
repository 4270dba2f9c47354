"""COLMAP's mapper on the database: its options (one thread, intrinsics by provenance, GPS priors) and one run over
all the database's images or a sub-model's, models largest first with failed seeds dropped.

Split from sparse.py so that a replica mapping one sub-model for a coordinator (MapSubmodel) runs exactly the
code the coordinator runs in-process; the names are still importable from sparse.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import pycolmap

from .merge import drop_failed_seeds

if TYPE_CHECKING:
    from .sparse import CameraPrior, SparseOptions

Progress = Callable[[str, int, int, str], None]  # stage, done, total, message; may raise to cancel

# Mapping runs on one thread whatever SparseOptions.threads says (extraction and matching use them all). With
# more, COLMAP's mapper is not reproducible: its initial-pair search tries candidate first images in parallel and
# stops every worker once one finds a pair, so the seed depends on which thread got there first (the splice-plate
# database mapped ten times on 2 threads: one model 8 times, an extra model twice; on one thread: ten identical
# results), and its bundle adjustment goes multi-threaded in Ceres from 50,000 residuals on, where the
# order of floating-point sums is not fixed either. What one thread costs is in the README (Reproducibility).
MAPPER_THREADS = 1


@dataclass(frozen=True)
class Refinement:
    """Which intrinsics bundle adjustment refines: focal length, distortion, and the cameras held entirely."""

    focal: bool
    extra: bool
    constant: frozenset[int]  # COLMAP camera ids


def refinement(priors: dict[str, CameraPrior], colmap_cam: dict[str, int], mode: str) -> Refinement:
    if mode == "none":
        return Refinement(False, False, frozenset(colmap_cam.values()))
    if mode == "all":
        return Refinement(True, True, frozenset())
    if mode != "auto":
        raise ValueError(f"unknown intrinsics refinement {mode!r}")
    free = [p for p in priors.values() if not p.fixed]
    return Refinement(focal=any(p.source == "default" for p in free), extra=True,
                      constant=frozenset(colmap_cam[c] for c, p in priors.items() if p.fixed))


def incremental_options(options: SparseOptions, refine: Refinement, use_prior: bool) -> pycolmap.IncrementalPipelineOptions:
    o = pycolmap.IncrementalPipelineOptions()
    o.num_threads = MAPPER_THREADS
    o.random_seed = options.seed
    o.min_model_size = options.min_model_size
    o.min_num_matches = options.mapper_min_matches
    o.multiple_models = True
    # COLMAP stops after 50 models by default and leaves the rest unregistered: a 2,067-image capture of 13 spans
    # (flight lines that see nothing of each other) lost 255 images that way. Every piece is mapped and returned.
    o.max_num_models = 1_000_000
    o.extract_colors = True
    o.use_prior_position = use_prior
    o.use_robust_loss_on_prior_position = use_prior
    o.mapper.init_min_num_inliers = options.init_min_inliers
    o.mapper.abs_pose_min_num_inliers = options.abs_pose_min_inliers
    o.mapper.abs_pose_min_inlier_ratio = options.abs_pose_min_inlier_ratio
    o.triangulation.ignore_two_view_tracks = not options.two_view_tracks
    o.ba_refine_focal_length = o.mapper.abs_pose_refine_focal_length = refine.focal
    o.ba_refine_extra_params = o.mapper.abs_pose_refine_extra_params = refine.extra
    o.constant_cameras = o.mapper.constant_cameras = set(refine.constant)
    return o


def _map(database: Path, image_dir: Path, out: Path, options: SparseOptions, refine: Refinement, use_prior: bool,
         n_images: int, progress: Progress, image_names: list[str] | None = None, *,
         extract_colors: bool = True) -> list[pycolmap.Reconstruction]:
    """Map the database's images (only `image_names` when given); models largest first."""
    out.mkdir(parents=True, exist_ok=True)
    if options.mapper == "global":
        go = pycolmap.GlobalPipelineOptions()
        if image_names:
            go.image_names = image_names
        go.num_threads = MAPPER_THREADS
        go.random_seed = options.seed
        go.min_model_size = options.min_model_size
        go.min_num_matches = options.mapper_min_matches
        ba = go.mapper.bundle_adjustment
        # The global pipeline holds no camera on its own: a calibrated (held) camera holds every distortion.
        ba.refine_focal_length, ba.refine_extra_params = refine.focal, refine.extra and not refine.constant
        progress("mapping", 0, n_images, "global mapping")
        recs = pycolmap.global_mapping(database, image_dir, out, go)
    else:
        o = incremental_options(options, refine, use_prior)
        o.extract_colors = extract_colors
        if image_names:
            o.image_names = image_names
        registered = [0]

        def next_image() -> None:
            registered[0] += 1
            progress("mapping", min(registered[0], n_images), n_images, f"registered {registered[0]} images")

        progress("mapping", 0, n_images, "incremental mapping")
        recs = pycolmap.incremental_mapping(database, image_dir, out, o, next_image_callback=next_image)
    return drop_failed_seeds(list(recs.values()), options.min_model_size)


@dataclass(frozen=True)
class MapperSettings:
    """Everything one mapping run needs besides the database and the images' names."""

    options: SparseOptions  # its mapper fields: mapper, seed, min_model_size, mapper_min_matches, init/abs-pose
    refine: Refinement
    use_prior: bool
    # Colours are read from the image files; a replica mapping for a coordinator has none (the coordinator
    # colours what comes back).
    extract_colors: bool = True


def map_images(database: Path, image_dir: Path, out: Path, settings: MapperSettings, image_names: list[str],
               progress: Progress) -> list[pycolmap.Reconstruction]:
    """Map the database's `image_names` (every image when empty); models largest first."""
    return _map(database, image_dir, out, settings.options, settings.refine, settings.use_prior,
                len(image_names), progress, image_names=image_names or None, extract_colors=settings.extract_colors)
