"""quality-sim library results to messages and documents: poses, the twin's connections and planner geometry,
ground-truth labels (messages and COCO), the capture's camera, and EvaluatePlan's per-element table and summary.

Local ENU metres throughout; WGS84 through the twin's georeference (core.geodesy.LocalFrame).
"""

from __future__ import annotations

import csv
import dataclasses
import io
from collections.abc import Iterable

import numpy as np
from scipy.spatial.transform import Rotation

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.geodesy import FloatArray, LocalFrame
from bridgeinspect.core.proto_enums import enum_value
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb

from . import evaluation as ev
from .connectivity import Link
from .datasets import CLASSES
from .pointclouds import PointCloud
from .render.cameras import Camera, Pose
from .render.labels import Instance, rle_encode
from .twin.bridges import Bridge
from .twin.connections import connection_box

OBJECT_CLASS = {"bolt": common_pb2.OBJECT_CLASS_BOLT, "crack": common_pb2.OBJECT_CLASS_CRACK, "spall": common_pb2.OBJECT_CLASS_SPALL,
                "exposed_rebar": common_pb2.OBJECT_CLASS_EXPOSED_REBAR, "efflorescence": common_pb2.OBJECT_CLASS_EFFLORESCENCE,
                "corrosion": common_pb2.OBJECT_CLASS_CORROSION}  # fmt: skip
METRIC_ENUM = {"visibility": pb.QUALITY_METRIC_VISIBILITY, "resolution": pb.QUALITY_METRIC_RESOLUTION,
               "orientation": pb.QUALITY_METRIC_ORIENTATION}
CLASS_ENUM = {"not_met": pb.QUALITY_CLASS_NOT_MET, "acceptable": pb.QUALITY_CLASS_ACCEPTABLE,
              "satisfactory": pb.QUALITY_CLASS_SATISFACTORY}
POSE_FRAME = "local ENU metres; x_cam = R x + t (OpenCV)"


def vec3(a: Iterable[float]) -> common_pb2.Vector3:
    x, y, z = (float(c) for c in a)
    return common_pb2.Vector3(x=x, y=y, z=z)


def geo_point(lat_lon_h: Iterable[float]) -> common_pb2.GeoPoint:
    lat, lon, alt = (float(c) for c in lat_lon_h)
    return common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon, altitude_m=alt)


def component_type(kind: str) -> domain_pb2.ComponentType:
    """Twin element type (or block-model kind) -> ComponentType enum value (unspecified when unknown)."""
    names = {"deck": "DECK", "steel_girder": "GIRDER", "concrete_beam": "GIRDER", "cross_frame": "CROSS_FRAME",
             "diaphragm": "DIAPHRAGM", "pier_column": "PIER", "pier_wall": "PIER", "pier_cap": "PIER_CAP",
             "bearing": "BEARING", "abutment": "ABUTMENT", "splice_plate": "SPLICE_PLATE",
             "gusset_plate": "GUSSET_PLATE", "barrier": "RAILING", "ground": "GROUND"}  # fmt: skip
    name = names.get(kind)
    if name is None:
        return domain_pb2.COMPONENT_TYPE_UNSPECIFIED
    return enum_value(domain_pb2.ComponentType, domain_pb2.ComponentType.Value(f"COMPONENT_TYPE_{name}"))


# -- the twin -------------------------------------------------------------------------------------------------
def pose_message(pose: Pose, bridge: Bridge) -> common_pb2.CameraPose:
    x, y, z, w = Rotation.from_matrix(pose.R).as_quat()
    c = pose.centre
    return common_pb2.CameraPose(rotation=common_pb2.Quaternion(w=w, x=x, y=y, z=z), translation=vec3(pose.t), centre_enu=vec3(c),
                                 centre_wgs84=geo_point(bridge.params.georef.enu_to_geodetic(c[None])[0]))  # fmt: skip


def connection_regions(bridge: Bridge, element_ids: set[int] | None = None) -> list[domain_pb2.ConnectionRegion]:
    """The twin's bolted connections as regions for bolt-tda (oriented plate boxes in local ENU)."""
    out = []
    for conn in bridge.connections:
        if element_ids is not None and conn.element_id not in element_ids:
            continue
        box = connection_box(conn, bridge.bolts)
        x, y, z, w = Rotation.from_matrix(box.axes).as_quat()
        diameters = {bridge.bolts[i].diameter for i in conn.bolt_ids}
        out.append(domain_pb2.ConnectionRegion(
            connection_id=f"connection-{conn.id}", element_id=str(conn.element_id),
            region=common_pb2.BoundingBox3D(centre=vec3(box.centre), half_extents_m=vec3(box.half_extents),
                                            rotation=common_pb2.Quaternion(w=w, x=x, y=y, z=z)),
            plate_normal=vec3(box.axes[:, 2]), bolt_diameter_mm=1000 * diameters.pop() if len(diameters) == 1 else 0.0,
        ))  # fmt: skip
    return out


def _geo_polygon(points_enu: FloatArray, g: LocalFrame) -> common_pb2.GeoPolygon:
    llh = g.enu_to_geodetic(np.c_[points_enu[:, :2], np.zeros(len(points_enu))])
    return common_pb2.GeoPolygon(vertices=[geo_point(p) for p in llh])


def twin_geometry(bridge: Bridge) -> domain_pb2.BridgeGeometry:
    """The twin as the planner takes it: the deck outline as the region (WGS84, counter-clockwise), each pier's
    footprint (cap and columns or wall, bounding rectangle in the bridge frame) as an obstacle, deck top (top of
    the slab) and bottom (underside of the girders or beams, the lowest part of the superstructure) heights above
    the ground, and the twin's georeference (ENU origin on the ground)."""
    p = bridge.params
    g = p.georef
    L, W = p.length, p.deck_width
    outline = np.array([[0.0, -W / 2, 0.0], [L, -W / 2, 0.0], [L, W / 2, 0.0], [0.0, W / 2, 0.0]])
    geo = domain_pb2.BridgeGeometry(
        region=_geo_polygon(bridge.to_enu(outline), g),
        deck_top_height_m=p.soffit_height + p.deck_thickness,
        deck_bottom_height_m=p.soffit_height - p.girder_depth,
        ground_altitude_m=g.height_m,
        georeference=common_pb2.GeoReference(origin=common_pb2.GeoPoint(
            latitude_deg=g.latitude_deg, longitude_deg=g.longitude_deg, altitude_m=g.height_m), heading_deg=g.heading_deg),
    )  # fmt: skip
    m = bridge.mesh
    piers: dict[str, list[int]] = {}
    for e in bridge.elements:
        if e.type in ("pier_cap", "pier_column", "pier_wall"):
            piers.setdefault(e.name.split("_")[0], []).append(e.id)
    for name in sorted(piers, key=lambda s: int(s[4:]) if s[4:].isdigit() else 0):
        faces = m.faces[np.isin(m.element_ids, piers[name])]
        pts = bridge.to_bridge_frame(m.vertices[np.unique(faces)])
        lo, hi = pts[:, :2].min(0), pts[:, :2].max(0)
        rect = np.array([[lo[0], lo[1], 0.0], [hi[0], lo[1], 0.0], [hi[0], hi[1], 0.0], [lo[0], hi[1], 0.0]])
        geo.piers.append(_geo_polygon(bridge.to_enu(rect), g))
    return geo


def twin_summary(bridge: Bridge, spec: pb.TwinSpec) -> pb.TwinSummary:
    """GenerateTwin's summary: counts, connections, the planner geometry and the missing bolts."""
    out = pb.TwinSummary(resolved_spec=spec, bolt_count=len(bridge.bolts), triangle_count=bridge.mesh.face_count,
                         connections=connection_regions(bridge), geometry=twin_geometry(bridge))  # fmt: skip
    for bolt in bridge.bolts:
        if not bolt.present:
            out.missing_bolts.add(bolt_id=f"bolt-{bolt.id}", connection_id=f"connection-{bolt.connection_id}",
                                  centre_enu=vec3(bolt.centre), axis=vec3(bolt.axis), diameter_mm=1000 * bolt.diameter,
                                  present=False)  # fmt: skip
    return out


# -- captures -------------------------------------------------------------------------------------------------
def camera_message(cam: Camera) -> common_pb2.Camera:
    """The capture's camera (full OpenCV model at the render size)."""
    return common_pb2.Camera(camera_id="sim-camera", make=cam.make, model_name=cam.model, intrinsics=common_pb2.CameraIntrinsics(
        model=common_pb2.CAMERA_MODEL_FULL_OPENCV, width_px=cam.width, height_px=cam.height, fx_px=cam.fx, fy_px=cam.fy,
        cx_px=cam.cx, cy_px=cam.cy, k1=cam.k1, k2=cam.k2, k3=cam.k3, p1=cam.p1, p2=cam.p2,
        sensor_width_mm=cam.sensor_width_mm, focal_length_mm=cam.focal_length_mm))  # fmt: skip


def object_id(lab: Instance) -> str:
    return f"bolt-{lab.object_id}" if lab.kind == "bolt" else f"defect-{lab.object_id}"


def label_message(lab: Instance, mask_index: int, bridge: Bridge) -> pb.GroundTruthLabel:
    """One visible object of one image, with the twin element it sits on (a bolt's connection's element)."""
    x0, y0, x1, y1 = lab.bbox
    if lab.kind == "bolt":
        element = bridge.connections[bridge.bolts[lab.object_id].connection_id].element_id
    else:
        element = bridge.defects[lab.object_id].element_id
    return pb.GroundTruthLabel(object_id=object_id(lab), object_class=OBJECT_CLASS[lab.kind],
                               box=common_pb2.BoundingBox2D(x_min_px=x0, y_min_px=y0, x_max_px=x1, y_max_px=y1),
                               visible_fraction=lab.visible_fraction, visible_pixels=lab.pixel_count, mask_index=mask_index,
                               element_id=str(element))  # fmt: skip


def coco_annotation(lab: Instance, annotation_id: int, image_id: int, *, masks: bool) -> dict:
    """COCO annotation of one label (bbox x, y, width, height in pixels; RLE segmentation when `masks`)."""
    x0, y0, x1, y1 = lab.bbox
    return {"id": annotation_id, "image_id": image_id, "category_id": CLASSES.index(lab.kind) + 1, "bbox": [x0, y0, x1 - x0, y1 - y0],
            "area": lab.pixel_count, "iscrowd": 0, "segmentation": rle_encode(lab.mask) if masks else [],
            "object_id": object_id(lab), "visible_fraction": lab.visible_fraction}  # fmt: skip


def coco_categories() -> list[dict]:
    return [{"id": k + 1, "name": c} for k, c in enumerate(CLASSES)]


def instance_counts(annotations: Iterable[tuple[str, int]]) -> list[domain_pb2.ObjectClassCount]:
    """(class name, image id) per instance -> instances and images per object class, sorted by class name."""
    per: dict[str, tuple[int, set[int]]] = {}
    for cls, image in annotations:
        n, images = per.get(cls, (0, set()))
        images.add(image)
        per[cls] = (n + 1, images)
    return [domain_pb2.ObjectClassCount(object_class=OBJECT_CLASS[c], instances=n, images=len(imgs)) for c, (n, imgs) in sorted(per.items())]


# -- point clouds ---------------------------------------------------------------------------------------------
def cloud_legend(bridge: Bridge) -> dict:
    """The PLY's integer element and bolt ids explained."""
    return {"elements": {str(e.id): {"type": e.type, "name": e.name} for e in bridge.elements},
            "bolts": {str(b.id): {"connection_id": b.connection_id, "present": b.present} for b in bridge.bolts}}  # fmt: skip


def cloud_bounds(pc: PointCloud) -> common_pb2.BoundingBox3D | None:
    """Axis-aligned bounds of the points (identity rotation); None when there are none."""
    if not len(pc):
        return None
    lo, hi = pc.points.min(0), pc.points.max(0)
    return common_pb2.BoundingBox3D(centre=vec3((lo + hi) / 2), half_extents_m=vec3((hi - lo) / 2),
                                    rotation=common_pb2.Quaternion(w=1.0))  # fmt: skip


# -- EvaluatePlan ---------------------------------------------------------------------------------------------
def element_message(e: ev.ElementEvaluation) -> pb.ElementEvaluation:
    return pb.ElementEvaluation(
        element_id=e.element_id, component_type=component_type(e.component), in_region_of_interest=e.in_roi,
        area_m2=e.area_m2, centroid_enu=vec3(e.centroid), normal_enu=vec3(e.normal), observations=e.observations,
        visible_pixels=e.visible_pixels, best_resolution_mm_per_px=e.best_resolution_mm,
        best_resolution_frame=e.best_resolution_frame, best_resolution_depth_m=e.best_resolution_depth_m,
        best_orientation_deg=e.best_orientation_deg, best_orientation_frame=e.best_orientation_frame,
        visibility_class=enum_value(pb.QualityClass, e.visibility_class),
        resolution_class=enum_value(pb.QualityClass, e.resolution_class),
        orientation_class=enum_value(pb.QualityClass, e.orientation_class),
    )  # fmt: skip


def summary_message(s: dict) -> pb.EvaluationSummary:
    """evaluation.summary dict -> EvaluationSummary (Table 4)."""
    out = pb.EvaluationSummary(element_count=s["element_count"], frame_count=s["frame_count"],
                               region_of_interest_element_count=s["region_of_interest_element_count"],
                               all_satisfactory=bool(s["all_satisfactory"]))  # fmt: skip
    for metric, enum in METRIC_ENUM.items():
        m = out.metrics.add(metric=enum, element_count=s[metric]["element_count"])
        for name, cls in CLASS_ENUM.items():
            m.classes.add(quality_class=cls, count=s[metric][name]["count"], percent=s[metric][name]["percent"])
    return out


def elements_csv(result: ev.Evaluation) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["element_id", "component", "in_roi", "area_m2", "cx", "cy", "cz", "observations", "visible_pixels",
                "best_resolution_mm_per_px", "best_resolution_frame", "best_resolution_depth_m", "best_orientation_deg",
                "best_orientation_frame", "visibility", "resolution", "orientation"])  # fmt: skip
    for e in result.elements:
        w.writerow([e.element_id, e.component, int(e.in_roi), f"{e.area_m2:.4f}", *(f"{x:.3f}" for x in e.centroid), e.observations,
                    e.visible_pixels, f"{e.best_resolution_mm:.4f}", e.best_resolution_frame, f"{e.best_resolution_depth_m:.3f}",
                    f"{e.best_orientation_deg:.3f}", e.best_orientation_frame, ev.CLASS_NAMES[e.visibility_class],
                    ev.CLASS_NAMES[e.resolution_class], ev.CLASS_NAMES[e.orientation_class]])  # fmt: skip
    return buf.getvalue().encode()


def evaluation_doc(result: ev.Evaluation, cam: Camera, thresholds: ev.Thresholds) -> dict:
    """evaluation.json: the summary, the pinhole camera, the thresholds and every element."""
    return {"summary": result.summary, "frame": POSE_FRAME,
            "camera": {k: getattr(cam, k) for k in ("width", "height", "fx", "fy", "cx", "cy")},
            "duration_s": result.duration_s, "rays_cast": result.rays_cast, "thresholds": dataclasses.asdict(thresholds),
            "elements": [{**{k: v for k, v in dataclasses.asdict(e).items() if k not in ("centroid", "normal")},
                          "centroid": e.centroid.round(4).tolist(), "normal": e.normal.round(5).tolist(),
                          **{f"{m}_class_name": ev.CLASS_NAMES[getattr(e, f"{m}_class")] for m in ev.METRICS}}
                         for e in result.elements]}  # fmt: skip


LINK_KIND = {"consecutive_missions": pb.LINK_KIND_CONSECUTIVE_MISSIONS,
             "neighbouring_lines": pb.LINK_KIND_NEIGHBOURING_LINES, "other_missions": pb.LINK_KIND_OTHER_MISSIONS}


def link_message(x: Link) -> pb.ConnectivityLink:
    return pb.ConnectivityLink(kind=LINK_KIND[x.kind], group_a=x.a, group_b=x.b, shared_area_m2=x.shared_area_m2,
                               smaller_area_m2=x.smaller_area_m2, shared_percent=100 * x.share,
                               frame_pairs=x.frame_pairs)
