"""Tenants (agencies) and their API keys; every request is scoped to exactly one tenant.

Keys are stored only as SHA-256 digests. A resource name outside the caller's tenant is answered as
NOT_FOUND, never FORBIDDEN, so a key cannot even learn that another tenant's bridge exists.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
import threading
import time
from collections.abc import Mapping

import grpc

from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.names import parse_name, valid_id
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore

SERVICE = "gateway"
KEY_PREFIX = "bik_"
_TENANTS = "_gateway/tenants/"
_KEYS = "_gateway/api-keys/"


def unauthenticated(message: str = "a valid API key is required (header x-api-key)") -> ServiceError:
    return ServiceError(grpc.StatusCode.UNAUTHENTICATED, "API_KEY_INVALID", message, SERVICE)


def _digest(key: str) -> str:
    return hashlib.sha256(key.encode()).hexdigest()


def api_key_of(headers: Mapping[str, str]) -> str:
    """The API key of a request: "x-api-key", else "authorization: Bearer ..." (keys lower-case)."""
    if headers.get("x-api-key"):
        return str(headers["x-api-key"]).strip()
    auth = str(headers.get("authorization", ""))
    return auth[7:].strip() if auth.lower().startswith("bearer ") else ""


class Tenancy:
    """Creates tenants and resolves API keys to tenant ids.

    Resolved keys are remembered for KEY_CACHE_S seconds, so the gRPC gate and the handler behind it (and a
    burst of calls) cost one object-store read; a deleted key stops working within that time.
    """

    KEY_CACHE_S = 5.0

    def __init__(self, store: ArtifactStore, admin_key: str) -> None:
        self.store = store
        self.admin_key = admin_key
        self._known: dict[str, tuple[str, float]] = {}
        self._lock = threading.Lock()

    def is_admin(self, key: str) -> bool:
        return bool(self.admin_key) and hmac.compare_digest(key.encode(), self.admin_key.encode())

    def create_tenant(self, tenant_id: str, display_name: str = "") -> dict[str, str]:
        """Create a tenant and its first API key; the key is returned once and never stored in clear."""
        if not valid_id(tenant_id):
            raise bad_field("tenant_id", "must be 1-63 characters of [a-z0-9-], starting with a letter",
                            service=SERVICE)
        if self.store.exists(f"{_TENANTS}{tenant_id}.json"):
            raise ServiceError(grpc.StatusCode.ALREADY_EXISTS, "TENANT_EXISTS", f"tenant {tenant_id!r} exists",
                               SERVICE)
        key = f"{KEY_PREFIX}{secrets.token_urlsafe(32)}"
        self.store.put_json({"tenant": tenant_id, "created": time.time()}, f"{_KEYS}{_digest(key)}.json")
        self.store.put_json({"tenant": tenant_id, "display_name": display_name or tenant_id,
                             "created": time.time()}, f"{_TENANTS}{tenant_id}.json")
        return {"name": f"tenants/{tenant_id}", "tenant_id": tenant_id, "api_key": key}

    def create_key(self, tenant_id: str) -> str:
        if not self.store.exists(f"{_TENANTS}{tenant_id}.json"):
            raise not_found("tenant", f"tenants/{tenant_id}", service=SERVICE)
        key = f"{KEY_PREFIX}{secrets.token_urlsafe(32)}"
        self.store.put_json({"tenant": tenant_id, "created": time.time()}, f"{_KEYS}{_digest(key)}.json")
        return key

    def authenticate(self, key: str | None) -> str:
        """Tenant id of an API key; UNAUTHENTICATED when missing or unknown."""
        if not key:
            raise unauthenticated()
        if not key.startswith(KEY_PREFIX) or len(key) > 200:
            raise unauthenticated("the API key is not valid")
        digest = _digest(key)
        now = time.monotonic()
        with self._lock:
            known = self._known.get(digest)
        if known is not None and known[1] > now:
            return known[0]
        try:
            record = self.store.get_json(f"{_KEYS}{digest}.json")
        except ArtifactNotFound:
            raise unauthenticated("the API key is not valid") from None
        if not isinstance(record, dict) or "tenant" not in record:
            raise unauthenticated("the API key is not valid")
        tenant = str(record["tenant"])
        with self._lock:
            if len(self._known) > 10_000:
                self._known.clear()
            self._known[digest] = (tenant, now + self.KEY_CACHE_S)
        return tenant

    def authenticate_headers(self, headers: Mapping[str, str]) -> str:
        """Tenant id of a request's API key (gRPC metadata or HTTP headers, keys lower-case)."""
        return self.authenticate(api_key_of(headers))


# The collections of each resource kind's name pattern (gateway.proto's resource definitions).
_INSPECTION = ("tenants", "bridges", "inspections")
PATTERNS: dict[str, tuple[str, ...]] = {
    "tenant": ("tenants",),
    "bridge": ("tenants", "bridges"),
    "inspection": _INSPECTION,
    "upload": (*_INSPECTION, "uploads"),
    "run": (*_INSPECTION, "runs"),
    "artifact": (*_INSPECTION, "artifacts"),
}


def require_in_tenant(tenant: str, name: str, *, what: str, field: str = "name") -> None:
    """Check `name` against its kind's AIP-122 grammar, then NOT_FOUND unless it lies in the caller's tenant.

    The grammar is checked first and for every caller alike, so a malformed name ("..", a 300-character
    segment) is refused as INVALID_ARGUMENT before it reaches storage, and the answer says nothing about other
    tenants. Artifact ids are checked by the artifacts module (they are not AIP-122 ids).
    """
    if not name:
        raise bad_field(field, "is required", service=SERVICE)
    try:
        parse_name(name, PATTERNS[what], free_last=what == "artifact")
    except ValueError as exc:
        raise bad_field(field, str(exc), service=SERVICE) from None
    if name.split("/", 2)[1] != tenant:
        raise not_found(what, name, service=SERVICE)
