"""What the viewer's HTTP routes do: resolve an inspection's artifacts and answer scene, tile, pick, photo and
photo-ray requests. Every function takes the caller's tenant and an inspection name and resolves it first, so
another tenant's inspection (or an artifact outside it) is NOT_FOUND before anything is read.
"""

from __future__ import annotations

import json
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import grpc
import numpy as np
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.operations import OperationManager
from bridgeinspect.gateway import cameras, pins, plyio, records, scene
from bridgeinspect.gateway.artifacts import relative_key
from bridgeinspect.gateway.inventory import (
    Inventory,
    inspection_frame,
    inventory,
    read_json,
    read_json_object,
)
from bridgeinspect.gateway.picking import Pick, Ray, fit_plane, ray_triangles
from bridgeinspect.gateway.resources import GatewayContext, get_inspection_doc
from bridgeinspect.gateway.tenancy import SERVICE
from bridgeinspect.gateway.tiles import TileReader, start_build
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.reporter.v1 import reporter_pb2

MESH_ROLES = ("mesh", "twin_mesh_ply", "evaluation_elements_mesh",
              *(f"quality_{m}_ply" for m in scene.QUALITY_METRICS))
SURFACE_ROLES = ("mesh", "twin_mesh_ply")  # what a photo ray is intersected with, in this order
VISIBILITY_PX = 1.5
NORMAL_RADIUS_M = 0.03
INVENTORY_TTL_S = 10.0  # a finished run's outputs show in the viewer within this time


@dataclass
class Opened:
    inspection: gw.Inspection
    inv: Inventory


class Viewer:
    """The viewer's state shared by its routes: the tile reader and a small cache of meshes for ray casts."""

    def __init__(self, gctx: GatewayContext, ops: OperationManager) -> None:
        self.gctx, self.ops = gctx, ops
        self.tiles = TileReader(gctx)
        self._meshes: OrderedDict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = OrderedDict()
        self._inventories: dict[str, tuple[float, Inventory]] = {}
        self._octrees: dict[tuple[str, str], str] = {}  # (inspection, artifact) -> octree.json key, once built
        self._finished: dict[tuple[str, str], bytes] = {}  # the same -> the finished build's answer
        self._lock = threading.Lock()

    def open(self, tenant: str, name: str) -> Opened:
        """The caller's inspection (checked on every call) and its inventory (cached for INVENTORY_TTL_S)."""
        inspection = get_inspection_doc(self.gctx, tenant, name)
        now = time.monotonic()
        with self._lock:
            cached = self._inventories.get(inspection.name)
        if cached is None or now - cached[0] > INVENTORY_TTL_S:
            cached = (now, inventory(self.gctx, inspection.name))
            with self._lock:
                if len(self._inventories) > 256:
                    self._inventories.clear()
                self._inventories[inspection.name] = cached
        return Opened(inspection, cached[1])

    def artifact(self, opened: Opened, artifact: str, roles: tuple[str, ...]) -> common_pb2.ArtifactRef:
        """The inspection's artifact of one of `roles` by its artifact id; NOT_FOUND otherwise."""
        key = f"{opened.inspection.name}/{relative_key(artifact)}"
        for role in roles:
            for ref in opened.inv.all(role):
                if ref.key == key:
                    return ref
        raise not_found("artifact", f"{opened.inspection.name}/artifacts/{artifact}", service=SERVICE)

    # -- scene ------------------------------------------------------------------------------------------------
    def scene(self, tenant: str, name: str) -> dict[str, Any]:
        opened = self.open(tenant, name)
        doc = scene.manifest(opened.inv)
        bridge_name = opened.inspection.name.rsplit("/inspections/", 1)[0]
        bridge = records.load(self.gctx.store, gw.Bridge, bridge_name)
        doc["units"] = "us_customary" if bridge is not None and bridge.units == reporter_pb2.UNIT_SYSTEM_US_CUSTOMARY \
            else "metric"
        doc["elements"] = scene.twin_elements(self.gctx, opened.inv)
        frame = inspection_frame(self.gctx, opened.inspection, opened.inv)
        doc["georeference"] = None if frame is None else {"latitude_deg": frame.latitude_deg,
                                                          "longitude_deg": frame.longitude_deg,
                                                          "height_m": frame.height_m}
        return doc

    def layer(self, tenant: str, name: str, layer: str) -> dict[str, Any]:
        opened = self.open(tenant, name)
        if layer not in scene.LAYERS:
            raise bad_field("layer", f"must be one of {', '.join(scene.LAYERS)}", service=SERVICE)
        title, roles, stage = scene.LAYERS[layer]
        refs = [r for role in roles for r in opened.inv.all(role)]
        if not refs:
            return {"layer": layer, "available": False,
                    "reason": f"not available: no {' or '.join(roles)} artifact yet (stage {stage})"}
        out: dict[str, Any] = {"layer": layer, "available": True}
        if layer == "cameras":
            out.update(scene.cameras_layer(scene.camera_views(self.gctx, opened.inv)))
        elif layer == "flight_plan":
            out.update(scene.flight_plan_layer(read_json_object(self.gctx, refs[0])))
        elif layer == "missing_bolts":
            out.update(scene.missing_bolts_layer(read_json_object(self.gctx, refs[0])))
        elif layer in ("bolts", "defects", "detections", "report"):
            out["document"] = read_json(self.gctx, next((r for r in refs if r.key.endswith(".json")), None))
        out["artifacts"] = [{"artifact": scene.rel(opened.inspection.name, r), "role": r.role} for r in refs]
        return out

    def report_pins(self, tenant: str, name: str) -> dict[str, Any]:
        """The inspection's pins exactly as BuildReportRequest.pins carries them (bridgeinspect.reporter.v1.Pin),
        and the notes it leaves out, each with the reason."""
        opened = self.open(tenant, name)
        sent, notes = [], []
        for pin in pins.inspection_pins(self.gctx, opened.inspection.name):
            reason = pins.note_reason(pin)
            if reason:
                notes.append({"pin_id": pin.name.rsplit("/", 1)[-1], "title": pin.display_name, "reason": reason})
            else:
                sent.append(json_format.MessageToDict(pins.report_pin(pin), preserving_proto_field_name=True))
        return {"pins": sent, "notes": notes}

    def mesh(self, tenant: str, name: str, artifact: str) -> bytes:
        opened = self.open(tenant, name)
        ref = self.artifact(opened, artifact, MESH_ROLES)
        try:
            return scene.mesh_binary(self.gctx.store.get_bytes(ref.key))
        except ValueError as exc:
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "MESH_UNREADABLE", str(exc), SERVICE) from None

    def file(self, tenant: str, name: str, artifact: str) -> tuple[bytes, str]:
        """An image, orthoview or report file of the inspection, streamed through the gateway."""
        opened = self.open(tenant, name)
        roles = ("image", "orthoview", "orthoview_annotated", "report_pdf", "report_html", "report_photo",
                 "quality_visibility_png", "quality_resolution_png", "quality_orientation_png", "twin_preview")
        ref = self.artifact(opened, artifact, roles)
        stat = self.gctx.store.stat(ref.key)
        return self.gctx.store.get_bytes(ref.key), (stat.media_type if stat is not None else "") or \
            "application/octet-stream"

    # -- clouds -----------------------------------------------------------------------------------------------
    def tiles_status(self, tenant: str, name: str, artifact: str) -> bytes:
        """Start (once) or follow the tile build of a cloud, as JSON; with the octree document when done (that
        answer is kept, serialised, since a built octree never changes)."""
        opened = self.open(tenant, name)
        done = self._finished.get((opened.inspection.name, artifact))
        if done is not None:
            return done
        ref = self.artifact(opened, artifact, scene.CLOUD_ROLES)
        if not ref.size_bytes:
            stat = self.gctx.store.stat(ref.key)
            if stat is None:
                raise not_found("artifact", ref.key, service=SERVICE)
            ref = common_pb2.ArtifactRef(key=ref.key, role=ref.role, size_bytes=stat.size_bytes, sha256=stat.sha256)
        op = start_build(self.ops, opened.inspection.name, ref)
        meta = gw.BuildCloudTilesMetadata()
        op.metadata.Unpack(meta)
        out: dict[str, Any] = {"operation": op.name, "done": op.done,
                               "state": common_pb2.OperationState.Name(meta.info.state),
                               "percent": meta.info.progress.percent, "stage": meta.info.progress.stage}
        if op.done and op.HasField("error"):
            out["error"] = {"code": op.error.code, "message": op.error.message}
        elif op.done:
            result = gw.CloudTiles()
            op.response.Unpack(result)
            doc = dict(self.tiles.document(result.octree.key))
            doc.pop("by_name", None)
            doc.pop("tile_prefix", None)
            out["octree"] = doc
            answer = json.dumps(out).encode()
            with self._lock:
                self._finished[(opened.inspection.name, artifact)] = answer
                self._octrees[(opened.inspection.name, artifact)] = result.octree.key
            return answer
        return json.dumps(out).encode()

    def _octree(self, opened: Opened, artifact: str) -> dict[str, Any]:
        known = self._octrees.get((opened.inspection.name, artifact))
        if known is not None:
            return self.tiles.document(known)
        ref = self.artifact(opened, artifact, scene.CLOUD_ROLES)
        size = ref.size_bytes or (self.gctx.store.stat(ref.key) or common_pb2.ArtifactRef()).size_bytes
        op = start_build(self.ops, opened.inspection.name, common_pb2.ArtifactRef(key=ref.key, size_bytes=size))
        if not op.done or op.HasField("error"):
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "TILES_NOT_READY",
                               f"the tiles of {ref.key.rsplit('/', 1)[-1]} are not built ({op.name})", SERVICE,
                               {"operation": op.name})
        result = gw.CloudTiles()
        op.response.Unpack(result)
        with self._lock:
            self._octrees[(opened.inspection.name, artifact)] = result.octree.key
        return self.tiles.document(result.octree.key)

    def node(self, tenant: str, name: str, artifact: str, node: str) -> bytes:
        opened = self.open(tenant, name)
        doc = self._octree(opened, artifact)
        if node not in doc["by_name"]:
            raise not_found("tile", node, service=SERVICE)
        return self.tiles.tile_bytes(doc, node)

    def pick(self, tenant: str, name: str, artifact: str, body: dict[str, Any]) -> dict[str, Any]:
        """Cylindrical pick on the cloud: body {origin, direction, radius_px, radians_per_px} or {radius_m}."""
        opened = self.open(tenant, name)
        ray = _ray(body)
        r0, slope = _radius(body)
        doc = self._octree(opened, artifact)
        found, read = self.tiles.pick(doc, ray, r0=r0, slope=slope)
        return {"hit": _pick_json(found), "nodes_read": read}

    # -- photos -----------------------------------------------------------------------------------------------
    def photos(self, tenant: str, name: str, point: list[float], normal: list[float] | None, cloud: str,
               limit: int) -> dict[str, Any]:
        """The photos that see a point, best first (GSD / cos(angle)), occlusion checked on the cloud."""
        opened = self.open(tenant, name)
        views = scene.camera_views(self.gctx, opened.inv)
        doc = self._octree(opened, cloud) if cloud else None
        p = np.asarray(point, float)
        n = None if normal is None else np.asarray(normal, float) / max(np.linalg.norm(normal), 1e-12)
        oriented = n is not None
        if n is None and doc is not None:
            # No normal from the pick (too few points under the cursor): the local plane of the cloud around
            # the point, unoriented, so the angle is measured to whichever side the photo is on.
            plane = fit_plane(self.tiles.neighbours(doc, p, NORMAL_RADIUS_M))
            n = None if plane is None else plane[1]

        def visible(cam: cameras.CameraView, target: np.ndarray) -> bool:
            if doc is None:
                return True
            to = target - cam.centre
            dist = float(np.linalg.norm(to))
            slope = VISIBILITY_PX / cam.fx
            hit, _ = self.tiles.pick(doc, Ray.of(cam.centre, to), r0=0.0, slope=slope, t_max=dist + 0.05)
            return hit is None or hit.depth_m >= dist - max(0.02, 6 * slope * dist)

        hits = cameras.photos_seeing(p, views, normal=n, oriented=oriented, visible=visible, limit=limit)
        images = {r.key: scene.rel(opened.inspection.name, r) for r in opened.inv.all("image")}
        order = [c.image_id for c in views]
        return {"point": point, "occlusion_checked": doc is not None, "photos": [
            {"image_id": h.camera.image_id, "artifact": images.get(h.camera.image_key, ""), "u": h.u, "v": h.v,
             "centre": h.camera.centre.tolist(),
             "width": h.camera.width, "height": h.camera.height, "distance_m": h.distance_m, "gsd_m": h.gsd_m,
             "angle_deg": h.angle_deg, "footprint_m": h.score, "resolution_class": h.classes()[0],
             "orientation_class": h.classes()[1], "sequence": order.index(h.camera.image_id)}
            for h in hits], "sequence": order}

    def photo_ray(self, tenant: str, name: str, image_id: str, u: float, v: float) -> dict[str, Any]:
        """A pixel of a photo through its camera model onto the mesh (reconstructed, else the twin's)."""
        opened = self.open(tenant, name)
        cam = next((c for c in scene.camera_views(self.gctx, opened.inv) if c.image_id == image_id), None)
        if cam is None:
            raise not_found("photo", image_id, service=SERVICE)
        if not (0 <= u < cam.width and 0 <= v < cam.height):
            raise bad_field("u", f"the pixel must lie in the {cam.width} x {cam.height} image", service=SERVICE)
        ray = cam.ray(u, v)
        surface = opened.inv.first(*SURFACE_ROLES)
        if surface is None:
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "NO_MESH",
                               "no reconstructed or twin mesh to cast the photo ray onto", SERVICE)
        v0, v1, v2 = self._triangles(surface.key)
        hit = ray_triangles(ray, v0, v1, v2)
        out: dict[str, Any] = {"image_id": image_id, "u": u, "v": v, "surface": surface.role,
                               "ray": {"origin": ray.origin.tolist(), "direction": ray.direction.tolist()}}
        out["hit"] = None if hit is None else {"position": ray.at(hit[0]).tolist(), "depth_m": hit[0],
                                               "triangle": hit[1]}
        return out

    def _triangles(self, key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        with self._lock:
            if key in self._meshes:
                self._meshes.move_to_end(key)
                return self._meshes[key]
        ply = plyio.read_ply(self.gctx.store.get_bytes(key))
        pts = plyio.vertex_columns(ply["vertex"], "x", "y", "z")
        face = ply.get("face")
        if pts is None or face is None:
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "MESH_UNREADABLE", f"{key} is no mesh", SERVICE)
        idx = face[next(n for n in (face.dtype.names or ()) if n.startswith("vertex_ind"))].astype(np.int64)
        tri = (pts[idx[:, 0]].astype(float), pts[idx[:, 1]].astype(float), pts[idx[:, 2]].astype(float))
        with self._lock:
            self._meshes[key] = tri
            while len(self._meshes) > 2:
                self._meshes.popitem(last=False)
        return tri


def _vec(body: dict[str, Any], field: str) -> list[float]:
    value = body.get(field)
    if not isinstance(value, list) or len(value) != 3 or not all(isinstance(x, int | float) for x in value) \
            or not np.isfinite(value).all():
        raise bad_field(field, "must be three finite numbers (local ENU metres)", service=SERVICE)
    return [float(x) for x in value]


def _ray(body: dict[str, Any]) -> Ray:
    origin, direction = _vec(body, "origin"), _vec(body, "direction")
    try:
        return Ray.of(origin, direction)
    except ValueError as exc:
        raise bad_field("direction", str(exc), service=SERVICE) from None


def _radius(body: dict[str, Any]) -> tuple[float, float]:
    """(r0 metres, slope m/m): a cylinder of radius_m, or radius_px screen pixels of radians_per_px each."""
    if "radius_m" in body:
        r = body["radius_m"]
        if not isinstance(r, int | float) or not 0 < r <= 10:
            raise bad_field("radius_m", "must be in (0, 10] metres", service=SERVICE)
        return float(r), 0.0
    px, per = body.get("radius_px", 4), body.get("radians_per_px")
    if not isinstance(px, int | float) or not 0 < px <= 64:
        raise bad_field("radius_px", "must be in (0, 64] pixels", service=SERVICE)
    if not isinstance(per, int | float) or not 0 < per < 0.1:
        raise bad_field("radians_per_px", "must be the view's angle per pixel, in (0, 0.1) radians", service=SERVICE)
    return 0.0, float(px) * float(per)


def _pick_json(found: Pick | None) -> dict[str, Any] | None:
    if found is None:
        return None
    return {"position": found.position.tolist(), "normal": None if found.normal is None else found.normal.tolist(),
            "depth_m": found.depth_m, "support": found.support, "method": found.method}
