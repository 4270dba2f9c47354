"""Compare-and-swap on one object of the store (S3 conditional writes): read with its ETag, replace only if
the ETag is unchanged. The shared documents several gateway replicas update (an inspection's artifact manifest,
a tenant's storage usage) are written this way, so no update is lost to a concurrent one."""

from __future__ import annotations

import json
import random
import time
from collections.abc import Callable

from minio.error import S3Error

from bridgeinspect.core.storage import ArtifactStore

_MISSING = {"NoSuchKey", "NoSuchObject"}
_LOST_RACE = {"PreconditionFailed", "ConditionalRequestConflict", "NoSuchKey"}


def read_json(store: ArtifactStore, key: str) -> tuple[dict, str] | None:
    """A JSON object and its ETag, or None when the key does not exist."""
    try:
        resp = store.client.get_object(store.bucket, key)
    except S3Error as exc:
        if exc.code in _MISSING:
            return None
        raise
    try:
        etag = str(resp.headers.get("ETag", ""))
        doc = json.loads(resp.data)
    finally:
        resp.close()
        resp.release_conn()
    return doc, etag


def replace_if(store: ArtifactStore, key: str, doc: dict, etag: str) -> bool:
    """Write `doc` to `key` only if its ETag is still `etag` (If-Match); False when another writer won."""
    try:
        store.client._execute("PUT", store.bucket, key, body=json.dumps(doc).encode(),
                              headers={"If-Match": etag, "Content-Type": "application/json"})
    except S3Error as exc:
        if exc.code in _LOST_RACE:
            return False
        raise
    return True


def update_json(store: ArtifactStore, key: str, change: Callable[[dict], None], *,
                initial: Callable[[], dict], attempts: int = 60) -> dict:
    """Apply `change` to the JSON object at `key` until a write of it wins (jittered backoff between tries);
    a missing object starts from `initial()` (written only if still absent). Returns what was stored."""
    for attempt in range(attempts):
        got = read_json(store, key)
        if got is None:
            doc = initial()
            change(doc)
            if store.create_exclusive(json.dumps(doc).encode(), key):
                return doc
        else:
            doc, etag = got
            change(doc)
            if replace_if(store, key, doc, etag):
                return doc
        time.sleep(random.uniform(0, min(1.0, 0.01 * 2 ** attempt)))  # noqa: S311 - jitter, not security
    raise TimeoutError(f"{key}: {attempts} conditional writes lost to concurrent ones")
