"""quality-sim's long-running operations, one handler per RPC: SimulateCapture, GenerateTwin, GenerateDataset,
SamplePointCloud and EvaluatePlan (seed 002 Table 4).

Each handler reads what the request refers to from the store, converts it with `requests` / `viewpoints`, runs
the library, uploads the outputs through the operation context (under the operation's prefix, removed on
failure or cancel) and fills the response with `responses`.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Iterator
from datetime import UTC, timedelta
from pathlib import Path

import numpy as np
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb

from . import connectivity, planshare, requests, responses, viewpoints
from . import evaluation as ev
from .datasets import CLASSES, generate, girder_span_poses
from .meshfiles import mesh_model, write_gltf
from .pointclouds import sample_point_cloud, write_ply
from .render.cameras import camera_from_preset, look_at
from .render.exif import exif_bytes, jpeg_bytes
from .render.labels import frame_labels
from .render.raycaster import Renderer, RenderSettings
from .twin.bridges import Bridge
from .twin.groundtruth import write_twin
from .viewpoints import Viewpoints

SERVICE = requests.SERVICE


# -- what requests refer to -----------------------------------------------------------------------------------
def resolve_twin(ctx: OperationContext, source: pb.TwinSource, field: str) -> None:
    """Turn a twin given as an earlier GenerateTwin's ground-truth document into the spec recorded in it
    (in place), after checking that the spec still rebuilds the same twin (fingerprint of mesh and bolts)."""
    if source.WhichOneof("source") != "ground_truth":
        return
    key = source.ground_truth.key
    try:
        doc = json.loads(ctx.store.get_bytes(key))
    except Exception as exc:  # noqa: BLE001 - missing object, not JSON: both are the caller's input
        raise bad_field(f"{field}.ground_truth", f"cannot read {key!r} as a twin ground-truth JSON: {exc}", service=SERVICE) from None
    source.spec.CopyFrom(requests.spec_from_ground_truth(doc, field))


def request_viewpoints(ctx: OperationContext, req: pb.SimulateCaptureRequest | pb.SamplePointCloudRequest,
                       bridge: Bridge) -> Viewpoints:
    """Poses, viewpoint ids and the camera of a request's flight plan / artifact / viewpoint list / cameras JSON."""
    if isinstance(req, pb.SimulateCaptureRequest):
        which = req.WhichOneof("viewpoints")
        if which in ("flight_plan", "flight_plan_artifact"):
            plan = req.flight_plan if which == "flight_plan" else viewpoints.flight_plan_from_json(
                ctx.store.get_bytes(req.flight_plan_artifact.key))
            if req.options.HasField("plan_share"):
                plan = plan_share(plan, bridge, req.options.plan_share)
            return viewpoints.plan_viewpoints(plan)
        if which is None:  # no plan given: the twin's built-in planner-style path over its first span (the contract)
            poses = girder_span_poses(bridge)
            assert isinstance(poses, list)  # without with_groups: the poses alone
            return Viewpoints(poses, [f"default-{i:04d}" for i in range(len(poses))], None)
    else:
        which = req.WhichOneof("visibility")
        if which == "cameras":
            return viewpoints.cameras_viewpoints(ctx.store.get_bytes(req.cameras.key))
    if which == "viewpoint_list":
        return viewpoints.list_viewpoints(req.viewpoint_list)
    if which == "flight_plan":
        return viewpoints.plan_viewpoints(req.flight_plan)
    return Viewpoints([], [], None)


def plan_share(plan: domain_pb2.FlightPlan, bridge: Bridge, share: pb.PlanShare) -> domain_pb2.FlightPlan:
    """A copy of `plan` whose photo waypoints outside the share no longer take photos; the share's spans and
    mission ids checked against the twin and the plan."""
    field = "options.plan_share"
    edges = planshare.span_edges(bridge.params.span_lengths)
    if any(n > len(edges) - 1 for n in share.span_numbers):
        raise bad_field(f"{field}.span_numbers", f"the twin has {len(edges) - 1} spans", service=SERVICE)
    known = {w.mission_id for w in plan.waypoints}
    unknown = sorted(set(share.mission_ids) - known)
    if unknown:
        raise bad_field(f"{field}.mission_ids", f"not missions of the plan: {', '.join(unknown)}; it has "
                        f"{', '.join(sorted(known))}", service=SERVICE)
    out = domain_pb2.FlightPlan()
    out.CopyFrom(plan)
    wps = [w for w in out.waypoints if w.take_photo]
    enu = np.array([[w.position_enu.x, w.position_enu.y, w.position_enu.z] for w in wps]).reshape(-1, 3)
    along = bridge.to_bridge_frame(enu)[:, 0]
    keep = planshare.share_mask(along, [w.mission_id for w in wps], edges, spans=list(share.span_numbers),
                                mission_ids=list(share.mission_ids), margin_m=share.span_margin_m,
                                surfaces=list(share.surfaces), surface_of=[w.surface for w in wps])
    if not keep.any():
        raise bad_field(field, "no photo waypoint of the plan lies in the share", service=SERVICE)
    for w, k in zip(wps, keep, strict=True):
        w.take_photo = bool(k)
    return out


# -- SimulateCapture ------------------------------------------------------------------------------------------
def simulate_capture(ctx: OperationContext, req: pb.SimulateCaptureRequest) -> pb.SimulateCaptureResponse:
    opts = requests.capture_options(req.options)
    ctx.progress("twin", 1, "building the twin")
    resolve_twin(ctx, req.twin, "twin")
    bridge = requests.twin_from(req.twin)
    poses, ids, plan_cam = request_viewpoints(ctx, req, bridge)
    cam = requests.capture_camera(req.options, plan_cam)
    r = Renderer(bridge)
    ctx.progress("exposure", 3, "metering one exposure for the capture")
    exposure = r.meter(cam, poses) + opts.exposure_compensation_ev
    meta = ctx.metadata
    assert isinstance(meta, pb.SimulateCaptureMetadata)
    meta.images_total = len(poses)
    resp = pb.SimulateCaptureResponse(camera=responses.camera_message(cam))
    records: list[dict] = []
    coco_images: list[dict] = []
    coco_anns: list[dict] = []
    seen: list[tuple[str, int]] = []
    rng = np.random.default_rng(int(req.twin.spec.seed) + 17)
    gps_sigma = [opts.gps_horizontal_sigma_m, opts.gps_horizontal_sigma_m, opts.gps_vertical_sigma_m]
    t0, rays = time.perf_counter(), 0
    for i, (pose, vid) in enumerate(zip(poses, ids, strict=True)):
        ctx.check_cancelled()
        st = RenderSettings(shadows=opts.shadows, noise=opts.noise, exposure_ev=exposure, seed=i, depth=True)
        frame = r.render(cam, pose, st)
        rays += frame.rays_cast
        labels = [x for x in frame_labels(bridge, cam, pose, frame, min_pixels=opts.min_visible_pixels)
                  if x.visible_fraction >= opts.min_visible_fraction]  # fmt: skip
        recorded = bridge.params.georef.enu_to_geodetic((pose.centre + rng.normal(0, 1, 3) * gps_sigma)[None])[0]
        taken = opts.start + opts.interval * i
        name = f"img_{i:05d}"
        lat, lon, alt = recorded
        exif = exif_bytes(camera=cam, latitude=lat, longitude=lon, altitude=alt, taken=taken)
        img_ref = ctx.put_bytes(jpeg_bytes(frame.image, exif, quality=opts.jpeg_quality), f"images/{name}.jpg", role="image",
                                media_type="image/jpeg")  # fmt: skip
        si = pb.SimulatedImage(viewpoint_id=vid, view=common_pb2.ImageView(
            image_id=name, image=img_ref, camera_id="sim-camera", pose=responses.pose_message(pose, bridge),
            recorded_position=responses.geo_point(recorded)))  # fmt: skip
        si.view.capture_time.FromDatetime(taken.replace(tzinfo=UTC) if taken.tzinfo is None else taken)
        if opts.write_depth_maps:
            path = ctx.work_dir() / f"{name}.npy"
            np.save(path, frame.depth.astype(np.float32))
            si.depth_map.CopyFrom(ctx.put_file(path, f"depth/{name}.npy", role="depth_map", media_type="application/x-npy"))
        for k, lab in enumerate(labels):
            si.labels.append(responses.label_message(lab, k, bridge))
            seen.append((lab.kind, i))
            coco_anns.append(responses.coco_annotation(lab, len(coco_anns) + 1, i, masks=opts.write_masks))
        coco_images.append({"id": i, "file_name": f"images/{name}.jpg", "width": cam.width, "height": cam.height})
        records.append({"image": f"images/{name}.jpg", "viewpoint_id": vid, "R": pose.R.round(9).tolist(), "t": pose.t.round(9).tolist(),
                        "centre_enu": pose.centre.round(6).tolist(), "recorded_gps": [lat, lon, alt], "taken": taken.isoformat()})  # fmt: skip
        resp.images.append(si)
        meta.images_rendered = i + 1
        meta.frames_per_second = (i + 1) / max(time.perf_counter() - t0, 1e-9)
        ctx.progress("render", 5 + 90 * (i + 1) / len(poses), f"image {i + 1} of {len(poses)}", done=i + 1, total=len(poses))
    dt = time.perf_counter() - t0
    cam_doc = {"camera": json_format.MessageToDict(resp.camera), "frame": responses.POSE_FRAME,
               "georeference": dataclasses.asdict(bridge.params.georef), "images": records, "exposure_ev": exposure}  # fmt: skip
    resp.cameras_ground_truth.CopyFrom(ctx.put_json(cam_doc, "cameras_ground_truth.json", role="cameras_ground_truth"))
    coco = {"images": coco_images, "annotations": coco_anns, "categories": responses.coco_categories()}
    resp.labels_coco.CopyFrom(ctx.put_json(coco, "labels_coco.json", role="labels_coco"))
    resp.label_counts.extend(responses.instance_counts(seen))
    resp.frames_per_second = len(poses) / max(dt, 1e-9)
    resp.rays_per_second = rays / max(dt, 1e-9)
    resp.render_duration.FromTimedelta(timedelta(seconds=dt))
    manifest = {"images": [json_format.MessageToDict(x.view.image) for x in resp.images], "exposure_ev": exposure,
                "twin_spec": json_format.MessageToDict(req.twin.spec)}  # fmt: skip
    resp.manifest.CopyFrom(ctx.put_json(manifest, "manifest.json", role="capture_manifest"))
    return resp


# -- GenerateTwin, GenerateDataset, SamplePointCloud ----------------------------------------------------------
def generate_twin(ctx: OperationContext, req: pb.GenerateTwinRequest) -> pb.GenerateTwinResponse:
    ctx.progress("build", 5, "building the twin")
    bridge = requests.twin_from(pb.TwinSource(spec=req.spec))
    meta = ctx.metadata
    assert isinstance(meta, pb.GenerateTwinMetadata)
    meta.elements_built, meta.defects_placed = len(bridge.elements), len(bridge.defects)
    ctx.progress("write", 60, "writing ground truth and meshes")
    paths = write_twin(bridge, ctx.work_dir() / "twin", json_format.MessageToDict(req.spec))
    resp = pb.GenerateTwinResponse(summary=responses.twin_summary(bridge, req.spec))
    resp.ground_truth.CopyFrom(ctx.put_file(paths["ground_truth"], "ground_truth.json", role="twin_ground_truth", media_type="application/json"))
    resp.mesh_ply.CopyFrom(ctx.put_file(paths["ply"], "twin.ply", role="twin_mesh_ply", media_type="application/x-ply"))
    resp.mesh_gltf.CopyFrom(ctx.put_file(paths["gltf"], "twin.gltf", role="twin_mesh_gltf", media_type="model/gltf+json"))
    ctx.progress("preview", 85, "rendering a preview")
    p = bridge.params
    eye = bridge.to_enu(np.array([[p.length * 0.5, -(p.deck_width + p.length * 0.6), p.soffit_height * 1.2]]))[0]
    target = bridge.to_enu(np.array([[p.length * 0.5, 0.0, p.soffit_height * 0.6]]))[0]
    cam = camera_from_preset("generic", width=800, height=600)
    frame = Renderer(bridge).render(cam, look_at(eye, target), RenderSettings(noise=0.0))
    from PIL import Image

    png = ctx.work_dir() / "preview.png"
    Image.fromarray(frame.image).save(png)
    resp.preview_png.CopyFrom(ctx.put_file(png, "preview.png", role="twin_preview", media_type="image/png"))
    return resp


DATASET_ROLES = {"coco.json": "dataset_coco", "poses.json": "cameras_ground_truth", "ground_truth.json": "twin_ground_truth"}


def generate_dataset(ctx: OperationContext, req: pb.GenerateDatasetRequest) -> pb.GenerateDatasetResponse:
    name = requests.DATASET_NAMES[req.dataset]
    opts = requests.dataset_options(req.options)
    out = ctx.work_dir() / "dataset"
    meta = ctx.metadata
    assert isinstance(meta, pb.GenerateDatasetMetadata)

    def progress(it: Iterator[dict], total: int) -> Iterator[dict]:
        meta.images_total = total
        for k, rec in enumerate(it):
            meta.images_done = k + 1
            ctx.progress("render", 90 * (k + 1) / total, f"image {k + 1} of {total}", done=k + 1, total=total)
            yield rec

    generate(name, out, seed=int(req.seed), width=opts.width, height=opts.height, limit=opts.limit, workers=opts.workers,
             progress=progress)  # fmt: skip
    ctx.progress("upload", 92, "uploading")
    prefix = opts.prefix
    resp = pb.GenerateDatasetResponse(dataset=req.dataset, seed=req.seed, bucket=ctx.store.bucket, prefix=ctx.artifact_prefix + prefix)
    files = []
    for f in sorted(out.rglob("*")):
        if not f.is_file():
            continue
        rel = f.relative_to(out).as_posix()
        ref = ctx.put_file(f, prefix + rel, role=DATASET_ROLES.get(f.name, "dataset_file"))
        files.append({"path": rel, "sha256": ref.sha256, "size_bytes": ref.size_bytes})
        if f.name == "coco.json":
            resp.coco_annotations.CopyFrom(ref)
        elif f.name == "poses.json":
            resp.cameras_ground_truth.CopyFrom(ref)
        elif f.name == "ground_truth.json":
            resp.twin_ground_truths.append(ref)
    coco = json.loads((out / "coco.json").read_text())
    resp.image_count = len(coco["images"])
    resp.instance_counts.extend(responses.instance_counts((CLASSES[a["category_id"] - 1], a["image_id"]) for a in coco["annotations"]))
    doc = {"dataset": name, "seed": int(req.seed), "files": files, "options": json_format.MessageToDict(req.options)}
    resp.manifest.CopyFrom(ctx.put_json(doc, prefix + "manifest.json", role="dataset_manifest"))
    return resp


def sample_cloud(ctx: OperationContext, req: pb.SamplePointCloudRequest) -> pb.SamplePointCloudResponse:
    opts = requests.cloud_options(req.options)
    resolve_twin(ctx, req.twin, "twin")
    bridge = requests.twin_from(req.twin)
    poses, _, plan_cam = request_viewpoints(ctx, req, bridge)
    cam = viewpoints.camera_from(plan_cam, plan_cam.intrinsics.width_px if plan_cam else 0,
                                 plan_cam.intrinsics.height_px if plan_cam else 0)  # fmt: skip
    ctx.progress("sample", 10, f"sampling {len(poses)} cameras' view of the twin")
    pc = sample_point_cloud(
        bridge, cam, poses, density=1.0 / opts.spacing_m**2, noise_m=opts.noise_m, outlier_fraction=opts.outlier_fraction,
        seed=int(req.twin.spec.seed), max_range_m=opts.max_range_m, max_incidence_deg=opts.max_incidence_deg,
        min_views=opts.min_views, element_ids=opts.element_ids, crop=opts.crop,
    )  # fmt: skip
    meta = ctx.metadata
    assert isinstance(meta, pb.SamplePointCloudMetadata)
    meta.points_sampled, meta.cameras_done = len(pc), len(poses)
    ctx.progress("write", 80, f"writing {len(pc)} points")
    path = write_ply(pc, ctx.work_dir() / "cloud.ply")
    resp = pb.SamplePointCloudResponse(point_count=len(pc), outlier_count=int(pc.outlier.sum()), mean_spacing_mm=opts.spacing_m * 1000)
    seen = {int(e) for e in np.unique(pc.element_id)} if len(pc) else set()
    resp.connections.extend(responses.connection_regions(bridge, seen if opts.element_ids is None else opts.element_ids & seen))
    resp.point_cloud.CopyFrom(ctx.put_file(path, "sampled_cloud.ply", role="sampled_cloud", media_type="application/x-ply"))
    resp.labels.CopyFrom(ctx.put_json(responses.cloud_legend(bridge), "sampled_cloud_labels.json", role="sampled_cloud_labels"))
    bounds = responses.cloud_bounds(pc)
    if bounds is not None:
        resp.bounds.CopyFrom(bounds)
    return resp


# -- EvaluatePlan ---------------------------------------------------------------------------------------------
def _evaluation_inputs(ctx: OperationContext, req: pb.EvaluatePlanRequest) -> viewpoints.EvaluationInputs:
    which = req.WhichOneof("viewpoints")
    if which == "viewpoint_list":
        return viewpoints.list_evaluation_inputs(req.viewpoint_list)
    plan = req.flight_plan
    if which == "flight_plan_artifact":
        try:
            plan = viewpoints.flight_plan_from_json(ctx.store.get_bytes(req.flight_plan_artifact.key))
        except json_format.ParseError as exc:
            raise bad_field("flight_plan_artifact", f"not a flight plan JSON: {exc}", service=SERVICE) from None
        if not viewpoints.photo_waypoints(plan):
            raise bad_field("flight_plan_artifact", "the plan has no waypoint with take_photo", service=SERVICE)
    return viewpoints.plan_evaluation_inputs(plan)


def _plan_groups(ctx: OperationContext, req: pb.EvaluatePlanRequest) -> tuple[list[str], list[int]] | None:
    """Mission id and row of every photo waypoint, in frame order; None for a viewpoint list."""
    which = req.WhichOneof("viewpoints")
    if which == "viewpoint_list":
        return None
    plan = req.flight_plan if which == "flight_plan" else viewpoints.flight_plan_from_json(
        ctx.store.get_bytes(req.flight_plan_artifact.key))
    wps = viewpoints.photo_waypoints(plan)
    return [w.mission_id for w in wps], [w.row for w in wps]


def _prior_model(ctx: OperationContext, req: pb.EvaluatePlanRequest, frame: LocalFrame | None,
                 geometry: domain_pb2.BridgeGeometry | None) -> tuple[ev.ElementModel, LocalFrame | None]:
    """(model, the model's ENU frame or None) of the request's prior model."""
    src = req.prior_model.WhichOneof("source")
    if src == "twin":
        resolve_twin(ctx, req.prior_model.twin, "prior_model.twin")
        bridge = requests.twin_from(req.prior_model.twin)
        return ev.model_from_twin(bridge), bridge.params.georef
    if src == "mesh":
        ref = req.prior_model.mesh
        path = ctx.work_dir() / ("prior" + Path(ref.key).suffix.lower())
        path.write_bytes(ctx.store.get_bytes(ref.key))
        try:
            model = mesh_model(path, own_elements=req.options.element_split == pb.ELEMENT_SPLIT_MODEL_ELEMENTS)
        except ValueError as exc:
            raise bad_field("prior_model.mesh", str(exc), service=SERVICE) from None
        return model, frame
    geo = req.prior_model.block_model_geometry if src == "block_model_geometry" else geometry
    if geo is None:
        raise bad_field("prior_model", "required: the flight plan carries no bridge geometry", service=SERVICE)
    f = frame or viewpoints.geometry_frame(geo)
    return viewpoints.block_model_of(geo, f), f


def _put_renders(ctx: OperationContext, model: ev.ElementModel, result: ev.Evaluation, centres: np.ndarray | None,
                 resp: pb.EvaluatePlanResponse) -> None:
    """Per metric: the colour-coded mesh (PLY, and glTF when open3d writes it) and a PNG render."""
    work = ctx.work_dir()
    for k, metric in enumerate(ev.METRICS):
        ctx.check_cancelled()
        ctx.progress("renders", 85 + 5 * k, f"{metric} mesh and render")
        colours = ev.face_colours(model, result, metric)
        r = pb.MetricRenders(metric=responses.METRIC_ENUM[metric])
        ply = work / f"quality_{metric}.ply"
        ev.write_coloured_ply(model, colours, ply)
        r.mesh_ply.CopyFrom(ctx.put_file(ply, f"quality_{metric}.ply", role=f"quality_{metric}_ply", media_type="application/x-ply"))
        glb = work / f"quality_{metric}.glb"
        if write_gltf(model, colours, glb):
            r.mesh_gltf.CopyFrom(ctx.put_file(glb, f"quality_{metric}.glb", role=f"quality_{metric}_gltf",
                                              media_type="model/gltf-binary"))  # fmt: skip
        png = ev.render_png(model, result, metric, frame_centres=centres)
        r.render_png.CopyFrom(ctx.put_bytes(png, f"quality_{metric}.png", role=f"quality_{metric}_png", media_type="image/png"))
        resp.renders.append(r)


def evaluate_plan(ctx: OperationContext, req: pb.EvaluatePlanRequest) -> pb.EvaluatePlanResponse:
    opts = requests.evaluation_options(req.options)
    meta = ctx.metadata
    assert isinstance(meta, pb.EvaluatePlanMetadata)
    ctx.progress("viewpoints", 1, "reading the viewpoints")
    frames, cam, frame, geometry = _evaluation_inputs(ctx, req)
    ctx.progress("model", 3, "building the a-priori model")
    model, model_frame = _prior_model(ctx, req, frame, geometry)
    frame = frame or model_frame
    if not opts.model_elements:
        ctx.progress("split", 6, f"splitting the model into about {opts.target_element_count} elements")
        model = ev.split_target_count(model, opts.target_element_count)
    ctx.check_cancelled()
    roi_poly = viewpoints.region_of_interest(req, geometry)
    roi = viewpoints.polygon_enu(roi_poly, frame) if roi_poly is not None and frame is not None else None
    meta.frames_total, meta.element_count = len(frames), len(model.element_ids)

    def progress(done: int, total: int) -> None:
        ctx.check_cancelled()
        meta.frames_done = done
        ctx.progress("cast", 10 + 70 * done / max(total, 1), f"frame {done} of {total}", done=done, total=total)

    result = ev.evaluate(model, frames, cam, thresholds=opts.thresholds, min_visible_pixels=opts.min_visible_pixels,
                         ray_grid_columns=opts.ray_grid_columns, full_resolution=opts.full_resolution,
                         max_depth_m=opts.max_depth_m, roi_enu=roi, excluded_ids=opts.excluded_ids, workers=opts.workers,
                         progress=progress)  # fmt: skip
    resp = pb.EvaluatePlanResponse(elements=[responses.element_message(e) for e in result.elements],
                                   summary=responses.summary_message(result.summary), rays_cast=result.rays_cast)  # fmt: skip
    resp.evaluation_duration.FromTimedelta(timedelta(seconds=result.duration_s))
    groups = _plan_groups(ctx, req)
    if groups is not None and result.cells_seen is not None and len(frames) == len(groups[0]):
        links = connectivity.plan_connectivity(result.cells_seen, np.array([f.R for f in frames]), ev.HIT_CELL_M,
                                               *groups)
        resp.connectivity.extend(responses.link_message(x) for x in links)
    ctx.progress("write", 82, "per-element table and summary")
    doc = responses.evaluation_doc(result, cam, opts.thresholds)
    resp.evaluation_json.CopyFrom(ctx.put_json(doc, "evaluation.json", role="quality_evaluation"))
    resp.elements_csv.CopyFrom(ctx.put_bytes(responses.elements_csv(result), "evaluation_elements.csv", role="quality_elements_csv",
                                             media_type="text/csv"))  # fmt: skip
    rng = np.random.default_rng(0)
    palette = rng.integers(40, 230, (len(model.element_ids), 3)).astype(np.uint8)
    work = ctx.work_dir()
    ev.write_coloured_ply(model, palette[model.face_element], work / "elements.ply")
    resp.elements_mesh.CopyFrom(ctx.put_file(work / "elements.ply", "evaluation_elements.ply", role="evaluation_elements_mesh",
                                             media_type="application/x-ply"))  # fmt: skip
    if opts.renders:
        _put_renders(ctx, model, result, np.array([f.centre for f in frames]) if frames else None, resp)
    s = result.summary
    ctx.progress("done", 100, "; ".join(f"{m}: " + "/".join(str(s[m][c]["count"]) for c in responses.CLASS_ENUM) for m in ev.METRICS))
    return resp
