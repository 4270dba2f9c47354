"""sfm service, gRPC layer: Reconstruct, structure from motion and CPU dense reconstruction (seeds 002, 000).

The servicer checks the request and starts an operation; the handler streams the images from the object
store into its work folder one at a time, runs the sparse pipeline (features in the COLMAP database on
disk), georegisters, optionally densifies and meshes, writes the artifacts and fills the response.
Algorithms live in plain modules (images, matching, sparse, georegistration, dense, quality) and know no
gRPC. Cancellation takes effect between steps (and between chunks within extraction, matching and dense);
a cancelled or failed operation's artifacts are deleted by the runtime.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import grpc
import numpy as np
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import duration_pb2, json_format

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.operations import OperationContext, OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import start_operation
from bridgeinspect.core.storage import ArtifactNotFound, IntegrityError
from bridgeinspect.core.validation import check_request
from bridgeinspect.sfm.v1 import sfm_pb2 as pb
from bridgeinspect.sfm.v1 import sfm_pb2_grpc

from . import export, quality
from .georegistration import EnuFrame
from .images import ImageError
from .matching import PairingOptions, Strategy
from .pipeline import CameraHint, ImageSource, intake
from .sparse import SparseError, SparseOptions, run_sparse
from .timing import Timings

SERVICE = "sfm"
_STRATEGY = {
    pb.MATCHING_STRATEGY_UNSPECIFIED: Strategy.AUTO, pb.MATCHING_STRATEGY_AUTO: Strategy.AUTO,
    pb.MATCHING_STRATEGY_SEQUENTIAL: Strategy.SEQUENTIAL, pb.MATCHING_STRATEGY_SPATIAL: Strategy.SPATIAL,
    pb.MATCHING_STRATEGY_GPS_CLUSTERED: Strategy.GPS_CLUSTERED, pb.MATCHING_STRATEGY_EXHAUSTIVE: Strategy.EXHAUSTIVE,
    pb.MATCHING_STRATEGY_VOCAB_TREE: Strategy.VOCAB_TREE,
}
_CAMERA_MODEL = {
    common_pb2.CAMERA_MODEL_UNSPECIFIED: "RADIAL", common_pb2.CAMERA_MODEL_PINHOLE: "PINHOLE",
    common_pb2.CAMERA_MODEL_SIMPLE_RADIAL: "SIMPLE_RADIAL", common_pb2.CAMERA_MODEL_RADIAL: "RADIAL",
    common_pb2.CAMERA_MODEL_OPENCV: "OPENCV", common_pb2.CAMERA_MODEL_FULL_OPENCV: "FULL_OPENCV",
}
_CAMERA_MODEL_BACK = {v: k for k, v in _CAMERA_MODEL.items() if k != common_pb2.CAMERA_MODEL_UNSPECIFIED}
_SUFFIX = {"image/jpeg": ".jpg", "image/png": ".png", "image/tiff": ".tif"}


def _cuda() -> bool:
    import pycolmap

    return bool(pycolmap.has_cuda)


def _check(request: pb.ReconstructRequest) -> None:
    v = check_request(request, service=SERVICE)
    v.check(len(request.images) >= 2, "images", "at least 2 images are required")
    seen: set[str] = set()
    for i, im in enumerate(request.images):
        v.check(bool(im.image_id), f"images[{i}].image_id", "is required")
        v.check(bool(im.image.key), f"images[{i}].image.key", "is required")
        if im.image_id in seen:
            v.add(f"images[{i}].image_id", f"duplicates image_id {im.image_id!r}")
        seen.add(im.image_id)
    for i, cam in enumerate(request.cameras):
        v.check(bool(cam.camera_id), f"cameras[{i}].camera_id", "is required")
        intr = cam.intrinsics
        for name in ("fx_px", "fy_px", "cx_px", "cy_px", "width_px", "height_px"):
            v.check(getattr(intr, name) >= 0, f"cameras[{i}].intrinsics.{name}", "must not be negative")
    o = request.options
    v.check(o.camera_model in _CAMERA_MODEL, "options.camera_model", "must be a camera model COLMAP refines here")
    for name in ("sequential_window", "gps_cluster_count", "spatial_neighbors", "max_feature_image_size_px",
                 "max_features", "dense_image_size_px", "dense_neighbor_views", "fusion_min_views",
                 "outlier_neighbors", "outlier_min_neighbors", "poisson_depth", "max_images_per_submodel",
                 "submodel_overlap_images", "threads"):
        v.check(getattr(o, name) >= 0, f"options.{name}", "must not be negative")
    for name in ("spatial_max_distance_m", "gps_prior_horizontal_sigma_m", "gps_prior_vertical_sigma_m",
                 "georegistration_max_error_m", "dense_min_triangulation_angle_deg",
                 "fusion_max_reprojection_error_px", "outlier_std_ratio", "outlier_radius_m", "voxel_size_m"):
        v.check(getattr(o, name) >= 0, f"options.{name}", "must not be negative")
    v.check(0 <= o.poisson_trim_quantile <= 0.5, "options.poisson_trim_quantile", "must be in [0, 0.5]")
    v.check(o.poisson_depth <= 16, "options.poisson_depth", "must be at most 16")
    v.check(o.mapper in (pb.MAPPER_KIND_UNSPECIFIED, pb.MAPPER_KIND_INCREMENTAL, pb.MAPPER_KIND_GLOBAL),
            "options.mapper", "unknown mapper")
    v.check(o.matching in _STRATEGY, "options.matching", "unknown matching strategy")
    if o.matching == pb.MATCHING_STRATEGY_VOCAB_TREE and o.HasField("vocab_tree"):
        v.check(bool(o.vocab_tree.key), "options.vocab_tree.key", "is required when vocab_tree is set")
    v.raise_if_any()
    if o.dense == pb.DENSE_MODE_CPU_PLANE_SWEEP:
        raise ServiceError(grpc.StatusCode.UNIMPLEMENTED, "PLANE_SWEEP_UNIMPLEMENTED",
                           "options.dense: DENSE_MODE_CPU_PLANE_SWEEP is not built yet; DENSE_MODE_CPU_SGM (or "
                           "DENSE_MODE_AUTO) runs the CPU multi-view stereo", service=SERVICE)
    if o.dense == pb.DENSE_MODE_CUDA_PATCH_MATCH and not _cuda():
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "CUDA_UNAVAILABLE",
                           "options.dense: DENSE_MODE_CUDA_PATCH_MATCH needs CUDA, which this replica lacks",
                           service=SERVICE)


class SfmServicer(sfm_pb2_grpc.SfmServiceServicer):
    """Validates each request and hands it to the operation manager."""

    def __init__(self, runtime: Runtime) -> None:
        self.runtime = runtime

    def Reconstruct(self, request: pb.ReconstructRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        _check(request)
        return start_operation(self.runtime, request, service=SERVICE)


# -- conversions ----------------------------------------------------------------------------------------------
def _sparse_options(req: pb.ReconstructRequest, vocab_path: str) -> SparseOptions:
    o = req.options
    return SparseOptions(
        strategy=_STRATEGY[o.matching],
        pairing=PairingOptions(window=o.sequential_window or 10, cluster_count=o.gps_cluster_count or _mission_count(req),
                               spatial_neighbors=o.spatial_neighbors or 30,
                               spatial_max_distance_m=o.spatial_max_distance_m or 50.0),
        max_image_size_px=o.max_feature_image_size_px or 3200, max_features=o.max_features or 8192,
        mapper="global" if o.mapper == pb.MAPPER_KIND_GLOBAL else "incremental",
        use_gps_prior=not o.disable_gps_prior, gps_sigma_h_m=o.gps_prior_horizontal_sigma_m or 3.0,
        gps_sigma_v_m=o.gps_prior_vertical_sigma_m or 5.0, georegister=not o.disable_georegistration,
        georegistration_max_error_m=o.georegistration_max_error_m or 3.0, threads=o.threads or -1,
        vocab_tree_path=vocab_path, merge=o.multi_model_policy != pb.MULTI_MODEL_POLICY_RETURN_ALL,
        max_images_per_submodel=o.max_images_per_submodel or 1500,
        submodel_overlap_images=o.submodel_overlap_images or 30,
    )


def _mission_count(req: pb.ReconstructRequest) -> int:
    plan = req.flight_plan
    for name in ("missions",):
        if name in plan.DESCRIPTOR.fields_by_name:
            return len(getattr(plan, name))
    return 0


def _hints(req: pb.ReconstructRequest) -> dict[str, CameraHint]:
    out = {}
    for cam in req.cameras:
        i = cam.intrinsics
        fx, fy = i.fx_px, i.fy_px
        if not (fx or fy) and i.focal_length_mm and i.sensor_width_mm and i.width_px:
            fx = fy = i.focal_length_mm / i.sensor_width_mm * i.width_px
        out[cam.camera_id] = CameraHint(cam.camera_id, fx, fy, i.cx_px, i.cy_px, i.width_px, i.height_px,
                                        (i.k1, i.k2, i.p1, i.p2, i.k3))
    return out


def _duration(seconds: float) -> duration_pb2.Duration:
    d = duration_pb2.Duration()
    d.FromNanoseconds(int(seconds * 1e9))
    return d


def _geo(frame: EnuFrame, fit) -> pb.Georegistration:  # noqa: ANN001
    q = export.rotation_to_quaternion(fit.transform.rotation)
    t = fit.transform.translation
    return pb.Georegistration(
        georeference=common_pb2.GeoReference(origin=common_pb2.GeoPoint(
            latitude_deg=frame.latitude_deg, longitude_deg=frame.longitude_deg, altitude_m=frame.height_m)),
        scale=fit.transform.scale, rotation=common_pb2.Quaternion(**q),
        translation=common_pb2.Vector3(x=t[0], y=t[1], z=t[2]), inlier_count=fit.inlier_count,
        horizontal_rmse_m=fit.horizontal_rmse_m, vertical_rmse_m=fit.vertical_rmse_m, rmse_m=fit.rmse_m,
    )


# -- the operation --------------------------------------------------------------------------------------------
def reconstruct(ctx: OperationContext, req: pb.ReconstructRequest) -> pb.ReconstructResponse:
    """The Reconstruct operation; its scratch folder is removed whatever the outcome."""
    try:
        return _reconstruct(ctx, req)
    finally:
        shutil.rmtree(ctx.work_dir(), ignore_errors=True)


def _fetcher(ctx: OperationContext, view: common_pb2.ImageView):  # noqa: ANN202
    def fetch(path: Path) -> None:
        try:
            ctx.store.download(view.image, path)
        except ArtifactNotFound:
            raise ImageError(view.image_id, "NOT_FOUND", f"artifact {view.image.key!r} not found in the store") from None
        except IntegrityError as exc:
            raise ImageError(view.image_id, "INTEGRITY", f"artifact {view.image.key!r} does not match its sha256: {exc}") from None

    return fetch


def _reconstruct(ctx: OperationContext, req: pb.ReconstructRequest) -> pb.ReconstructResponse:
    t0 = time.perf_counter()
    meta: pb.ReconstructMetadata = ctx.metadata  # type: ignore[assignment]
    work = ctx.work_dir()
    n = len(req.images)
    meta.images_total = n
    timings = Timings()
    frame = None
    if req.HasField("georeference"):
        o = req.georeference.origin
        frame = EnuFrame(o.latitude_deg, o.longitude_deg, o.altitude_m)
    sources = []
    for view in req.images:
        pos = None
        if view.HasField("recorded_position"):
            p = view.recorded_position
            pos = (p.latitude_deg, p.longitude_deg, p.altitude_m)
        taken = view.capture_time.ToDatetime() if view.HasField("capture_time") else None
        suffix = _SUFFIX.get(view.image.media_type, Path(view.image.key).suffix[:6])
        sources.append(ImageSource(view.image_id, _fetcher(ctx, view), suffix, view.camera_id, pos, taken))
    ctx.progress("feature_extraction", 1, f"fetching {n} images", done=0, total=n)
    with timings.step("intake"):
        got = intake(sources, work / "images", hints=_hints(req), camera_model=_CAMERA_MODEL[req.options.camera_model],
                     camera_per_image=req.options.camera_per_image, frame=frame,
                     progress=lambda k, name: ctx.progress("feature_extraction", 1 + 4 * k / n, f"fetched {name}",
                                                           done=k, total=n))
    skipped = [pb.SkippedImage(image_id=s.image_id, reason=s.reason, message=s.message) for s in got.skipped]
    if len(got.images) < 2:
        names = ", ".join(f"{s.image_id} ({s.reason})" for s in got.skipped) or "none"
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "TOO_FEW_IMAGES",
                           f"{len(got.images)} of {n} images are usable; at least 2 are needed; skipped: {names}",
                           service=SERVICE)
    vocab = ""
    if req.options.HasField("vocab_tree"):
        vocab_path = work / "vocab_tree.bin"
        ctx.store.download(req.options.vocab_tree, vocab_path)
        vocab = str(vocab_path)
    options = _sparse_options(req, vocab)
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
                            progress=progress)
    except SparseError as exc:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, exc.reason, exc.message, service=SERVICE) from None
    models = result.models
    meta.model_count = len(models)
    if len(models) > 1 and req.options.multi_model_policy == pb.MULTI_MODEL_POLICY_FAIL:
        sizes = ", ".join(str(m.reconstruction.num_reg_images()) for m in models)
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "MODEL_SPLIT",
                           f"the images split into {len(models)} models of {sizes} images", service=SERVICE)
    meta.images_registered = len(set().union(*(m.registered_names for m in models)))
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
        if im.file_name not in registered and im.file_name not in result.no_features:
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
                                                     (dense_mode == pb.DENSE_MODE_AUTO and _cuda())) else pb.DENSE_MODE_CPU_SGM
    warnings = list(result.warnings)
    centres_plot, gps_plot = [], []
    for k, m in enumerate(models):
        ctx.check_cancelled()
        rec = m.reconstruction
        base = f"models/{k:02d}"
        summary = pb.ModelSummary(model_index=k, registered_image_count=rec.num_reg_images(),
                                  sparse_point_count=rec.num_points3D(), merged_from=m.merged_from)
        if m.georegistration is not None and got.frame is not None:
            summary.georegistration.CopyFrom(_geo(got.frame, m.georegistration))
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
            _dense(ctx, req, m, work, base, k, summary, timings, warnings, backend)
        response.models.append(summary)
        for entry in doc["images"]:
            view = views[entry["image_id"]]
            c = entry["centre_enu"]
            pose = common_pb2.CameraPose(rotation=common_pb2.Quaternion(**entry["rotation"]),
                                         translation=common_pb2.Vector3(**dict(zip("xyz", entry["translation"], strict=True))),
                                         centre_enu=common_pb2.Vector3(x=c[0], y=c[1], z=c[2]))
            if "centre_wgs84" in entry:
                pose.centre_wgs84.CopyFrom(common_pb2.GeoPoint(**entry["centre_wgs84"]))
            out = common_pb2.ImageView(image_id=view.image_id, image=view.image, camera_id=entry["camera_id"], pose=pose)
            if view.HasField("capture_time"):
                out.capture_time.CopyFrom(view.capture_time)
            info = by_file[entry["file"]].info
            if view.HasField("recorded_position"):
                out.recorded_position.CopyFrom(view.recorded_position)
            elif info.has_gps:
                out.recorded_position.CopyFrom(common_pb2.GeoPoint(latitude_deg=info.latitude_deg,
                                                                   longitude_deg=info.longitude_deg,
                                                                   altitude_m=info.altitude_m or 0.0))
            response.registered_images.append(out)
        centres_plot.append(np.array([e["centre_enu"] for e in doc["images"]]).reshape(-1, 3))
        gps_plot.append(np.array([by_file[e["file"]].position_enu if by_file[e["file"]].position_enu is not None
                                  else [np.nan] * 3 for e in doc["images"]]).reshape(-1, 3))
        if k == 0:
            for cam in doc["cameras"]:
                response.cameras.append(_camera_message(cam))
    stats = quality.combined_stats([m.reconstruction for m in models])
    q = response.quality
    q.total_image_count = n
    q.registered_image_count = len(registered)  # distinct images: overlapping models share some
    q.model_count = len(models)
    q.mean_reprojection_error_px = stats["mean_reprojection_error_px"]
    q.mean_track_length = stats["mean_track_length"]
    q.mean_points_per_image = stats["mean_points_per_image"]
    q.gps_rmse_m = models[0].georegistration.rmse_m if models[0].georegistration else 0.0
    q.dense_backend = backend
    if q.registered_image_count < n:
        warnings.append(f"{n - q.registered_image_count} of {n} images not registered")
    q.warnings.extend(warnings)
    for name, s in timings.as_dict().items():
        q.timings.add(step=name, duration=_duration(s["seconds"]), peak_memory_bytes=int(s["peak_memory_bytes"]))
    ctx.progress("report", 97, "writing the quality report")
    doc = json_format.MessageToDict(q, preserving_proto_field_name=True)
    doc["matching_strategy"] = result.strategy.value
    doc["pairs_matched"] = result.pair_count
    doc["gps_clusters"] = int(len(set(result.cluster_labels.tolist())))
    doc["gps_prior_used"] = result.gps_prior_used
    doc["models"] = [dict(quality.model_stats(m.reconstruction), merged_from=m.merged_from,
                          georegistration=None if m.georegistration is None else {
                              "rmse_m": m.georegistration.rmse_m, "horizontal_rmse_m": m.georegistration.horizontal_rmse_m,
                              "vertical_rmse_m": m.georegistration.vertical_rmse_m,
                              "inliers": m.georegistration.inlier_count}) for m in models]
    doc["skipped_images"] = [json_format.MessageToDict(s, preserving_proto_field_name=True) for s in response.skipped_images]
    doc["duration_s"] = time.perf_counter() - t0
    response.quality_report_json.CopyFrom(ctx.put_json(doc, "quality_report.json", role="sfm_quality_report"))
    png = quality.report_png(centres_plot, gps_plot, f"{q.registered_image_count}/{n} registered, "
                             f"{len(models)} model(s), reprojection {q.mean_reprojection_error_px:.2f} px, "
                             f"GPS RMSE {q.gps_rmse_m:.2f} m")
    response.quality_report_png.CopyFrom(ctx.put_bytes(png, "quality_report.png", role="sfm_quality_report_png",
                                                       media_type="image/png"))
    return response


def _camera_message(cam: dict) -> common_pb2.Camera:
    model = cam["model"]
    p = cam["params"]
    intr = common_pb2.CameraIntrinsics(model=_CAMERA_MODEL_BACK.get(model, common_pb2.CAMERA_MODEL_UNSPECIFIED),
                                       width_px=cam["width"], height_px=cam["height"])
    if model in ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL"):
        intr.fx_px = intr.fy_px = p[0]
        intr.cx_px, intr.cy_px = p[1], p[2]
        if len(p) > 3:
            intr.k1 = p[3]
        if len(p) > 4:
            intr.k2 = p[4]
    else:
        intr.fx_px, intr.fy_px, intr.cx_px, intr.cy_px = p[:4]
        if len(p) >= 8:
            intr.k1, intr.k2, intr.p1, intr.p2 = p[4:8]
        if len(p) >= 9:
            intr.k3 = p[8]
    return common_pb2.Camera(camera_id=cam["camera_id"], intrinsics=intr)


def _dense(ctx: OperationContext, req: pb.ReconstructRequest, model, work: Path, base: str, k: int,  # noqa: ANN001
           summary: pb.ModelSummary, timings: Timings, warnings: list[str], backend: int) -> None:
    from . import dense, surface

    meta: pb.ReconstructMetadata = ctx.metadata  # type: ignore[assignment]
    o = req.options
    opts = dense.DenseOptions(
        image_size_px=o.dense_image_size_px or 1600, neighbor_views=o.dense_neighbor_views or 6,
        min_triangulation_angle_deg=o.dense_min_triangulation_angle_deg or 3.0, min_views=o.fusion_min_views or 3,
        max_reprojection_error_px=o.fusion_max_reprojection_error_px or 2.0, threads=o.threads or 0,
        cuda=backend == pb.DENSE_MODE_CUDA_PATCH_MATCH,
    )

    def progress(done: int, total: int, message: str) -> None:
        meta.dense_views_done, meta.dense_views_total = done, total
        ctx.progress("dense", 78 + 14 * done / max(total, 1), message, done=done, total=total)

    with timings.step("dense"):
        cloud = dense.densify(model.reconstruction, work / "images", work / f"dense_{k}", opts, progress=progress)
    if cloud is None or len(cloud.points) == 0:
        warnings.append(f"model {k}: dense reconstruction produced no points")
        return
    ctx.progress("filtering", 92, f"{len(cloud.points)} fused points; removing outliers")
    with timings.step("filtering"):
        cloud = surface.clean(cloud, neighbors=o.outlier_neighbors or 20, std_ratio=o.outlier_std_ratio or 2.0,
                              radius_m=o.outlier_radius_m, min_neighbors=o.outlier_min_neighbors or 8,
                              voxel_m=o.voxel_size_m)
    ply = export.write_ply(work / "out" / f"dense_{k}.ply", cloud.points, cloud.colors, cloud.normals)
    summary.dense_ply.CopyFrom(ctx.put_file(ply, f"{base}/dense.ply", role="dense_cloud", media_type="application/vnd.ply"))
    summary.dense_point_count = len(cloud.points)
    if req.options.mesh:
        ctx.progress("mesh", 95, "meshing")
        with timings.step("mesh"):
            path, triangles = surface.mesh(cloud, work / "out" / f"mesh_{k}.ply",
                                           ball_pivoting=o.mesh_method == pb.MESH_METHOD_BALL_PIVOTING,
                                           depth=o.poisson_depth or 11, trim_quantile=o.poisson_trim_quantile or 0.02)
        summary.mesh_ply.CopyFrom(ctx.put_file(path, f"{base}/mesh.ply", role="mesh", media_type="application/vnd.ply"))
        summary.mesh_triangle_count = triangles


def register(server: grpc.Server, runtime: Runtime) -> None:
    runtime.operations.register(OperationSpec(
        pb.ReconstructRequest, pb.ReconstructResponse, pb.ReconstructMetadata, reconstruct,
    ))
    sfm_pb2_grpc.add_SfmServiceServicer_to_server(SfmServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["SfmService"].full_name,),
    register=register,
)


