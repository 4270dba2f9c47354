"""HTTP routes of the web viewer (issue #20): scene and layers, cloud tiles and picks, photos, files, timeline.

Every route takes the `Tenant` dependency (the caller's API key) and resolves the inspection or bridge in its
tenant first, so another tenant's key gets 404 for all of them, as everywhere else. Binary payloads (tiles,
meshes, photos) pass through the gateway, so the page needs nothing but the gateway.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Body, Path, Query, Response
from starlette.concurrency import run_in_threadpool

from bridgeinspect.core.errors import bad_field
from bridgeinspect.gateway import timeline
from bridgeinspect.gateway.http_routes import INSPECTION, Tenant, insp_name
from bridgeinspect.gateway.tenancy import SERVICE
from bridgeinspect.gateway.viewer import Viewer

PRIVATE_CACHE = {"Cache-Control": "private, max-age=3600"}
NODE = r"^r[0-7]{0,20}$"


def viewer_routers(v: Viewer) -> list[APIRouter]:
    r = APIRouter(prefix=INSPECTION + "/viewer", tags=["viewer"])

    @r.get("/scene")
    def get_scene(t: Tenant, tenant: str, bridge: str, inspection: str) -> dict[str, Any]:
        """Layers with availability, the twin's elements, units and georeference."""
        return v.scene(t, insp_name(tenant, bridge, inspection))

    @r.get("/layers/{layer}")
    def get_layer(t: Tenant, tenant: str, bridge: str, inspection: str, layer: str) -> dict[str, Any]:
        return v.layer(t, insp_name(tenant, bridge, inspection), layer)

    @r.get("/report-pins")
    def report_pins(t: Tenant, tenant: str, bridge: str, inspection: str) -> dict[str, Any]:
        """The pins as the reporter receives them (BuildReportRequest.pins)."""
        return v.report_pins(t, insp_name(tenant, bridge, inspection))

    @r.get("/meshes/{artifact}")
    def get_mesh(t: Tenant, tenant: str, bridge: str, inspection: str, artifact: str) -> Response:
        data = v.mesh(t, insp_name(tenant, bridge, inspection), artifact)
        return Response(data, media_type="application/octet-stream", headers=PRIVATE_CACHE)

    @r.get("/files/{artifact}")
    def get_file(t: Tenant, tenant: str, bridge: str, inspection: str, artifact: str) -> Response:
        data, media_type = v.file(t, insp_name(tenant, bridge, inspection), artifact)
        return Response(data, media_type=media_type, headers=PRIVATE_CACHE)

    @r.post("/clouds/{artifact}:tiles")
    def build_tiles(t: Tenant, tenant: str, bridge: str, inspection: str, artifact: str) -> Response:
        """Start the cloud's tile build once (an operation of the gateway); the octree when it is done:
        {operation, done, state, percent, stage, error?, octree?}."""
        return Response(v.tiles_status(t, insp_name(tenant, bridge, inspection), artifact),
                        media_type="application/json")

    @r.get("/clouds/{artifact}/nodes/{node}")
    async def get_node(t: Tenant, tenant: str, bridge: str, inspection: str, artifact: str,
                       node: str = Path(pattern=NODE)) -> Response:
        data = await run_in_threadpool(v.node, t, insp_name(tenant, bridge, inspection), artifact, node)
        return Response(data, media_type="application/octet-stream", headers=PRIVATE_CACHE)

    @r.post("/clouds/{artifact}:pick")
    def pick(t: Tenant, tenant: str, bridge: str, inspection: str, artifact: str,
             body: dict[str, Any] = Body(...)) -> dict[str, Any]:
        """Cylindrical pick: {origin, direction, radius_px, radians_per_px} or {origin, direction, radius_m}."""
        return v.pick(t, insp_name(tenant, bridge, inspection), artifact, body)

    @r.get("/photos")
    def photos(t: Tenant, tenant: str, bridge: str, inspection: str, at: str = Query(...), normal: str = "",
               cloud: str = "", limit: int = Query(default=12, ge=1, le=100)) -> dict[str, Any]:
        """Photos that see the point `at` ("x,y,z" ENU metres), best first; `normal` "x,y,z" when known."""
        point = _triple(at, "at")
        return v.photos(t, insp_name(tenant, bridge, inspection), point, _triple(normal, "normal") if normal else None,
                        cloud, limit)

    @r.post("/photos/{image_id}:ray")
    def photo_ray(t: Tenant, tenant: str, bridge: str, inspection: str, image_id: str,
                  body: dict[str, Any] = Body(...)) -> dict[str, Any]:
        """A pixel {u, v} of a photo through the camera model onto the mesh: the 3D point it shows."""
        u, vv = body.get("u"), body.get("v")
        if not isinstance(u, int | float) or not isinstance(vv, int | float):
            raise bad_field("u", "u and v are the pixel's column and row", service=SERVICE)
        return v.photo_ray(t, insp_name(tenant, bridge, inspection), image_id, float(u), float(vv))

    b = APIRouter(prefix="/v1/tenants/{tenant}/bridges/{bridge}/viewer", tags=["viewer"])

    @b.get("/timeline")
    def get_timeline(t: Tenant, tenant: str, bridge: str) -> dict[str, Any]:
        """The bridge's inspections side by side, findings marked new, unchanged or grown."""
        return timeline.bridge_timeline(v.gctx, t, f"tenants/{tenant}/bridges/{bridge}")

    return [r, b]


def _triple(text: str, field: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(abs(x) < 1e7 for x in values):
        raise bad_field(field, "must be three comma-separated finite numbers", service=SERVICE)
    return values
