"""Tenants (agencies) and their API keys; every request is scoped to exactly one tenant.

Keys are stored only as SHA-256 digests. A resource name outside the caller's tenant is answered as
NOT_FOUND, never FORBIDDEN, so a key cannot even learn that another tenant's bridge exists.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
import time

import grpc

from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.names import valid_id
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore

SERVICE = "gateway"
KEY_PREFIX = "bik_"
_TENANTS = "_gateway/tenants/"
_KEYS = "_gateway/api-keys/"


def unauthenticated(message: str = "a valid API key is required (header x-api-key)") -> ServiceError:
    return ServiceError(grpc.StatusCode.UNAUTHENTICATED, "API_KEY_INVALID", message, SERVICE)


def _digest(key: str) -> str:
    return hashlib.sha256(key.encode()).hexdigest()


class Tenancy:
    """Creates tenants and resolves API keys to tenant ids."""

    def __init__(self, store: ArtifactStore, admin_key: str) -> None:
        self.store = store
        self.admin_key = admin_key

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
        try:
            record = self.store.get_json(f"{_KEYS}{_digest(key)}.json")
        except ArtifactNotFound:
            raise unauthenticated("the API key is not valid") from None
        return str(record["tenant"])  # type: ignore[index]


def require_in_tenant(tenant: str, name: str, *, what: str, field: str = "name") -> None:
    """NOT_FOUND unless `name` lies in the caller's tenant (same answer as a missing resource)."""
    if not name:
        raise bad_field(field, "is required", service=SERVICE)
    if not (name == f"tenants/{tenant}" or name.startswith(f"tenants/{tenant}/")):
        raise not_found(what, name, service=SERVICE)
