"""The index of uploads still receiving chunks: a tenant's declared bytes in flight, and what the sweeper visits.

One small document per open upload at `_gateway/open-uploads/{upload name}.json`, written when the upload is
created and removed when it is committed, fails, expires or its inspection is deleted. Keyed by the upload's
resource name, so a tenant's entries share a prefix (the in-flight sum lists only them) and deleting an
inspection drops its entries with one prefix delete. The documents live in the object store like every other
piece of gateway state, so every replica sees the same index.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

INDEX = "_gateway/open-uploads/"


@dataclass(frozen=True)
class OpenUpload:
    """An index entry: the upload, its declared size and when it expires (Unix seconds)."""

    upload: str
    size_bytes: int
    expire_s: int


def _key(upload_name: str) -> str:
    return f"{INDEX}{upload_name}.json"


def add(store: ArtifactStore, upload: gw.Upload) -> None:
    store.put_json({"upload": upload.name, "size_bytes": upload.size_bytes, "expire_s": upload.expire_time.seconds},
                   _key(upload.name), role="open_upload")


def remove(store: ArtifactStore, upload_name: str) -> None:
    store.delete(_key(upload_name))


def remove_under(store: ArtifactStore, prefix: str) -> int:
    """Drop the entries of every upload below a resource prefix (a deleted bridge or inspection)."""
    return store.delete_prefix(f"{INDEX}{prefix.rstrip('/')}/")


def entries(store: ArtifactStore, prefix: str = "") -> Iterator[OpenUpload]:
    """The index entries below `prefix` (a resource-name prefix such as "tenants/t/"), in key order."""
    for key in store.list(f"{INDEX}{prefix}"):
        try:
            doc = store.get_json(key)
        except ArtifactNotFound:  # removed between list and read
            continue
        if isinstance(doc, dict):
            yield OpenUpload(str(doc.get("upload", "")), int(doc.get("size_bytes", 0)), int(doc.get("expire_s", 0)))


def in_flight(store: ArtifactStore, tenant: str, *, now_s: float | None = None) -> tuple[int, int]:
    """(count, declared bytes) of the tenant's uploads that are still receiving and not yet expired."""
    now_s = time.time() if now_s is None else now_s
    live = [e.size_bytes for e in entries(store, f"tenants/{tenant}/") if e.expire_s > now_s]
    return len(live), sum(live)


def bytes_in_flight(store: ArtifactStore, tenant: str, *, now_s: float | None = None) -> int:
    """Declared bytes of the tenant's uploads that are still receiving and not yet expired."""
    return in_flight(store, tenant, now_s=now_s)[1]
