"""Tenants (agencies) and their API keys; every request is scoped to exactly one tenant.

Keys are random 256-bit tokens stored only as HMAC-SHA256 digests under a server secret (settings
`api_key_secret`), so neither the bucket nor a backup of it lets anyone test guessed keys offline. A slow
KDF (scrypt, Argon2) buys nothing for keys of that entropy and would cost tens of milliseconds of CPU on every
uncached request, which turns authentication into a denial-of-service lever. The digest of a presented key
is compared with the stored one in constant time.

A tenant has any number of keys: a new one is valid beside the old ones (rotation) until the old one is
revoked. A resource name outside the caller's tenant is answered as NOT_FOUND, never FORBIDDEN, so a key
cannot even learn that another tenant's bridge exists.
"""

from __future__ import annotations

import hashlib
import hmac
import logging
import secrets
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import grpc

from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.names import parse_name, valid_id
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore

log = logging.getLogger(__name__)
SERVICE = "gateway"
KEY_PREFIX = "bik_"
_TENANTS = "_gateway/tenants/"
_KEYS = "_gateway/api-keys/"
# Per tenant, one document per key ever issued (key id, digest, created, revoked): what rotation lists.
_TENANT_KEYS = "_gateway/tenant-keys/"
_SECRET = "_gateway/api-key-secret"


def unauthenticated(message: str = "a valid API key is required (header x-api-key)") -> ServiceError:
    return ServiceError(grpc.StatusCode.UNAUTHENTICATED, "API_KEY_INVALID", message, SERVICE)


def _legacy_digest(key: str) -> str:
    """The plain SHA-256 digest that keys were stored under before the HMAC (migrated on first use)."""
    return hashlib.sha256(key.encode()).hexdigest()


def api_key_of(headers: Mapping[str, str]) -> str:
    """The API key of a request: "x-api-key", else "authorization: Bearer ..." (keys lower-case)."""
    if headers.get("x-api-key"):
        return str(headers["x-api-key"]).strip()
    auth = str(headers.get("authorization", ""))
    return auth[7:].strip() if auth.lower().startswith("bearer ") else ""


class Tenancy:
    """Creates tenants, issues, lists and revokes their API keys, and resolves keys to tenant ids.

    Resolved keys are remembered for KEY_CACHE_S seconds, so the gRPC gate and the handler behind it (and a
    burst of calls) cost one object-store read; a revoked key stops working at once on the replica that
    revoked it and within that time on the others. `admit`, when given, is charged once per admitted request
    (the per-tenant rate limit).
    """

    KEY_CACHE_S = 5.0

    def __init__(self, store: ArtifactStore, admin_key: str, secret: str = "",
                 admit: Callable[[str], None] | None = None) -> None:
        self.store = store
        self.admin_key = admin_key
        self._secret = secret.encode()
        self._admit = admit
        self._known: dict[str, tuple[str, float]] = {}
        self._lock = threading.Lock()

    def _secret_bytes(self) -> bytes:
        """The configured secret, else one made once per bucket (as safe as the bucket; configure one)."""
        if not self._secret:
            made = secrets.token_hex(32).encode()
            if self.store.create_exclusive(made, _SECRET, media_type="text/plain"):
                log.warning("no api_key_secret configured: API keys are HMAC'd with a secret kept in the bucket")
            self._secret = self.store.get_bytes(_SECRET).strip()
        return self._secret

    def digest(self, key: str) -> str:
        """HMAC-SHA256 of a key under the server secret (hex): the only form a key is stored in."""
        return hmac.new(self._secret_bytes(), key.encode(), hashlib.sha256).hexdigest()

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
        self.store.put_json({"tenant": tenant_id, "display_name": display_name or tenant_id,
                             "created": time.time()}, f"{_TENANTS}{tenant_id}.json")
        issued = self._issue(tenant_id, "first key")
        return {"name": f"tenants/{tenant_id}", "tenant_id": tenant_id, "api_key": issued["api_key"],
                "key_id": issued["key_id"]}

    def _store_key(self, tenant_id: str, digest: str, label: str, created: float) -> str:
        key_id = "k" + secrets.token_hex(6)
        self.store.put_json({"tenant": tenant_id, "key_id": key_id, "digest": digest, "created": created},
                            f"{_KEYS}{digest}.json")
        self.store.put_json({"key_id": key_id, "digest": digest, "created": created, "label": label[:200],
                             "revoked": None}, f"{_TENANT_KEYS}{tenant_id}/{key_id}.json")
        return key_id

    def _issue(self, tenant_id: str, label: str) -> dict[str, Any]:
        key = f"{KEY_PREFIX}{secrets.token_urlsafe(32)}"
        created = time.time()
        key_id = self._store_key(tenant_id, self.digest(key), label, created)
        return {"key_id": key_id, "api_key": key, "label": label[:200], "created": created}

    def _require_tenant(self, tenant_id: str) -> None:
        if not valid_id(tenant_id) or not self.store.exists(f"{_TENANTS}{tenant_id}.json"):
            raise not_found("tenant", f"tenants/{tenant_id}", service=SERVICE)

    def create_key(self, tenant_id: str, label: str = "") -> dict[str, Any]:
        """A new key of the tenant, valid beside its others until revoked; the clear key is returned once."""
        self._require_tenant(tenant_id)
        return self._issue(tenant_id, label)

    def list_keys(self, tenant_id: str) -> list[dict[str, Any]]:
        """The tenant's keys ever issued (ids, labels, times, whether revoked), oldest first; never a digest."""
        self._require_tenant(tenant_id)
        out = []
        for key in self.store.list(f"{_TENANT_KEYS}{tenant_id}/"):
            try:
                doc = self.store.get_json(key)
            except ArtifactNotFound:
                continue
            if isinstance(doc, dict):
                out.append({"key_id": doc.get("key_id", ""), "label": doc.get("label", ""),
                            "created": doc.get("created"), "revoked": doc.get("revoked"),
                            "active": doc.get("revoked") is None})
        return sorted(out, key=lambda d: d["created"] or 0)

    def revoke_key(self, tenant_id: str, key_id: str, *, allow_last: bool = False) -> None:
        """Revoke one key: it stops authenticating at once here, within KEY_CACHE_S on other replicas.

        The tenant's last active key is kept unless `allow_last` (the admin), so a tenant cannot lock itself
        out by mistake.
        """
        self._require_tenant(tenant_id)
        index = f"{_TENANT_KEYS}{tenant_id}/{key_id}.json"
        try:
            doc = self.store.get_json(index) if valid_id(key_id) else None
        except ArtifactNotFound:
            doc = None
        if not isinstance(doc, dict):
            raise not_found("api key", f"tenants/{tenant_id}/apiKeys/{key_id}", service=SERVICE)
        if doc.get("revoked") is None:
            active = [k for k in self.list_keys(tenant_id) if k["active"]]
            if not allow_last and len(active) <= 1:
                raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "LAST_API_KEY",
                                   f"{key_id} is the tenant's last active key; create another first", SERVICE,
                                   {"key_id": key_id})
            doc["revoked"] = time.time()
            self.store.put_json(doc, index)
        digest = str(doc.get("digest", ""))
        self.store.delete(f"{_KEYS}{digest}.json")
        with self._lock:
            self._known.pop(digest, None)

    def authenticate(self, key: str | None) -> str:
        """Tenant id of an API key; UNAUTHENTICATED when missing, unknown or revoked."""
        if not key:
            raise unauthenticated()
        if not key.startswith(KEY_PREFIX) or len(key) > 200:
            raise unauthenticated("the API key is not valid")
        digest = self.digest(key)
        now = time.monotonic()
        with self._lock:
            known = self._known.get(digest)
        if known is not None and known[1] > now:
            return known[0]
        record = self._record(key, digest)
        if not isinstance(record, dict) or "tenant" not in record:
            raise unauthenticated("the API key is not valid")
        if not hmac.compare_digest(str(record.get("digest", "")).encode(), digest.encode()):
            raise unauthenticated("the API key is not valid")
        tenant = str(record["tenant"])
        with self._lock:
            if len(self._known) > 10_000:
                self._known.clear()
            self._known[digest] = (tenant, now + self.KEY_CACHE_S)
        return tenant

    def _record(self, key: str, digest: str) -> object:
        """The key's record; a key stored under the old plain SHA-256 is moved to its HMAC on first use."""
        try:
            return self.store.get_json(f"{_KEYS}{digest}.json")
        except ArtifactNotFound:
            pass
        legacy = f"{_KEYS}{_legacy_digest(key)}.json"
        try:
            old = self.store.get_json(legacy)
        except ArtifactNotFound:
            return None
        if not isinstance(old, dict) or "tenant" not in old:
            return None
        tenant = str(old["tenant"])
        self._store_key(tenant, digest, "migrated from SHA-256", float(old.get("created") or time.time()))
        self.store.delete(legacy)
        log.info("API key migrated to HMAC", extra={"fields": {"tenant": tenant}})
        return self.store.get_json(f"{_KEYS}{digest}.json")

    def authenticate_headers(self, headers: Mapping[str, str]) -> str:
        """Tenant id of a request's API key (gRPC metadata or HTTP headers, keys lower-case)."""
        return self.authenticate(api_key_of(headers))

    def admit_headers(self, headers: Mapping[str, str]) -> str:
        """authenticate_headers, then one unit of the tenant's rate limit (RESOURCE_EXHAUSTED past it)."""
        tenant = self.authenticate_headers(headers)
        if self._admit is not None:
            self._admit(tenant)
        return tenant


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
