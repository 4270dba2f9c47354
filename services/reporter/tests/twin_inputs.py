"""Report inputs made from the digital twin's ground truth (services/quality-sim), as the pipeline's services
would send them: the mapper's Defect3D (outlines moved and resized by measurement noise, a few low-confidence
false detections), bolt-tda's missing bolts (a few millimetres off), the element inventory as BridgeElement
messages; and a second inspection of the same twin with grown and new defects.

Shared by tests/test_twin_report.py, tests/contract/reporter and bench/bench_reporter.py. Every random choice
is seeded.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.quality_sim.twin.bridges import Bridge, build_bridge, preset
from bridgeinspect.quality_sim.twin.defects import place_defects
from bridgeinspect.quality_sim.twin.groundtruth import ground_truth_document

if TYPE_CHECKING:
    from bridgeinspect.quality_sim.render.raycaster import Renderer

CLASS_ENUM = {"crack": common_pb2.OBJECT_CLASS_CRACK, "spall": common_pb2.OBJECT_CLASS_SPALL,
              "exposed_rebar": common_pb2.OBJECT_CLASS_EXPOSED_REBAR,
              "efflorescence": common_pb2.OBJECT_CLASS_EFFLORESCENCE, "corrosion": common_pb2.OBJECT_CLASS_CORROSION}
TYPE_ENUM = {"deck": domain_pb2.COMPONENT_TYPE_DECK, "steel_girder": domain_pb2.COMPONENT_TYPE_GIRDER,
             "concrete_beam": domain_pb2.COMPONENT_TYPE_GIRDER, "cross_frame": domain_pb2.COMPONENT_TYPE_CROSS_FRAME,
             "diaphragm": domain_pb2.COMPONENT_TYPE_DIAPHRAGM, "pier_column": domain_pb2.COMPONENT_TYPE_PIER,
             "pier_wall": domain_pb2.COMPONENT_TYPE_PIER, "pier_cap": domain_pb2.COMPONENT_TYPE_PIER_CAP,
             "bearing": domain_pb2.COMPONENT_TYPE_BEARING, "abutment": domain_pb2.COMPONENT_TYPE_ABUTMENT,
             "splice_plate": domain_pb2.COMPONENT_TYPE_SPLICE_PLATE, "barrier": domain_pb2.COMPONENT_TYPE_RAILING}
GROWN_IDS_EVERY = 4  # every 4th defect of the first inspection grows
NEW_COUNTS = {"crack": 3, "efflorescence": 2, "corrosion": 2}


@lru_cache(maxsize=2)
def twin(seed: int = 0) -> Bridge:
    """The default twin (two 30 m spans, steel plate girders), built once per process."""
    return build_bridge(preset("default"), seed=seed)


def ground_truth(seed: int = 0) -> dict:
    return copy.deepcopy(_ground_truth(seed))


@lru_cache(maxsize=2)
def _ground_truth(seed: int) -> dict:
    return ground_truth_document(twin(seed))


def vec(p: Sequence[float] | np.ndarray) -> common_pb2.Vector3:
    return common_pb2.Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def elements(doc: dict) -> list[domain_pb2.BridgeElement]:
    """The twin's element inventory as BridgeElement messages (ENU boxes, AASHTO numbers, one-based spans)."""
    out = []
    for e in doc["elements"]:
        if e["type"] == "ground":
            continue
        lo, hi = np.asarray(e["bbox_min"], float), np.asarray(e["bbox_max"], float)
        out.append(domain_pb2.BridgeElement(
            element_id=str(e["id"]), type=TYPE_ENUM.get(e["type"], domain_pb2.COMPONENT_TYPE_OTHER),
            aashto_element_number=e["aashto_element"] or 0, display_name=e["name"],
            span_number=0 if e["span"] is None else e["span"] + 1,
            bounds=common_pb2.BoundingBox3D(centre=vec((lo + hi) / 2), half_extents_m=vec((hi - lo) / 2),
                                            rotation=common_pb2.Quaternion(w=1.0)),
        ))  # fmt: skip
    return out


def reported_defects(doc: dict, seed: int, *, position_sigma_m: float = 0.03, size_sigma: float = 0.05,
                     false_detections: int = 3) -> list[domain_pb2.Defect3D]:
    """The twin's defects as the mapper reports them, with measurement noise, plus low-confidence false ones."""
    rng = np.random.default_rng(seed)
    out = []
    for d in doc["defects"]:
        pts = np.asarray(d["points"], float)
        n = np.asarray(d["surface_normal"], float)
        shift = rng.normal(0, position_sigma_m, 3)
        shift -= np.dot(shift, n) * n  # along the surface
        scale = 1 + rng.normal(0, size_sigma)
        c = pts.mean(axis=0)
        moved = c + shift + (pts - c) * scale
        crack = d["class"] == "crack"
        closed = d["geometry"] == "polygon"
        length = float(np.linalg.norm(np.diff(moved, axis=0), axis=1).sum()) if crack else float(
            np.sqrt(((moved[:, None] - moved[None]) ** 2).sum(-1)).max())
        out.append(domain_pb2.Defect3D(
            defect_id=f"defect3d-{d['id']:04d}", object_class=CLASS_ENUM[d["class"]],
            outline=common_pb2.Polyline3D(vertices=[vec(p) for p in moved], closed=closed),
            centroid_enu=vec(moved.mean(axis=0)), area_m2=0.0 if crack else float(d["area_m2"]) * scale**2,
            length_m=length, max_width_mm=1e3 * d["width_m"] * (1 + rng.normal(0, 0.1)) if crack else 0.0,
            depth_mm=1e3 * d["depth_m"] * (1 + rng.normal(0, 0.1)) if d["class"] == "spall" else 0.0,
            element_id=str(d["element_id"]), confidence=float(rng.uniform(0.6, 0.98)), surface_normal=vec(n),
        ))  # fmt: skip
    for k in range(false_detections):
        d = doc["defects"][int(rng.integers(len(doc["defects"])))]
        p = np.asarray(d["points"], float).mean(axis=0) + rng.normal(0, 1.0, 3)
        out.append(domain_pb2.Defect3D(defect_id=f"defect3d-false-{k}", object_class=common_pb2.OBJECT_CLASS_SPALL,
                                       centroid_enu=vec(p), area_m2=0.05, length_m=0.3,
                                       element_id=str(d["element_id"]), confidence=float(rng.uniform(0.1, 0.4))))
    return out


def reported_missing_bolts(doc: dict, seed: int, *, sigma_m: float = 0.002) -> list[bolt_tda_pb2.MissingBolt]:
    """The twin's missing bolts as bolt-tda reports them (element: the connection's plate element)."""
    rng = np.random.default_rng(seed + 1)
    conns = {c["id"]: c for c in doc["connections"]}
    out = []
    for b in doc["bolts"]:
        if b["present"]:
            continue
        c = conns[b["connection_id"]]
        out.append(bolt_tda_pb2.MissingBolt(
            missing_bolt_id=f"connection-{c['id']}/hole-{b['id']}", connection_id=f"connection-{c['id']}",
            position_enu=vec(np.asarray(b["centre"]) + rng.normal(0, sigma_m, 3)), normal_enu=vec(b["axis"]),
            hole_diameter_mm=1e3 * b["diameter"] + 2.0, confidence=float(rng.uniform(0.7, 0.95)),
            element_id=str(c["element_id"]),
        ))  # fmt: skip
    return out


def second_inspection(seed: int = 0, *, growth: float = 1.45, new_seed: int = 7) -> tuple[dict, set[int], set[int]]:
    """The twin's ground truth some years later: every GROWN_IDS_EVERY-th defect grown (outline scaled by
    `growth` about its centre, crack polylines extended and widened), and new cracks, efflorescence and
    corrosion placed by quality-sim's defect placer. Returns the document, the grown and the new defect ids."""
    bridge = copy.deepcopy(twin(seed))
    grown = set()
    for d in bridge.defects:
        if d.id % GROWN_IDS_EVERY or d.cls == "exposed_rebar" or d.host_defect >= 0:
            continue
        s = bridge.surfaces[d.surface]
        lo, hi = np.array([0.03, 0.03]), np.array([s.width - 0.03, s.height - 0.03])
        if d.cls == "crack":
            p = d.outline_uv
            step = p[-1] - p[-2]
            extra = p[-1] + np.cumsum(np.repeat(step[None], max(int(len(p) * (growth - 1)), 2), 0), axis=0)
            d.outline_uv = np.clip(np.vstack([p, extra]), lo, hi)
            d.width *= growth
        else:
            d.outline_uv = np.clip(d.centre_uv + (d.outline_uv - d.centre_uv) * growth, lo, hi)
        grown.add(d.id)
    eligible = [i for i, s in enumerate(bridge.surfaces) if s.role != "hidden" and s.meshed]
    view = [bridge.surfaces[i] for i in eligible]
    added = place_defects(np.random.default_rng(new_seed), view, NEW_COUNTS, first_id=len(bridge.defects))
    for d in added:
        d.surface = eligible[d.surface]
    bridge.defects.extend(added)
    return ground_truth_document(bridge), grown, {d.id for d in added}


def twin_photos(doc: dict, targets: list[np.ndarray], normals: list[np.ndarray], *, width: int = 640,
                distances: tuple[float, ...] = (2.0, 3.5)) -> tuple[common_pb2.Camera, list[tuple[common_pb2.ImageView, bytes]]]:
    """Images of the twin rendered by quality-sim, looking at each target along its surface normal from each
    distance (the second view 20 degrees off the normal): the camera and per image its view (pose set,
    image artifact left for the caller) and JPEG bytes."""
    from scipy.spatial.transform import Rotation

    from bridgeinspect.quality_sim.render.cameras import camera_from_preset, look_at
    from bridgeinspect.quality_sim.render.exif import jpeg_bytes
    from bridgeinspect.quality_sim.render.raycaster import RenderSettings

    cam = camera_from_preset("phantom4pro", width=width)
    renderer = _renderer()
    settings = RenderSettings(shadows=False, sky_visibility=False, antialias=False, depth=False, exposure_ev=0.0)
    camera = common_pb2.Camera(camera_id="cam-0", intrinsics=common_pb2.CameraIntrinsics(
        model=common_pb2.CAMERA_MODEL_OPENCV, width_px=cam.width, height_px=cam.height, fx_px=cam.fx, fy_px=cam.fy,
        cx_px=cam.cx, cy_px=cam.cy, k1=cam.k1, k2=cam.k2, p1=cam.p1, p2=cam.p2, k3=cam.k3))
    out = []
    for k, (c, n) in enumerate(zip(targets, normals, strict=True)):
        n = n / np.linalg.norm(n)
        side = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        side /= np.linalg.norm(side)
        for j, dist in enumerate(distances):
            direction = n if j == 0 else np.cos(np.radians(20)) * n + np.sin(np.radians(20)) * side
            pose = look_at(c + dist * direction, c)
            frame = renderer.render(cam, pose, settings)
            qx, qy, qz, qw = Rotation.from_matrix(pose.R).as_quat()
            centre = pose.centre
            view = common_pb2.ImageView(image_id=f"IMG_{k:03d}_{j}", camera_id="cam-0", pose=common_pb2.CameraPose(
                rotation=common_pb2.Quaternion(w=qw, x=qx, y=qy, z=qz), translation=vec(pose.t), centre_enu=vec(centre)))
            out.append((view, jpeg_bytes(frame.image, b"")))
    return camera, out


@lru_cache(maxsize=1)
def _renderer() -> Renderer:
    from bridgeinspect.quality_sim.render.raycaster import Renderer

    return Renderer(twin(0))


def write_twin_mesh(path: Path) -> None:
    """The twin's surface mesh as PLY (what GENERATE_TWIN stores as twin_mesh_ply)."""
    from bridgeinspect.quality_sim.twin.meshing import write_ply

    write_ply(twin(0).mesh, path)
