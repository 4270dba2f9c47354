"""RenderOrthoview's operation: read the surface, cameras and annotations, frame every view first (a view
that cannot be framed fails the request before anything is written), then per view the depth model, the
texture, the annotation layer and the files."""

from __future__ import annotations

import json
from collections.abc import Callable

import grpc
import numpy as np
from numpy.typing import NDArray

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import FieldViolation, ServiceError, bad_field
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from . import georaster, orthorequests, responses
from .orthoannotations import Annotation3D, Placed, draw, place, vector_outlines
from .orthoframes import FrameError, ViewFrame, bridge_axes, ray_start, view_frame
from .orthoview import DepthModel, depth_model, shaded, texture, vertex_coloured
from .surface import Surface, SurfaceError, load_surface, read_ply

SERVICE = "mapper"


def _precondition(field: str, rule: str) -> ServiceError:
    return ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "NOTHING_TO_RENDER", f"{field}: {rule}", SERVICE,
                        {"field": field}, (FieldViolation(field, rule),))


def _vertex_colours(data: bytes, surface: Surface, field: str) -> np.ndarray:
    props = read_ply(data).vertex_props
    if not all(k in props for k in ("red", "green", "blue")):
        raise bad_field(field, "TEXTURE_SOURCE_VERTEX_COLORS needs a surface with vertex red, green, blue",
                        service=SERVICE)
    col = np.column_stack([props["red"], props["green"], props["blue"]]).astype(np.float64)
    if col.max() <= 1.0:
        col *= 255
    col = np.clip(col, 0, 255).astype(np.uint8)
    return np.repeat(col, 4, axis=0) if surface.from_cloud else col  # a surfel has 4 corners per point


def _annotations(ctx: OperationContext, req: pb.RenderOrthoviewRequest) -> list[Annotation3D]:
    from .inputs import _read

    out = [a for k, d in enumerate(req.defects) if (a := orthorequests.defect_annotation(d, k)) is not None]
    out += [orthorequests.object_annotation(o, k) for k, o in enumerate(req.objects)]
    for i, ref in enumerate(req.annotation_files):
        field = f"annotation_files[{i}]"
        try:
            out += orthorequests.annotations_from_file(_read(ctx, ref, field), field)
        except ValueError as exc:
            raise bad_field(field, f"artifact {ref.key!r} is not a defects or objects JSON: {exc}",
                            service=SERVICE) from None
    return out


def render_orthoview(ctx: OperationContext, req: pb.RenderOrthoviewRequest) -> pb.RenderOrthoviewResponse:
    from .inputs import _cameras, _Images, _progress, _read

    meta: pb.RenderOrthoviewMetadata = ctx.metadata
    meta.views_total = len(req.views)
    ctx.progress("loading", 1, "reading the surface, cameras and annotations")
    source = orthorequests.SOURCES[req.texture_source]
    data = _read(ctx, req.surface, "surface")
    try:
        surface = load_surface(data)
    except SurfaceError as exc:
        raise bad_field("surface", f"artifact {req.surface.key!r} is not a mesh or point cloud: {exc}",
                        service=SERVICE) from None
    colours = _vertex_colours(data, surface, "surface") if source == "vertex_colors" else None
    cams = _cameras(ctx, req.cameras, "cameras") if source == "images" else None
    items = _annotations(ctx, req)
    frame_geo = cams.frame if cams is not None else None
    heading = None
    if req.HasField("cameras") and req.cameras.HasField("georeference") and req.cameras.georeference.heading_deg:
        hd = np.radians(req.cameras.georeference.heading_deg)
        heading = np.array([np.sin(hd), np.cos(hd), 0.0])
    views = cams.views if cams is not None else None
    axes = bridge_axes(surface.vertices, axis_hint=views.centres if views is not None else None, heading_hint=heading,
                       cast=surface.cast)
    frames = []
    for i, s in enumerate(req.views):
        try:
            frames.append(view_frame(orthorequests.view_request(s), axes))
        except FrameError as exc:
            raise bad_field(f"views[{i}].{exc.field}", exc.rule, service=SERVICE) from None
    images = _Images(ctx, cams.views, dict(cams.images)) if cams is not None else None
    issues = []
    if cams is not None:
        issues += [responses.image_issue(k, grpc.StatusCode.INVALID_ARGUMENT, "CAMERA_UNUSABLE", r, service=SERVICE)
                   for k, r in cams.refused.items()]
        issues += [responses.image_issue(k, grpc.StatusCode.NOT_FOUND, "IMAGE_FILE_MISSING",
                                         "the cameras name this image but no image file was given for it",
                                         service=SERVICE) for k in cams.views.image_ids if k not in cams.images]
    resp = pb.RenderOrthoviewResponse()
    n = len(frames)
    for i, (s, fr) in enumerate(zip(req.views, frames, strict=True)):
        lo, hi = 5 + 90 * i / n, 5 + 90 * (i + 1) / n
        report = _progress(ctx, lo, hi)
        ctx.check_cancelled()
        heights = views.centres[views.axes[:, 2] > 0.5, 2] if views is not None else None
        start = -np.inf if (s.near_m or s.far_m) else ray_start(fr, axes, orthorequests.KINDS[s.kind], heights)
        def depth_progress(f: float, _r: Callable[[str, float, str], None] = report, _v: str = s.view_id) -> None:
            _r("depth", 0.3 * f, _v)

        model = depth_model(surface, fr, start_m=start, progress=depth_progress)
        if not model.hit.any():
            raise bad_field(f"views[{i}]", f"the surface has nothing inside view {s.view_id!r} (centre, extent or "
                            "depth range miss it)", service=SERVICE)
        if source == "images":
            assert cams is not None and images is not None  # read above for this source

            def on(frac: float, stage: str, done: int, _r: Callable[[str, float, str], None] = report,
                   _v: str = s.view_id) -> None:
                meta.images_blended = done
                _r(stage, 0.3 + 0.6 * frac, _v)

            rgb, label, stats = texture(model, surface, cams.views, images, blend=not req.disable_blending,
                                        progress=on)
            covered = label >= 0
            if not covered.any():
                raise _precondition("cameras", f"no image sees any of view {s.view_id!r} (from the front, unhidden, "
                                    "not grazing)")
            used = stats.images_used
        else:
            rgb = vertex_coloured(model, surface, colours) if colours is not None else shaded(model)
            covered, used = model.hit, []
        rgba = np.dstack([rgb, np.where(covered, 255, 0).astype(np.uint8)])
        report("annotations", 0.92, s.view_id)
        placed = place(items, fr, model.depth)
        resp.views.append(_write(ctx, s, fr, model, rgba, placed, used, covered, frame_geo, req.disable_callouts))
        meta.views_done = i + 1
    if images is not None:
        issues += list(images.issues.values())
    resp.image_errors.extend(issues)
    return resp


def _write(ctx: OperationContext, spec: pb.OrthoviewSpec, fr: ViewFrame, model: DepthModel,
           rgba: NDArray[np.uint8], placed: list[Placed], used: list[str], covered: NDArray[np.bool_],
           frame_geo: LocalFrame | None, no_callouts: bool) -> pb.RenderedOrthoview:
    vid = spec.view_id
    resolved = pb.OrthoviewSpec()
    resolved.CopyFrom(spec)
    resolved.gsd_mm_per_px = fr.gsd_m * 1000
    resolved.width_m, resolved.height_m = fr.width_px * fr.gsd_m, fr.height_px * fr.gsd_m
    resolved.centre.CopyFrom(responses.vec3(fr.centre))
    resolved.max_size_px = orthorequests.view_max_size_px(spec)
    out = pb.RenderedOrthoview(spec=resolved, width_px=fr.width_px, height_px=fr.height_px,
                               gsd_mm_per_px=fr.gsd_m * 1000, origin_enu=responses.vec3(fr.origin),
                               pixel_x_enu=responses.vec3(fr.right * fr.gsd_m),
                               pixel_y_enu=responses.vec3(fr.down * fr.gsd_m), coverage=float(covered.mean()),
                               source_image_ids=used)
    plan = spec.kind == pb.ORTHOVIEW_KIND_PLAN_TOP and frame_geo is not None
    affine = (georaster.projected(fr, frame_geo.enu_to_geodetic) if plan and frame_geo is not None
              else georaster.view_metric(fr))
    out.crs = affine.crs
    d = f"orthoviews/{vid}/"
    out.orthophoto.CopyFrom(ctx.put_bytes(georaster.png(rgba), d + "orthophoto.png", role="orthoview",
                                          media_type="image/png"))
    out.world_file.CopyFrom(ctx.put_bytes(affine.world_file(), d + "orthophoto.pgw", role="orthoview_world_file",
                                          media_type="text/plain"))
    if plan:
        out.geotiff.CopyFrom(ctx.put_bytes(georaster.geotiff(rgba, affine), d + "orthophoto.tif",
                                           role="orthoview_geotiff", media_type="image/tiff"))
    depth = np.where(model.hit, model.depth, np.nan).astype(np.float32)
    out.depth.CopyFrom(ctx.put_bytes(georaster.depth_tiff(depth), d + "depth.tif", role="orthoview_depth",
                                     media_type="image/tiff"))
    out.annotated.CopyFrom(ctx.put_bytes(draw(rgba, placed, callouts=not no_callouts), d + "annotated.png",
                                         role="orthoview_annotated", media_type="image/png"))
    for p in placed:
        x0, y0, x1, y1 = p.box
        out.annotations.add(annotation_id=p.source.annotation_id, object_class=p.source.object_class,
                            box=common_pb2.BoundingBox2D(x_min_px=x0, y_min_px=y0, x_max_px=x1, y_max_px=y1),
                            occluded=p.occluded, outline_px=[float(v) for v in p.outline_px.ravel()])
    geo = vector_outlines(placed, affine)
    geo["crs_name"] = affine.crs
    out.annotations_geojson.CopyFrom(ctx.put_bytes(json.dumps(geo).encode(), d + "annotations.geojson",
                                                   role="orthoview_annotations", media_type="application/geo+json"))
    doc = {"view_id": vid, "frame": "local ENU metres", "crs": affine.crs,
           "origin_enu": fr.origin.tolist(), "pixel_x_enu": (fr.right * fr.gsd_m).tolist(),
           "pixel_y_enu": (fr.down * fr.gsd_m).tolist(), "view_direction_enu": fr.forward.tolist(),
           "gsd_mm_per_px": fr.gsd_m * 1000, "width_px": fr.width_px, "height_px": fr.height_px,
           "affine_to_crs": [affine.a, affine.b, affine.c, affine.d, affine.e, affine.f],
           "coverage": float(covered.mean()), "source_image_ids": list(used),
           "annotations": [responses.message_dict(a) for a in out.annotations]}
    out.metadata_json.CopyFrom(ctx.put_json(doc, d + "orthoview.json", role="orthoview_meta"))
    return out
