"""The artifact index of an inspection: what ListArtifacts pages through without listing the object store.

An artifact enters the index only once it is complete: an upload when its final object is composed and
verified, a stage's outputs when its operation has SUCCEEDED (everything under the operation's prefix), a tile
build's octree when it is written. A failed operation's prefix is deleted before it reports failure, so it is
never indexed; deleting an inspection deletes its index with it.

Layout, under `{inspection}/_index/`:
* `journal/{time}-{uuid}.json`: one immutable entry per write (an upload, a stage), so concurrent writers never
  contend;
* `manifest.json`: the journal folded up to some point; readers fold the journal into it once it grows past
  COMPACT_AT entries, with a conditional write (If-Match on the manifest's ETag), then delete what they folded.

A reader lists the journal, reads each entry, and only then reads the manifest: an entry folded and deleted by
a concurrent reader after the listing is in the manifest read after it (its fold was stored before its
delete). A crash between a write and its entry loses the entry, never lists an incomplete object: the stage's
or the commit's retry records it again (entries are keyed by object key, so repeats are harmless).
A missing manifest (an inspection from before the index) is rebuilt from the store's listing.
"""

from __future__ import annotations

import json
import time
import uuid
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore
from bridgeinspect.gateway import conditional

INDEX = "_index/"
MANIFEST = f"{INDEX}manifest.json"
JOURNAL = f"{INDEX}journal/"
COMPACT_AT = 4  # journal entries a reader tolerates before folding them (each is one more GET per list)
_READ_THREADS = 8

# Objects below an inspection that are not artifacts: resource documents, upload chunks and staging, viewer
# tiles (listed through their octree.json), the run event log, and this index.
HIDDEN = ("/uploads/", "/_resource.json", "/staging/", "/viewer-tiles/", "/_events/", f"/{INDEX}")

Entry = tuple[str, int, str, str]  # sha256, size in bytes, media type, role


def visible(key: str, inspection: str) -> bool:
    """Whether an object key below `inspection` is an artifact this API lists."""
    rest = key[len(inspection):]
    return not any(h in rest for h in HIDDEN)


def _entry(ref: common_pb2.ArtifactRef) -> Entry:
    return (ref.sha256, int(ref.size_bytes), ref.media_type, ref.role)


def to_ref(store: ArtifactStore, key: str, entry: Entry) -> common_pb2.ArtifactRef:
    sha, size, media_type, role = entry
    return common_pb2.ArtifactRef(bucket=store.bucket, key=key, sha256=sha, size_bytes=size,
                                  media_type=media_type, role=role)


def create(store: ArtifactStore, inspection: str) -> None:
    """An empty index for a new inspection (before anything can be written to it)."""
    store.create_exclusive(json.dumps({"entries": {}}).encode(), f"{inspection}/{MANIFEST}")


def record(store: ArtifactStore, inspection: str, refs: Iterable[common_pb2.ArtifactRef]) -> int:
    """Add complete objects to the index (one journal entry); returns how many were visible artifacts."""
    entries = {r.key: _entry(r) for r in refs if r.key.startswith(f"{inspection}/") and visible(r.key, inspection)}
    if entries:
        name = f"{time.time_ns():020d}-{uuid.uuid4().hex[:12]}.json"
        store.put_bytes(json.dumps({"entries": entries}).encode(), f"{inspection}/{JOURNAL}{name}",
                        media_type="application/json")
    return len(entries)


def listed_refs(store: ArtifactStore, prefix: str) -> list[common_pb2.ArtifactRef]:
    """Every object under a prefix with its write-time SHA-256, role and type, from one listing (MinIO returns
    user metadata in listings, so no per-object HEAD)."""
    out = []
    for obj in store.client.list_objects(store.bucket, prefix=prefix, recursive=True, include_user_meta=True):
        meta = {k.lower(): v for k, v in (obj.metadata or {}).items()}
        out.append(common_pb2.ArtifactRef(
            bucket=store.bucket, key=obj.object_name or "", sha256=meta.get("x-amz-meta-sha256", ""),
            size_bytes=int(obj.size or 0), media_type=meta.get("content-type", "application/octet-stream"),
            role=meta.get("x-amz-meta-role", "")))
    return out


def record_prefix(store: ArtifactStore, inspection: str, prefix: str) -> int:
    """Index everything a finished operation wrote under its prefix; returns how many artifacts."""
    return record(store, inspection, listed_refs(store, prefix))


def _entries_of(doc: object) -> dict[str, Entry]:
    items = doc.get("entries", {}) if isinstance(doc, dict) else {}
    return {k: (str(v[0]), int(v[1]), str(v[2]), str(v[3])) for k, v in items.items()}


def _journal(store: ArtifactStore, inspection: str) -> list[tuple[str, dict[str, Entry]]]:
    keys = sorted(store.list(f"{inspection}/{JOURNAL}"))

    def read(key: str) -> tuple[str, dict[str, Entry]] | None:
        try:
            doc = store.get_json(key)
        except ArtifactNotFound:
            return None  # folded into the manifest by another reader since the listing
        return key, _entries_of(doc)

    if len(keys) <= COMPACT_AT:
        found = [read(k) for k in keys]
    else:
        with ThreadPoolExecutor(min(_READ_THREADS, len(keys)), thread_name_prefix="index") as pool:
            found = list(pool.map(read, keys))
    return [f for f in found if f is not None]


def _rebuild(store: ArtifactStore, inspection: str) -> dict[str, Entry]:
    """The index of an inspection from before the index: its visible objects as listed now."""
    entries = {r.key: _entry(r) for r in listed_refs(store, f"{inspection}/") if visible(r.key, inspection)}
    store.create_exclusive(json.dumps({"entries": entries}).encode(), f"{inspection}/{MANIFEST}")
    return entries


def entries(store: ArtifactStore, inspection: str) -> dict[str, Entry]:
    """Every indexed artifact of an inspection by object key (journal read first, then the manifest)."""
    journal = _journal(store, inspection)
    manifest = conditional.read_json(store, f"{inspection}/{MANIFEST}")
    if manifest is None:
        base, etag = _rebuild(store, inspection), ""
    else:
        base, etag = _entries_of(manifest[0]), manifest[1]
    merged = dict(base)
    for _, part in journal:
        merged.update(part)
    if etag and len(journal) >= COMPACT_AT and conditional.replace_if(
            store, f"{inspection}/{MANIFEST}", {"entries": merged}, etag):
        for key, _ in journal:
            store.delete(key)
    return merged
