"""Flight plans and bridge geometry on quality-sim's side: waypoint heading / gimbal pitch -> camera pose, plan
camera -> pinhole intrinsics, WGS84 polygons -> local ENU, the planner's BridgeGeometry of a twin, and the a-priori
model of EvaluatePlan (twin, uploaded mesh, or block model from a BridgeGeometry).

Conventions are the planner's (quality-sim does not import it): local ENU metres, z = height above the ground
under the bridge; world-to-camera x_cam = R x + t with OpenCV camera axes (x right, y down, z forward); a
waypoint's heading is degrees clockwise from north, its gimbal pitch 0 level, -90 nadir, +90 straight up.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from bridgeinspect.common.v1 import common_pb2, domain_pb2

from . import evaluation as ev
from .render.cameras import Pose, camera_from_preset
from .twin.bridges import Bridge
from .twin.georef import Georeference

FloatArray = np.ndarray

def component_type(kind: str) -> int:
    """Twin element type (or block-model kind) -> ComponentType enum value (unspecified when unknown)."""
    names = {"deck": "DECK", "steel_girder": "GIRDER", "concrete_beam": "GIRDER", "cross_frame": "CROSS_FRAME",
             "diaphragm": "DIAPHRAGM", "pier_column": "PIER", "pier_wall": "PIER", "pier_cap": "PIER_CAP",
             "bearing": "BEARING", "abutment": "ABUTMENT", "splice_plate": "SPLICE_PLATE",
             "gusset_plate": "GUSSET_PLATE", "barrier": "RAILING", "ground": "GROUND"}
    name = names.get(kind)
    if name is None:
        return domain_pb2.COMPONENT_TYPE_UNSPECIFIED
    return int(domain_pb2.ComponentType.Value(f"COMPONENT_TYPE_{name}"))


# -- poses ----------------------------------------------------------------------------------------------------
def world_to_camera(heading_deg: float, pitch_deg: float) -> FloatArray:
    """Rotation ENU -> camera (OpenCV) for a heading and a gimbal pitch; image right is the heading's right, so a
    nadir photo has its top towards the heading (the planner's convention)."""
    h, p = math.radians(heading_deg), math.radians(pitch_deg)
    f = np.array([math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])
    right = np.array([math.cos(h), -math.sin(h), 0.0])
    down = np.cross(f, right)
    return np.stack([right, down, f])


def waypoint_pose(w: domain_pb2.Waypoint) -> Pose:
    R = world_to_camera(w.heading_deg, w.gimbal_pitch_deg)
    c = np.array([w.position_enu.x, w.position_enu.y, w.position_enu.z])
    return Pose(R, -R @ c)


def photo_waypoints(plan: domain_pb2.FlightPlan) -> list[domain_pb2.Waypoint]:
    return [w for w in plan.waypoints if w.take_photo]


def frames_of_poses(poses: list[Pose], ids: list[str]) -> list[ev.Frame]:
    return [ev.Frame(i, p.R, p.centre) for p, i in zip(poses, ids, strict=True)]


# -- cameras --------------------------------------------------------------------------------------------------
PRESET_ALIASES = {"": "phantom4pro", "dji-phantom-4-pro": "phantom4pro", "dji-mavic-3-enterprise": "mavic3e",
                  "dji-zenmuse-h20-wide": "zenmuse_h20"}  # fmt: skip


def intrinsics_of(cam: common_pb2.Camera | None) -> ev.Intrinsics:
    """Pinhole intrinsics of a Camera message (its intrinsics when fx is set, else its preset; default P4P).
    Lens distortion is ignored: per-element statistics do not need it."""
    if cam is not None and cam.intrinsics.fx_px > 0 and cam.intrinsics.width_px > 0 and cam.intrinsics.height_px > 0:
        k = cam.intrinsics
        return ev.Intrinsics(int(k.width_px), int(k.height_px), k.fx_px, k.fy_px or k.fx_px, k.cx_px or k.width_px / 2,
                             k.cy_px or k.height_px / 2)  # fmt: skip
    name = cam.preset if cam is not None else ""
    c = camera_from_preset(PRESET_ALIASES.get(name, name))
    return ev.Intrinsics(int(c.width), int(c.height), c.fx, c.fy, c.cx, c.cy)


def known_camera(cam: common_pb2.Camera) -> bool:
    from .render.cameras import SENSORS

    if cam.intrinsics.fx_px > 0 and cam.intrinsics.width_px > 0 and cam.intrinsics.height_px > 0:
        return True
    name = PRESET_ALIASES.get(cam.preset, cam.preset)
    return name in SENSORS or name == "generic"


# -- frames and polygons --------------------------------------------------------------------------------------
def georef_of(g: common_pb2.GeoReference) -> Georeference:
    o = g.origin
    return Georeference(o.latitude_deg, o.longitude_deg, o.altitude_m, g.heading_deg)


def polygon_llh(poly: common_pb2.GeoPolygon) -> FloatArray:
    return np.array([[v.latitude_deg, v.longitude_deg, v.altitude_m] for v in poly.vertices], float).reshape(-1, 3)


def geometry_frame(geo: domain_pb2.BridgeGeometry) -> Georeference:
    """The local ENU frame of a BridgeGeometry: its georeference, else (as the planner) the region's centroid at
    the ground altitude, heading along the region's longest edge."""
    raw = polygon_llh(geo.region)
    ground = geo.ground_altitude_m or float(raw[:, 2].mean())
    if geo.HasField("georeference"):
        return georef_of(geo.georeference)
    probe = Georeference(float(raw[:, 0].mean()), float(raw[:, 1].mean()), ground, 90.0)
    enu = probe.wgs84_to_enu(np.c_[raw[:, :2], np.full(len(raw), ground)])
    edges = np.roll(enu, -1, 0) - enu
    k = int(np.argmax(np.linalg.norm(edges[:, :2], axis=1)))
    heading = float(np.degrees(np.arctan2(edges[k, 0], edges[k, 1])) % 360)
    c = enu[:, :2].mean(0)
    lat, lon, _ = probe.enu_to_wgs84(np.array([[c[0], c[1], 0.0]]))[0]
    return Georeference(float(lat), float(lon), ground, heading)


def polygon_enu(poly: common_pb2.GeoPolygon, frame: Georeference) -> FloatArray:
    """(N,2) local ENU of a WGS84 polygon (horizontal position only, projected at the frame's altitude)."""
    raw = polygon_llh(poly)
    return frame.wgs84_to_enu(np.c_[raw[:, :2], np.full(len(raw), frame.height_m)])[:, :2]


def block_model_of(geo: domain_pb2.BridgeGeometry, frame: Georeference | None = None) -> ev.ElementModel:
    """Block model (deck slab, pier prisms, ground) of a BridgeGeometry in `frame` (default: the geometry's own)."""
    frame = frame or geometry_frame(geo)
    region = polygon_enu(geo.region, frame)
    piers = [polygon_enu(p, frame) for p in geo.piers]
    return ev.block_model(region, piers, deck_top_m=geo.deck_top_height_m, deck_bottom_m=geo.deck_bottom_height_m)


# -- the twin as the planner's BridgeGeometry -----------------------------------------------------------------
def _geo_polygon(points_enu: FloatArray, g: Georeference) -> common_pb2.GeoPolygon:
    llh = g.enu_to_wgs84(np.c_[points_enu[:, :2], np.zeros(len(points_enu))])
    return common_pb2.GeoPolygon(vertices=[common_pb2.GeoPoint(latitude_deg=a, longitude_deg=b, altitude_m=c)
                                           for a, b, c in llh])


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


# -- uploaded meshes ------------------------------------------------------------------------------------------
MESH_SUFFIXES = (".ply", ".obj", ".gltf", ".glb")


def mesh_model(path: Path, *, own_elements: bool) -> ev.ElementModel:
    """An uploaded PLY/OBJ/glTF (local ENU metres) as an ElementModel: one element ("mesh"), or with
    `own_elements` one element per connected component (the mesh's own parts)."""
    import open3d as o3d

    mesh = o3d.io.read_triangle_mesh(str(path))
    v = np.asarray(mesh.vertices, float)
    f = np.asarray(mesh.triangles, np.int64)
    if len(f) == 0:
        raise ValueError("the mesh has no triangles (or its format could not be read)")
    if own_elements:
        labels, _, _ = mesh.cluster_connected_triangles()
        lab = np.asarray(labels, np.int64)
        used, fe = np.unique(lab, return_inverse=True)
        ids = [f"part-{k + 1}" for k in range(len(used))]
        return ev.ElementModel(v, f, fe.astype(np.int64), ids)
    return ev.ElementModel(v, f, np.zeros(len(f), np.int64), ["mesh"])


def write_gltf(model: ev.ElementModel, colours: np.ndarray, path: Path) -> bool:
    """Binary glTF of the coloured model (unshared vertices, vertex colours); False when open3d cannot write it."""
    import open3d as o3d

    v = model.vertices[model.faces].reshape(-1, 3)
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v),
                                     o3d.utility.Vector3iVector(np.arange(len(v)).reshape(-1, 3).astype(np.int32)))
    mesh.vertex_colors = o3d.utility.Vector3dVector(np.repeat(colours, 3, axis=0).astype(float) / 255)
    mesh.compute_vertex_normals()
    ok = o3d.io.write_triangle_mesh(str(path), mesh, write_ascii=False, print_progress=False)
    return bool(ok) and path.exists() and path.stat().st_size > 0
