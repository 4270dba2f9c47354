"""sfm operations: the Reconstruct handler, structure from motion and CPU dense reconstruction (seeds 002, 000).

The handler streams the images from the object store into its work folder one at a time, runs the sparse pipeline (features in the COLMAP database on
disk), georegisters, optionally densifies and meshes, writes the artifacts and fills the response.
Algorithms live in plain modules (images, matching, sparse, georegistration, dense, quality) and know no
gRPC. Cancellation takes effect between steps (and between chunks within extraction, matching and dense);
a cancelled or failed operation's artifacts are deleted by the runtime.
"""

from __future__ import annotations

import dataclasses
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import grpc
import numpy as np
from google.protobuf import json_format
from google.protobuf.internal.containers import RepeatedCompositeFieldContainer

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.core.storage import ArtifactNotFound, IntegrityError
from bridgeinspect.sfm.v1 import sfm_pb2 as pb

from . import control_points, export, quality, requests, responses
from .images import ImageError
from .pipeline import Fetch, ImageSource, Intake, intake
from .sparse import SparseError, SparseModel, SparseOptions, SparseResult, SubmodelMapping, run_sparse
from .submodels import map_in_process
from .timing import Timings

SubmodelDispatch = Callable[[OperationContext], SubmodelMapping]  # per operation: where its sub-models are mapped


def reconstruct(ctx: OperationContext, req: pb.ReconstructRequest, *,
                submodels: SubmodelDispatch | None = None) -> pb.ReconstructResponse:
    """The Reconstruct operation; its scratch folder is removed whatever the outcome. `submodels` maps the
    sub-models of a split on peer replicas (None: in-process)."""
    try:
        return _reconstruct(ctx, req, submodels(ctx) if submodels is not None else map_in_process)
    finally:
        shutil.rmtree(ctx.work_dir(), ignore_errors=True)


def _fetcher(ctx: OperationContext, view: common_pb2.ImageView) -> Fetch:
    def fetch(path: Path) -> None:
        try:
            ctx.store.download(view.image, path)
        except ArtifactNotFound:
            raise ImageError(view.image_id, "NOT_FOUND", f"artifact {view.image.key!r} not found in the store") from None
        except IntegrityError as exc:
            raise ImageError(view.image_id, "INTEGRITY", f"artifact {view.image.key!r} does not match its sha256: {exc}") from None

    return fetch


def _reconstruct(ctx: OperationContext, req: pb.ReconstructRequest,
                 submodel_mapping: SubmodelMapping) -> pb.ReconstructResponse:
    t0 = time.perf_counter()
    meta: pb.ReconstructMetadata = ctx.metadata
    work = ctx.work_dir()
    n = len(req.images)
    meta.images_total = n
    timings = Timings()
    frame = None
    if req.HasField("georeference"):
        o = req.georeference.origin
        frame = LocalFrame(o.latitude_deg, o.longitude_deg, o.altitude_m)
    sources = []
    for view in req.images:
        pos = None
        if view.HasField("recorded_position"):
            p = view.recorded_position
            pos = (p.latitude_deg, p.longitude_deg, p.altitude_m)
        taken = view.capture_time.ToDatetime() if view.HasField("capture_time") else None
        suffix = requests.SUFFIX.get(view.image.media_type, Path(view.image.key).suffix[:6])
        sources.append(ImageSource(view.image_id, _fetcher(ctx, view), suffix, view.camera_id, pos, taken))
    ctx.progress("feature_extraction", 1, f"fetching {n} images", done=0, total=n)
    with timings.step("intake"):
        got = intake(sources, work / "images", hints=requests.camera_hints(req), camera_model=requests.CAMERA_MODEL[req.options.camera_model],
                     camera_per_image=req.options.camera_per_image, frame=frame,
                     progress=lambda k, name: ctx.progress("feature_extraction", 1 + 4 * k / n, f"fetched {name}",
                                                           done=k, total=n))
    skipped = [pb.SkippedImage(image_id=s.image_id, reason=s.reason, message=s.message) for s in got.skipped]
    if len(got.images) < 2:
        names = ", ".join(f"{s.image_id} ({s.reason})" for s in got.skipped) or "none"
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "TOO_FEW_IMAGES",
                           f"{len(got.images)} of {n} images are usable; at least 2 are needed; skipped: {names}",
                           service=requests.SERVICE)
    vocab = ""
    if req.options.HasField("vocab_tree"):
        vocab_path = work / "vocab_tree.bin"
        ctx.store.download(req.options.vocab_tree, vocab_path)
        vocab = str(vocab_path)
    options = requests.sparse_options(req, vocab)
    stage_span = {"feature_extraction": (5, 30), "matching": (30, 55), "mapping": (55, 75), "georegistration": (75, 77)}

    def progress(stage: str, done: int, total: int, message: str) -> None:
        lo, hi = stage_span.get(stage, (75, 77))
        if stage == "feature_extraction":
            meta.images_extracted = done
        elif stage == "matching" and total > 0:
            meta.pairs_total, meta.pairs_matched = total, done
        elif stage == "mapping":
            meta.images_registered = done
        ctx.progress(stage, lo + (hi - lo) * (done / total if total else 0), message, done=done, total=total)

    try:
        result = run_sparse(got.images, got.priors, work / "sfm", work / "images", options, timings=timings,
                            progress=progress, submodel_mapping=submodel_mapping)
    except SparseError as exc:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, exc.reason, exc.message, service=requests.SERVICE) from None
    models = result.models
    meta.model_count = len(models)
    if len(models) > 1 and req.options.multi_model_policy == pb.MULTI_MODEL_POLICY_FAIL:
        sizes = ", ".join(str(m.reconstruction.num_reg_images()) for m in models)
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "MODEL_SPLIT",
                           f"the images split into {len(models)} models of {sizes} images", service=requests.SERVICE)
    meta.images_registered = len(set().union(*(m.registered_names for m in models)))
    control = _control_points(req, got, models, options, result.warnings)
    ctx.progress("georegistration", 77, f"{meta.images_registered} of {n} images registered in {len(models)} models")

    by_file = {im.file_name: im for im in got.images}
    views = {v.image_id: v for v in req.images}
    response = pb.ReconstructResponse()
    response.skipped_images.extend(skipped)
    for name in result.no_features:
        response.skipped_images.add(image_id=got.image_ids[name], reason="NO_FEATURES",
                                    message="no SIFT features were found")
    registered = set().union(*(m.registered_names for m in models))
    for im in got.images:
        if im.file_name in result.left_out:
            response.skipped_images.add(image_id=im.image_id, reason="GPS_REJECTED",
                                        message="its pose disagreed with its GPS position and could not be re-placed "
                                                f"against the model: {result.left_out[im.file_name]}")
        elif im.file_name not in registered and im.file_name not in result.no_features:
            response.skipped_images.add(image_id=im.image_id, reason="NOT_REGISTERED",
                                        message="matched too few features to be registered in any model")
    colmap_to_camera: dict[int, str] = {}
    for m in models:
        for img in m.reconstruction.images.values():
            colmap_to_camera.setdefault(img.camera_id, by_file[img.name].camera_id)
    dense_mode = req.options.dense or pb.DENSE_MODE_AUTO
    do_dense = dense_mode != pb.DENSE_MODE_OFF
    backend = pb.DENSE_MODE_OFF
    if do_dense:
        backend = pb.DENSE_MODE_CUDA_PATCH_MATCH if (dense_mode == pb.DENSE_MODE_CUDA_PATCH_MATCH or
                                                     (dense_mode == pb.DENSE_MODE_AUTO and requests.cuda_available())) else pb.DENSE_MODE_CPU_SGM
    warnings = list(result.warnings)
    centres_plot, gps_plot = [], []
    for k, m in enumerate(models):
        ctx.check_cancelled()
        rec = m.reconstruction
        base = f"models/{k:02d}"
        summary = pb.ModelSummary(model_index=k, registered_image_count=rec.num_reg_images(),
                                  sparse_point_count=rec.num_points3D(), merged_from=m.merged_from,
                                  pieces=[responses.piece_join(j) for j in m.joins])
        if m.georegistration is not None and got.frame is not None:
            summary.georegistration.CopyFrom(responses.georegistration(got.frame, m.georegistration, control[k]))
        tar = export.sparse_model_tar(rec, work / "out" / f"model_{k}", work / "out" / f"sparse_{k}.tar")
        summary.sparse_model.CopyFrom(ctx.put_file(tar, f"{base}/sparse_model.tar", role="sparse_model",
                                                   media_type="application/x-tar"))
        doc = export.cameras_document(rec, image_ids=got.image_ids, camera_ids=colmap_to_camera, frame=got.frame,
                                      georegistration=m.georegistration)
        summary.cameras_json.CopyFrom(ctx.put_json(doc, f"{base}/cameras.json", role="cameras"))
        xyz, rgb = export.sparse_points(rec)
        ply = export.write_ply(work / "out" / f"sparse_{k}.ply", xyz, rgb)
        summary.sparse_ply.CopyFrom(ctx.put_file(ply, f"{base}/sparse.ply", role="sparse_cloud",
                                                 media_type="application/vnd.ply"))
        if do_dense:
            _dense(ctx, req, m, work, base, k, summary, timings, warnings, backend, response.quality.dense_views,
                   got.image_ids)
        response.models.append(summary)
        for entry in doc["images"]:
            response.registered_images.append(
                responses.registered_view(entry, views[entry["image_id"]], by_file[entry["file"]].info))
        centres_plot.append(np.array([e["centre_enu"] for e in doc["images"]]).reshape(-1, 3))
        gps_plot.append(np.array([by_file[e["file"]].position_enu if by_file[e["file"]].position_enu is not None
                                  else [np.nan] * 3 for e in doc["images"]]).reshape(-1, 3))
        if k == 0:
            for cam in doc["cameras"]:
                response.cameras.append(responses.camera_message(cam))
    why_not = quality.not_georeferenced(sum(im.position_enu is not None for im in got.images),
                                        req.options.disable_georegistration)
    if control[0] is not None:
        responses.control_report(response.quality, control[0])
    _quality_report(ctx, response, result, registered, n, backend, warnings, timings, time.perf_counter() - t0, why_not)
    q = response.quality
    title = (f"{q.registered_image_count}/{n} registered, {len(models)} model(s), reprojection "
             f"{q.mean_reprojection_error_px:.2f} px, ")
    if control[0] is not None:
        title += f"GCP RMSE {control[0].rmse(False):.3f} m" + (f", check points {q.check_point_rmse_m:.3f} m"
                                                              if q.check_point_rmse_m else "")
    else:
        title += f"GPS RMSE {q.gps_rmse_m:.2f} m" if q.georeferenced else why_not
    png = quality.report_png(centres_plot, gps_plot, title, georeferenced=q.georeferenced)
    response.quality_report_png.CopyFrom(ctx.put_bytes(png, "quality_report.png", role="sfm_quality_report_png",
                                                       media_type="image/png"))
    return response


def _control_points(req: pb.ReconstructRequest, got: Intake, models: list, options: SparseOptions, warnings: list[str]
                    ) -> list[control_points.ControlFit | None]:
    """Georeference every model from the request's ground control points (and its GPS); per model the fit or None."""
    fits: list[control_points.ControlFit | None] = [None] * len(models)
    if not req.ground_control_points:
        return fits
    if req.options.disable_georegistration:
        warnings.append("ground control points ignored: georegistration is disabled")
        return fits
    if got.frame is None:
        got.frame = requests.control_frame(req)
    file_names = {image_id: name for name, image_id in got.image_ids.items()}
    points = requests.control_points(req, got.frame, file_names)
    gps_by_name = {im.file_name: im.position_enu for im in got.images if im.position_enu is not None}
    sigma = float(np.hypot(options.gps_sigma_h_m, options.gps_sigma_v_m) / np.sqrt(2))
    for k, m in enumerate(models):
        fits[k], notes = control_points.georeference(m, points, gps_by_name, sigma)
        warnings.extend(f"model {k}: {w}" for w in notes)
    return fits


def _quality_report(ctx: OperationContext, response: pb.ReconstructResponse, result: SparseResult, registered: set[str],
                    n: int, backend: pb.DenseMode, warnings: list[str], timings: Timings, duration_s: float,
                    why_not_georeferenced: str) -> None:
    """The response's quality figures and their JSON report (role sfm_quality_report)."""
    stats = quality.combined_stats([m.reconstruction for m in result.models])
    q = response.quality
    q.total_image_count = n
    q.registered_image_count = len(registered)  # distinct images: overlapping models share some
    q.model_count = len(result.models)
    q.mean_reprojection_error_px = stats["mean_reprojection_error_px"]
    q.mean_track_length = stats["mean_track_length"]
    q.mean_points_per_image = stats["mean_points_per_image"]
    q.gps_rmse_m = result.models[0].georegistration.rmse_m if result.models[0].georegistration else 0.0
    q.dense_backend = backend
    q.georeferenced = result.models[0].georegistration is not None
    if not q.georeferenced:
        warnings.append(f"{why_not_georeferenced}: poses, clouds and mesh are in the reconstruction's "
                        "arbitrary frame and scale (model units, not metres); GPS positions (EXIF or "
                        "ImageView.recorded_position) on at least 3 registered images, or 3 ground control points "
                        "seen in 2 images each, would georeference it")
    for c in result.calibrations:
        q.camera_calibrations.add(
            camera_id=c.camera_id, prior_source=c.source, treatment=c.treatment, prior_focal_px=c.prior_focal_px,
            refined_focal_px=c.refined_focal_px, focal_change_percent=100 * c.focal_change, data_focal_px=c.data_focal_px,
            prior_sigma_px=c.prior_sigma_px, data_sigma_px=c.data_sigma_px if np.isfinite(c.data_sigma_px) else 0.0,
            prior_params=c.prior_params, refined_params=c.refined_params)
    if q.registered_image_count < n:
        warnings.append(f"{n - q.registered_image_count} of {n} images not registered")
    q.warnings.extend(warnings)
    for name, s in timings.as_dict().items():
        q.timings.add(step=name, duration=responses.duration(s["seconds"]), peak_memory_bytes=int(s["peak_memory_bytes"]))
    ctx.progress("report", 97, "writing the quality report")
    doc = json_format.MessageToDict(q, preserving_proto_field_name=True)
    doc["matching_strategy"] = result.strategy.value
    doc["pairs_matched"] = result.pair_count
    doc["gps_clusters"] = int(len(set(result.cluster_labels.tolist())))
    doc["gps_prior_used"] = result.gps_prior_used
    doc["models"] = [dict(quality.model_stats(m.reconstruction), merged_from=m.merged_from,
                          pieces=[dataclasses.asdict(j) for j in m.joins],
                          georegistration=None if m.georegistration is None else {
                              "rmse_m": m.georegistration.rmse_m, "horizontal_rmse_m": m.georegistration.horizontal_rmse_m,
                              "vertical_rmse_m": m.georegistration.vertical_rmse_m,
                              "inliers": m.georegistration.inlier_count}) for m in result.models]
    doc["skipped_images"] = [json_format.MessageToDict(s, preserving_proto_field_name=True) for s in response.skipped_images]
    doc["duration_s"] = duration_s
    response.quality_report_json.CopyFrom(ctx.put_json(doc, "quality_report.json", role="sfm_quality_report"))


def _dense(ctx: OperationContext, req: pb.ReconstructRequest, model: SparseModel, work: Path, base: str, k: int,
           summary: pb.ModelSummary, timings: Timings, warnings: list[str], backend: pb.DenseMode,
           dense_views: RepeatedCompositeFieldContainer[pb.DenseViewTiming], image_ids: dict[str, str]) -> None:
    from . import dense, surface
    from .dense_views import ViewTiming

    meta: pb.ReconstructMetadata = ctx.metadata
    o, cloud_opts = req.options, requests.cloud_options(req.options)
    georeferenced = model.georegistration is not None
    opts = requests.dense_options(req, cuda=backend == pb.DENSE_MODE_CUDA_PATCH_MATCH, georeferenced=georeferenced,
                                  full_side=max(max(c.width, c.height) for c in model.reconstruction.cameras.values()))
    if o.dense_target_gsd_m and not georeferenced:
        warnings.append(f"model {k}: dense_target_gsd_m ignored: the model is not georegistered, so its units are "
                        "not metres; stereo ran at dense_image_size_px")

    def progress(done: int, total: int, message: str) -> None:
        meta.dense_views_done, meta.dense_views_total = done, total
        ctx.progress("dense", 78 + 14 * done / max(total, 1), message, done=done, total=total)

    with timings.step("dense"):
        views: list[ViewTiming] = []
        cloud = dense.densify(model.reconstruction, work / "images", work / f"dense_{k}", opts, progress=progress,
                              stats=views)
    for v in views:
        dense_views.add(model_index=k, image_id=image_ids.get(v.image, v.image), duration=responses.duration(v.seconds),
                        source_view_count=v.sources, point_count=v.points, image_size_px=v.size_px)
    if cloud is None or len(cloud.points) == 0:
        warnings.append(f"model {k}: dense reconstruction produced no points")
        return
    ctx.progress("filtering", 92, f"{len(cloud.points)} fused points; removing outliers")
    with timings.step("filtering"):
        cloud = surface.clean(cloud, neighbors=cloud_opts.neighbors, std_ratio=cloud_opts.std_ratio,
                              radius_m=cloud_opts.radius_m, min_neighbors=cloud_opts.min_neighbors,
                              voxel_m=cloud_opts.voxel_m)
    ply = export.write_ply(work / "out" / f"dense_{k}.ply", cloud.points, cloud.colors, cloud.normals)
    summary.dense_ply.CopyFrom(ctx.put_file(ply, f"{base}/dense.ply", role="dense_cloud", media_type="application/vnd.ply"))
    summary.dense_point_count = len(cloud.points)
    if cloud_opts.mesh:
        ctx.progress("mesh", 95, "meshing")
        with timings.step("mesh"):
            path, triangles = surface.mesh(cloud, work / "out" / f"mesh_{k}.ply",
                                           ball_pivoting=cloud_opts.ball_pivoting, depth=cloud_opts.poisson_depth,
                                           trim_quantile=cloud_opts.trim_quantile)
        summary.mesh_ply.CopyFrom(ctx.put_file(path, f"{base}/mesh.ply", role="mesh", media_type="application/vnd.ply"))
        summary.mesh_triangle_count = triangles

