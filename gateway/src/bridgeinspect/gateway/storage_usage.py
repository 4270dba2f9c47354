"""Bytes each tenant stores (its committed uploads and run artifacts, as its inspections' artifact indexes list
them) and the storage quota checked before anything more is written.

The count is a document per tenant, `_gateway/usage/{tenant}.json`: the total of each of its inspections, kept
in the store so it survives a restart and is shared by every replica. A total is recomputed from the
inspection's index whenever something is indexed there (never added to, so a retry or a crash cannot count
twice), and removed when the inspection or its bridge is deleted; updates are compare-and-swap writes, so
concurrent ones are not lost. A missing document is recounted from the store, and so is one that would refuse
a request (an inspection deleted by a process that died before updating the count is then dropped).
Not counted: derived viewer tiles, run records and event logs (small, and not the tenant's data).
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterable

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.gateway import artifact_index, conditional
from bridgeinspect.gateway.limits import exhausted

USAGE = "_gateway/usage/"


def _key(tenant: str) -> str:
    return f"{USAGE}{tenant}.json"


def _tenant_of(name: str) -> str:
    return name.split("/")[1]


def inspection_bytes(store: ArtifactStore, inspection: str) -> int:
    """Bytes of everything an inspection's index lists."""
    return sum(entry[1] for entry in artifact_index.entries(store, inspection).values())


def inspections_of(store: ArtifactStore, tenant: str) -> list[str]:
    """Every inspection of the tenant, by folder (two shallow listings per bridge, none of the artifacts)."""
    out = []
    for bridge in store.list(f"tenants/{tenant}/bridges/", recursive=False):
        if bridge.endswith("/"):
            out += [i.rstrip("/") for i in store.list(f"{bridge}inspections/", recursive=False) if i.endswith("/")]
    return out


def _counted(store: ArtifactStore, tenant: str) -> dict:
    return {"inspections": {i: inspection_bytes(store, i) for i in inspections_of(store, tenant)}}


def recount(store: ArtifactStore, tenant: str) -> dict[str, int]:
    """The tenant's bytes per inspection recomputed from the store, and stored as its usage document."""
    fresh = _counted(store, tenant)

    def replace(doc: dict) -> None:
        doc["inspections"] = dict(fresh["inspections"])

    return dict(conditional.update_json(store, _key(tenant), replace, initial=dict)["inspections"])


def _totals(store: ArtifactStore, tenant: str) -> dict[str, int]:
    got = conditional.read_json(store, _key(tenant))
    if got is None:
        # Stored only if still absent, in one try: 200 uploads created at once by a tenant with no document
        # yet must not all contend to write it (the first load bench lost minutes to that).
        fresh = _counted(store, tenant)
        store.create_exclusive(json.dumps(fresh).encode(), _key(tenant))
        return dict(fresh["inspections"])
    return {k: int(v) for k, v in got[0].get("inspections", {}).items()}


def used_bytes(store: ArtifactStore, tenant: str) -> int:
    return sum(_totals(store, tenant).values())


class _Coalescer:
    """At most one usage update per tenant in flight in this process; a refresh asked for while another of the
    same inspection waits to start is dropped (that one reads the index later, so it counts both)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._tenants: dict[str, threading.Lock] = {}
        self._waiting: set[str] = set()

    def refresh(self, store: ArtifactStore, inspection: str) -> None:
        tenant = _tenant_of(inspection)
        with self._lock:
            if inspection in self._waiting:
                return
            self._waiting.add(inspection)
            lock = self._tenants.setdefault(tenant, threading.Lock())
        with lock:
            with self._lock:
                self._waiting.discard(inspection)

            def count(doc: dict) -> None:  # read after the document, so a later index entry is never missed
                doc.setdefault("inspections", {})[inspection] = inspection_bytes(store, inspection)

            conditional.update_json(store, _key(tenant), count, initial=lambda: _counted(store, tenant))


_COALESCER = _Coalescer()


def record(store: ArtifactStore, inspection: str, refs: Iterable[common_pb2.ArtifactRef]) -> int:
    """Index complete objects of an inspection (artifact_index.record) and recount its tenant's bytes there."""
    added = artifact_index.record(store, inspection, refs)
    if added:
        _COALESCER.refresh(store, inspection)
    return added


def record_prefix(store: ArtifactStore, inspection: str, prefix: str) -> int:
    """Index and count everything a finished operation wrote under its prefix."""
    return record(store, inspection, artifact_index.listed_refs(store, prefix))


def forget(store: ArtifactStore, name: str) -> None:
    """Drop a deleted inspection (or every inspection of a deleted bridge) from its tenant's count."""
    def drop(doc: dict) -> None:
        totals = doc.setdefault("inspections", {})
        for key in [k for k in totals if k == name or k.startswith(f"{name}/")]:
            del totals[key]

    tenant = _tenant_of(name)
    conditional.update_json(store, _key(tenant), drop, initial=lambda: _counted(store, tenant))


def check(store: ArtifactStore, tenant: str, limit: int, adding: int, *, what: str) -> None:
    """RESOURCE_EXHAUSTED (STORAGE_QUOTA_EXCEEDED) when the tenant's stored bytes plus `adding` would pass
    `limit` (max_tenant_storage_bytes; 0 turns the quota off). A refusal is confirmed by a recount first."""
    if limit <= 0:
        return
    used = used_bytes(store, tenant)
    if used + adding > limit or (adding == 0 and used >= limit):
        used = sum(recount(store, tenant).values())
    if used + adding > limit or (adding == 0 and used >= limit):
        raise exhausted("STORAGE_QUOTA_EXCEEDED", "max_tenant_storage_bytes", limit,
                        f"the tenant stores {used} bytes; {what} would pass the quota of {limit} bytes. Delete "
                        "inspections or ask for a larger quota", used_bytes=str(used), adding_bytes=str(adding))
