"""What an inspection holds for the viewer: its artifacts by role, and the georeference of its local frame.

Roles come from the contract, not from file names: every stage output of the inspection's runs is an
ArtifactRef with its role (newest run first, so a rerun's output wins), and committed uploads sit in the
folders CommitUpload writes (images/, clouds/, meshes/, flight-logs/). Service outputs are immutable once
written, so parsed JSON documents are cached by key and size.
"""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, TypeAlias

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore
from bridgeinspect.gateway import records
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

# A JSON artifact as json.loads returns it; each reader checks the shape it needs.
Json: TypeAlias = "dict[str, Json] | list[Json] | str | int | float | bool | None"

UPLOAD_ROLES = {"images": "image", "clouds": "point_cloud", "meshes": "mesh", "flight-logs": "flight_log"}
_JSON_CACHE_ITEMS = 64


@dataclass
class Inventory:
    """Artifacts of one inspection by role, newest first."""

    inspection: str
    by_role: dict[str, list[common_pb2.ArtifactRef]] = field(default_factory=dict)

    def add(self, ref: common_pb2.ArtifactRef) -> None:
        refs = self.by_role.setdefault(ref.role, [])
        if all(r.key != ref.key for r in refs):
            refs.append(ref)

    def first(self, *roles: str) -> common_pb2.ArtifactRef | None:
        """The newest artifact of the first role that has one."""
        for role in roles:
            if self.by_role.get(role):
                return self.by_role[role][0]
        return None

    def all(self, role: str) -> list[common_pb2.ArtifactRef]:
        return list(self.by_role.get(role, []))


def inventory(ctx: GatewayContext, inspection: str) -> Inventory:
    """The artifacts of an inspection the caller has already resolved (its name is trusted here)."""
    inv = Inventory(inspection)
    runs = [r for r in (records.load(ctx.store, gw.Run, n) for n in records.child_names(ctx.store, inspection, "runs"))
            if r is not None]
    runs.sort(key=lambda r: (r.create_time.seconds, r.create_time.nanos), reverse=True)
    for run in runs:
        for stage in run.stages:
            for ref in stage.outputs:
                if ref.key.startswith(f"{inspection}/") and ref.role:
                    inv.add(ref)
    for folder, role in UPLOAD_ROLES.items():
        for key in sorted(ctx.store.list(f"{inspection}/{folder}/")):
            inv.add(common_pb2.ArtifactRef(key=key, role=role))
    return inv


class _JsonCache:
    def __init__(self) -> None:
        self.items: OrderedDict[tuple[str, int], Json] = OrderedDict()
        self.lock = threading.Lock()

    def get(self, store: ArtifactStore, ref: common_pb2.ArtifactRef) -> Json:
        tag = (ref.key, int(ref.size_bytes))
        with self.lock:
            if tag in self.items:
                self.items.move_to_end(tag)
                return self.items[tag]
        value = json.loads(store.get_bytes(ref.key))
        with self.lock:
            self.items[tag] = value
            while len(self.items) > _JSON_CACHE_ITEMS:
                self.items.popitem(last=False)
        return value


JSON_CACHE = _JsonCache()


def read_json(ctx: GatewayContext, ref: common_pb2.ArtifactRef | None) -> Json:
    """A JSON artifact's content; None when there is no artifact or it was deleted."""
    if ref is None:
        return None
    try:
        return JSON_CACHE.get(ctx.store, ref)
    except (ArtifactNotFound, ValueError):
        return None


def read_json_object(ctx: GatewayContext, ref: common_pb2.ArtifactRef | None) -> dict[str, Any]:
    """A JSON artifact that is an object; {} when there is none, it was deleted or it holds another shape (the
    readers of its fields each tolerate a missing one)."""
    doc = read_json(ctx, ref)
    return doc if isinstance(doc, dict) else {}


def _frame_of(doc: object) -> LocalFrame | None:
    geo = doc.get("georeference") if isinstance(doc, dict) else None
    if not isinstance(geo, dict):
        return None
    try:
        return LocalFrame(float(geo["latitude_deg"]), float(geo["longitude_deg"]), float(geo.get("height_m", 0.0)))
    except (KeyError, TypeError, ValueError):
        return None


def inspection_frame(ctx: GatewayContext, inspection: gw.Inspection, inv: Inventory | None = None
                     ) -> LocalFrame | None:
    """The inspection's local ENU frame: the bridge geometry's georeference, else the twin's, else none."""
    bridge = records.load(ctx.store, gw.Bridge, inspection.name.rsplit("/inspections/", 1)[0])
    if bridge is not None and bridge.geometry.HasField("georeference") and \
            bridge.geometry.georeference.HasField("origin"):
        return LocalFrame.from_geo_point(bridge.geometry.georeference.origin)
    inv = inv or inventory(ctx, inspection.name)
    for role in ("twin_ground_truth", "cameras_ground_truth"):
        frame = _frame_of(read_json(ctx, inv.first(role)))
        if frame is not None:
            return frame
    return None
