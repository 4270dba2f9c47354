"""The viewer's layers of an inspection, read from its artifacts by role; a layer without data says why.

Each layer is built from what the services wrote (contract roles, `inventory`): clouds (octree tiles), the sfm
or uploaded mesh, the twin's mesh, camera frusta, the flight plan with missions, the plan-quality meshes
(Table 4 colours from quality-sim), located bolts and 3D defects (mapper), missing bolts with their cycles
(bolt-tda), detections (detector), orthoviews (mapper) and the report (reporter). Nothing is invented: a layer
whose artifact does not exist is listed as not available, with the stage that would produce it.
"""

from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.gateway import cameras, plyio
from bridgeinspect.gateway.artifacts import artifact_id
from bridgeinspect.gateway.inventory import Inventory, read_json, read_json_object
from bridgeinspect.gateway.resources import GatewayContext

CLOUD_ROLES = ("dense_cloud", "sampled_cloud", "point_cloud", "sparse_cloud")
QUALITY_METRICS = ("visibility", "resolution", "orientation")
MESH_MAGIC = b"BIMESH1\0"
MAX_MESH_FACES = 3_000_000
# Layer id: (title, roles that feed it, the stage that writes them).
LAYERS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "cloud": ("Point cloud", CLOUD_ROLES, "reconstruct / sample_point_cloud"),
    "mesh": ("Mesh", ("mesh",), "reconstruct (mesh)"),
    "twin_mesh": ("Twin mesh", ("twin_mesh_ply",), "generate_twin"),
    "cameras": ("Camera frusta", ("cameras", "cameras_ground_truth"), "reconstruct / simulate_capture"),
    "flight_plan": ("Flight plan", ("flight_plan",), "plan_flight"),
    "plan_quality": ("Plan quality (Table 4)", tuple(f"quality_{m}_ply" for m in QUALITY_METRICS), "evaluate_plan"),
    "bolts": ("Located bolts", ("located_objects",), "locate_objects"),
    "missing_bolts": ("Missing bolts", ("missing_bolts",), "find_missing_bolts"),
    "defects": ("3D defects", ("defects_3d",), "map_detections"),
    "detections": ("Detections", ("detections",), "detect"),
    "components": ("Components", ("components_cloud",), "segment_components"),
    "orthoviews": ("Orthoviews", ("orthoview_annotated", "orthoview"), "render_orthoview"),
    "report": ("Report", ("report_json", "report_pdf", "report_html"), "build_report"),
}


def rel(inspection: str, ref: common_pb2.ArtifactRef) -> str:
    return artifact_id(ref.key[len(inspection) + 1:])


def manifest(inv: Inventory) -> dict[str, Any]:
    """Every layer with whether its data exists, and the artifacts it draws from."""
    layers = []
    for layer_id, (title, roles, stage) in LAYERS.items():
        refs = [r for role in roles for r in inv.all(role)]
        entry: dict[str, Any] = {"id": layer_id, "title": title, "available": bool(refs)}
        if refs:
            entry["artifacts"] = [{"artifact": rel(inv.inspection, r), "role": r.role,
                                   "display_name": r.key.rsplit("/", 1)[-1], "size_bytes": int(r.size_bytes)}
                                  for r in refs]
        else:
            entry["reason"] = f"not available: no {' or '.join(roles)} artifact yet (stage {stage})"
        layers.append(entry)
    return {"inspection": inv.inspection, "layers": layers}


def camera_views(ctx: GatewayContext, inv: Inventory) -> list[cameras.CameraView]:
    """The inspection's posed photos: sfm's registered cameras, else the simulated capture's true poses."""
    images = {r.key.rsplit("/", 1)[-1]: r.key for r in inv.all("image")}
    sfm = inv.first("cameras")
    doc = read_json(ctx, sfm)
    if isinstance(doc, dict) and doc.get("images"):
        return cameras.from_sfm(doc, lambda file: images.get(file, ""))
    truth = inv.first("cameras_ground_truth")
    doc = read_json(ctx, truth)
    if isinstance(doc, dict) and truth is not None:
        base = truth.key.rsplit("/", 1)[0]
        return cameras.from_ground_truth(doc, lambda path: f"{base}/{path}")
    return []


def cameras_layer(views: list[cameras.CameraView]) -> dict[str, Any]:
    return {"cameras": [{"image_id": c.image_id, "centre": c.centre.tolist(), "rotation": c.rotation.tolist(),
                         "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy, "width": c.width, "height": c.height}
                        for c in views]}


def flight_plan_layer(doc: dict[str, Any]) -> dict[str, Any]:
    """Missions as ENU polylines with their photo waypoints (seed 002 Fig. 9)."""
    wps = doc.get("waypoints", [])
    out = []
    for m in doc.get("missions", []):
        first, count = int(m.get("first_waypoint_index", 0)), int(m.get("waypoint_count", 0))
        pts = [w for w in wps if first <= int(w.get("index", 0)) < first + count] or \
            [w for w in wps if w.get("mission_id") == m.get("mission_id")]
        line = [[float(w.get("position_enu", {}).get(a, 0.0)) for a in "xyz"] for w in pts]
        photos = [p for p, w in zip(line, pts, strict=True) if w.get("take_photo")]
        out.append({"mission_id": m.get("mission_id", ""), "surface": m.get("surface", ""), "path": line,
                    "photos": photos, "battery_fraction": m.get("battery_fraction", 0.0),
                    "line_of_sight_angle_deg": m.get("line_of_sight_angle_deg", 0.0)})
    return {"missions": out, "totals": doc.get("totals", {})}


def missing_bolts_layer(doc: dict[str, Any]) -> dict[str, Any]:
    """Missing bolts and anomalies with the cycles bolt-tda reconstructed around each hole (seed 000)."""
    def item(h: dict[str, Any], kind: str) -> dict[str, Any]:
        p = h.get("position_enu", {})
        cycle = [[float(v.get(a, 0.0)) for a in "xyz"] for v in h.get("cycle", {}).get("vertices", [])]
        return {"id": h.get("missing_bolt_id", ""), "kind": kind, "position": [float(p.get(a, 0.0)) for a in "xyz"],
                "cycle": cycle, "hole_diameter_mm": h.get("hole_diameter_mm", 0.0),
                "confidence": h.get("confidence", 0.0), "connection_id": h.get("connection_id", ""),
                "element_id": h.get("element_id", "")}
    return {"items": [item(h, "missing_bolt") for h in doc.get("missing_bolts", [])] +
                     [item(h, "anomaly") for h in doc.get("anomalies", [])],
            "connections": len(doc.get("connections", []))}


def twin_elements(ctx: GatewayContext, inv: Inventory) -> dict[str, Any]:
    """The twin's elements by id (type, name, AASHTO number) for colouring by element or component."""
    doc = read_json_object(ctx, inv.first("twin_ground_truth"))
    return {str(e["id"]): {"type": e.get("type", ""), "name": e.get("name", ""),
                           "aashto": e.get("aashto_element")} for e in doc.get("elements", [])}


def mesh_binary(data: bytes) -> bytes:
    """A PLY mesh as unindexed triangles for the viewer: MESH_MAGIC, a uint32 header length, a JSON header
    (faces, offset, has_rgb, has_elements), float32 positions relative to `offset` (9 per face), uint8 rgb
    (9 per face, padded to 4 bytes) and uint16 element ids (1 per face, padded)."""
    ply = plyio.read_ply(data)
    vertex, face = ply.get("vertex"), ply.get("face")
    if vertex is None or face is None:
        raise ValueError("the PLY has no vertex or face element")
    pts = plyio.vertex_columns(vertex, "x", "y", "z")
    names = face.dtype.names or ()
    index_field = next((n for n in ("vertex_indices", "vertex_index") if n in names), None)
    if pts is None or index_field is None or face[index_field].ndim != 2 or face[index_field].shape[1] != 3:
        raise ValueError("the PLY mesh needs x, y, z vertices and triangle faces")
    if len(face) > MAX_MESH_FACES:
        raise ValueError(f"the mesh has {len(face):,} faces; the viewer shows at most {MAX_MESH_FACES:,}")
    idx = face[index_field].astype(np.int64)
    if idx.size and (idx.min() < 0 or idx.max() >= len(pts)):
        raise ValueError("the PLY mesh has face indices out of range")
    offset = pts.min(axis=0) if len(pts) else np.zeros(3)
    tri = (pts[idx] - offset).astype("<f4")
    rgb = plyio.vertex_columns(vertex, "red", "green", "blue")
    parts = [tri.tobytes()]
    if rgb is not None:
        parts.append(_pad(rgb.astype(np.uint8)[idx].tobytes()))
    if "element_id" in names:
        parts.append(_pad(np.clip(face["element_id"], 0, 65535).astype("<u2").tobytes()))
    header = json.dumps({"faces": len(face), "offset": offset.tolist(), "has_rgb": rgb is not None,
                         "has_elements": "element_id" in names}).encode()
    header = _pad(header)
    return MESH_MAGIC + struct.pack("<I", len(header)) + header + b"".join(parts)


def _pad(data: bytes) -> bytes:
    return data + b" " * (-len(data) % 4)
