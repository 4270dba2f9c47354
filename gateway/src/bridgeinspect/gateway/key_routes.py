"""HTTP routes of a tenant's API keys: issue a new one (rotation), list them, revoke one.

The tenant's own key or the admin key may manage a tenant's keys; another tenant's key gets 404 as on every
tenant route. A new key is valid beside the old ones until they are revoked, so a client switches over
without downtime: issue, deploy the new key, revoke the old. Keys have no gRPC twin: like tenant creation
they are administration, not inspection work.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from fastapi import APIRouter, Body, Request, Response, Security

from bridgeinspect.core.errors import not_found
from bridgeinspect.gateway.http_routes import API_KEY, BEARER
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.tenancy import SERVICE, api_key_of


def _time(seconds: object) -> str | None:
    if not isinstance(seconds, int | float):
        return None
    return datetime.fromtimestamp(seconds, UTC).isoformat().replace("+00:00", "Z")


def _view(doc: dict[str, Any]) -> dict[str, Any]:
    out = {"name": "", "key_id": doc["key_id"], "label": doc.get("label", ""), "create_time": _time(doc["created"]),
           "active": doc.get("revoked") is None}
    if doc.get("revoked") is not None:
        out["revoke_time"] = _time(doc["revoked"])
    if "api_key" in doc:
        out["api_key"] = doc["api_key"]
    return out


def key_router(gctx: GatewayContext) -> APIRouter:
    r = APIRouter(prefix="/v1/tenants/{tenant}/apiKeys", tags=["api keys"])

    def manager(request: Request, tenant: str) -> bool:
        """True for the admin key; the tenant's own key passes as False; any other key is 401 or 404."""
        headers = {k.lower(): v for k, v in request.headers.items()}
        if gctx.tenancy.is_admin(api_key_of(headers)):
            return True
        if gctx.tenancy.admit_headers(headers) != tenant:
            raise not_found("tenant", f"tenants/{tenant}", service=SERVICE)
        return False

    def named(tenant: str, doc: dict[str, Any]) -> dict[str, Any]:
        view = _view(doc)
        view["name"] = f"tenants/{tenant}/apiKeys/{view['key_id']}"
        return view

    @r.post("", status_code=201)
    def create_api_key(request: Request, tenant: str, body: dict[str, Any] = Body(default={}),
                       _key: str | None = Security(API_KEY), _bearer: object = Security(BEARER)) -> dict[str, Any]:
        """A new key (returned once, in `api_key`), valid beside the tenant's other keys until revoked."""
        manager(request, tenant)
        return named(tenant, gctx.tenancy.create_key(tenant, str(body.get("label", ""))[:200]))

    @r.get("")
    def list_api_keys(request: Request, tenant: str, _key: str | None = Security(API_KEY),
                      _bearer: object = Security(BEARER)) -> dict[str, Any]:
        """The tenant's keys, active and revoked (ids and times; never a key or its digest)."""
        manager(request, tenant)
        return {"api_keys": [named(tenant, d) for d in gctx.tenancy.list_keys(tenant)]}

    @r.delete("/{key_id}", status_code=204)
    def revoke_api_key(request: Request, tenant: str, key_id: str, _key: str | None = Security(API_KEY),
                       _bearer: object = Security(BEARER)) -> Response:
        """Revoke a key; the tenant's last active key may be revoked only with the admin key."""
        admin = manager(request, tenant)
        gctx.tenancy.revoke_key(tenant, key_id, allow_last=admin)
        return Response(status_code=204)

    return r
