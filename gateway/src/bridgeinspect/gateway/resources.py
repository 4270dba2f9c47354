"""Bridges and inspections of a tenant: AIP standard methods over documents in the object store.

Every function takes the caller's tenant (from its API key) and a request message of
bridgeinspect.gateway.v1, and returns the response message; the gRPC and HTTP fronts both call these.
"""

from __future__ import annotations

import hashlib
import re
import uuid
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TypeVar

import grpc
from google.protobuf import message as pb_message
from google.protobuf import timestamp_pb2
from google.protobuf.descriptor import FieldDescriptor

from bridgeinspect.core.bus import EventBus
from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.names import valid_id
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.core.validation import Violations, check_request
from bridgeinspect.gateway import artifact_index, open_uploads, records, storage_usage
from bridgeinspect.gateway.settings import GatewaySettings
from bridgeinspect.gateway.tenancy import SERVICE, Tenancy, require_in_tenant
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

MAX_LABELS = 64
LABEL_KEY = re.compile(r"^[a-z][a-z0-9_-]{0,62}$")
# Free-text limits (characters) stated in gateway.proto; any other string of a resource is at most the default.
TEXT_LIMITS = {"display_name": 200, "description": 10_000, "structure_number": 200, "road_name": 200,
               "jurisdiction": 200, "bridge_code": 200, "structure_type": 200, "inspectors": 200,
               "conditions": 2_000, "name": 2_048, "previous_inspection": 2_048}
DEFAULT_TEXT_LIMIT = 1_000
MAX_TEXT_ITEMS = 50
# The resources created by `create_document`: each has name, create_time and update_time.
D = TypeVar("D", gw.Bridge, gw.Inspection, gw.Pin)


@dataclass
class GatewayContext:
    """Collaborators of the gateway's API implementation."""

    settings: GatewaySettings
    store: ArtifactStore
    bus: EventBus | None
    tenancy: Tenancy


def now() -> timestamp_pb2.Timestamp:
    ts = timestamp_pb2.Timestamp()
    ts.GetCurrentTime()
    return ts


def new_id() -> str:
    """A generated resource id: time-ordered, lower-case, starts with a letter."""
    return "x" + uuid.uuid4().hex[:15]


def check_id(v: Violations, field: str, value: str) -> None:
    if value and not valid_id(value):
        v.add(field, "must be 1-63 characters of [a-z0-9-], starting with a letter and not ending with '-'")


def check_text(v: Violations, field: str, msg: pb_message.Message, depth: int = 0) -> None:
    """Every string of a resource within its limit (TEXT_LIMITS, else DEFAULT_TEXT_LIMIT), nested ones too."""
    if depth > 8:
        return
    for fd in msg.DESCRIPTOR.fields:
        path = f"{field}.{fd.name}"
        value = getattr(msg, fd.name)
        if fd.message_type is not None and fd.message_type.GetOptions().map_entry:
            continue  # labels have their own rules (check_labels)
        if fd.type == FieldDescriptor.TYPE_STRING:
            limit = TEXT_LIMITS.get(fd.name, DEFAULT_TEXT_LIMIT)
            items = list(value) if fd.is_repeated else [value]
            if fd.is_repeated and len(items) > MAX_TEXT_ITEMS:
                v.add(path, f"at most {MAX_TEXT_ITEMS} entries")
            for i, item in enumerate(items[:MAX_TEXT_ITEMS]):
                if len(item) > limit:
                    v.add(f"{path}[{i}]" if fd.is_repeated else path, f"must be at most {limit} characters")
        elif fd.type == FieldDescriptor.TYPE_MESSAGE:
            if fd.is_repeated:
                for i, item in enumerate(value):
                    check_text(v, f"{path}[{i}]", item, depth + 1)
            elif msg.HasField(fd.name):
                check_text(v, path, value, depth + 1)


def check_labels(v: Violations, field: str, labels: Mapping[str, str]) -> None:
    if len(labels) > MAX_LABELS:
        v.add(field, f"at most {MAX_LABELS} labels")
    for key, value in list(labels.items())[:MAX_LABELS]:
        if not LABEL_KEY.fullmatch(key):
            v.add(f"{field}.{key[:63]}", "label keys are 1-63 characters of [a-z0-9_-], starting with a letter")
        if len(value) > 63:
            v.add(f"{field}.{key[:63]}", "label values are at most 63 characters")


def check_common(v: Violations, field: str, resource: pb_message.Message) -> None:
    """Text limits and label rules of a bridge, inspection or run given by a client."""
    check_text(v, field, resource)
    if "labels" in resource.DESCRIPTOR.fields_by_name:
        check_labels(v, f"{field}.labels", getattr(resource, "labels"))  # noqa: B009


def check_state_code(v: Violations, code: str) -> None:
    if code and not (len(code) == 3 and code.isdigit()):
        v.add("bridge.state_code", "must be the three-digit FHWA state code (NBI item 1), for example \"026\"")


def check_geometry(v: Violations, geometry: pb_message.Message, field: str) -> None:
    """Coordinates in range; the planner checks the geometry's shape when it plans."""
    region = getattr(geometry, "region", None)
    vertices = list(getattr(region, "vertices", [])) if region is not None else []
    for i, p in enumerate(vertices):
        if not -90 <= p.latitude_deg <= 90:
            v.add(f"{field}.region.vertices[{i}].latitude_deg", "must be in [-90, 90]")
        if not -180 <= p.longitude_deg <= 180:
            v.add(f"{field}.region.vertices[{i}].longitude_deg", "must be in [-180, 180]")
    if vertices and len(vertices) < 3:
        v.add(f"{field}.region.vertices", "a polygon needs at least 3 vertices")


def _replayed(ctx: GatewayContext, tenant: str, kind: str, request_id: str) -> tuple[str, str | None]:
    """Idempotency (AIP-155): the key of a request id's record and the name it created, if any."""
    if not request_id:
        return "", None
    try:
        uuid.UUID(request_id)
    except ValueError:
        raise bad_field("request_id", "must be a UUID (AIP-155)", service=SERVICE) from None
    key = f"_gateway/requests/{tenant}/{kind}/{hashlib.sha256(request_id.encode()).hexdigest()}"
    if ctx.store.exists(key):
        return key, ctx.store.get_bytes(key).decode()
    return key, None


def _remember(ctx: GatewayContext, key: str, name: str) -> None:
    if key:
        ctx.store.put_bytes(name.encode(), key, media_type="text/plain", role="request_id")


def create_document(ctx: GatewayContext, tenant: str, *, source: D, parent: str, collection: str,
                    resource_id: str, request_id: str, validate_only: bool,
                    get: Callable[[GatewayContext, str, str], D], fill: Callable[[D], None] | None = None) -> D:
    """AIP-133 create of a checked resource, idempotent by `request_id` (AIP-155).

    A replayed request id answers the resource it created (read with `get`); otherwise `source` is copied
    under `parent`/`collection`/`resource_id` (generated when empty), stamped, completed by `fill` (output-only
    fields) and stored unless `validate_only`. ALREADY_EXISTS names a taken name.
    """
    kind = source.DESCRIPTOR.name.lower()
    key, previous = _replayed(ctx, tenant, kind, request_id)
    if previous:
        return get(ctx, tenant, previous)
    name = f"{parent}/{collection}/{resource_id or new_id()}"
    if records.load(ctx.store, type(source), name) is not None:
        raise ServiceError(grpc.StatusCode.ALREADY_EXISTS, f"{kind.upper()}_EXISTS", f"{name} already exists",
                           SERVICE, {"resource": name})
    doc = type(source)()
    doc.CopyFrom(source)
    doc.name = name
    doc.create_time.CopyFrom(now())
    doc.update_time.CopyFrom(doc.create_time)
    if fill is not None:
        fill(doc)
    if not validate_only:
        records.save(ctx.store, doc)
        _remember(ctx, key, name)
    return doc


def _apply_mask(target: pb_message.Message, source: pb_message.Message, paths: list[str], *,
                mutable: set[str], field: str) -> None:
    v = Violations(SERVICE)
    for path in paths:
        top = path.split(".")[0]
        if top not in mutable:
            v.add("update_mask", f"{path!r} cannot be updated; updatable: {', '.join(sorted(mutable))}")
    v.raise_if_any()
    for path in paths:
        top = path.split(".")[0]
        fd = target.DESCRIPTOR.fields_by_name[top]
        if fd.message_type is not None and not fd.message_type.GetOptions().map_entry and not fd.is_repeated:
            if source.HasField(top):
                getattr(target, top).CopyFrom(getattr(source, top))
            else:
                target.ClearField(top)
        elif fd.is_repeated:
            target.ClearField(top)
            container = getattr(target, top)
            if fd.message_type is not None and fd.message_type.GetOptions().map_entry:
                container.update(getattr(source, top))
            else:
                container.extend(getattr(source, top))
        else:
            setattr(target, top, getattr(source, top))


# -- bridges --------------------------------------------------------------------------------------------------
BRIDGE_MUTABLE = {"display_name", "description", "structure_number", "road_name", "jurisdiction", "bridge_code",
                  "structure_type", "span_count", "year_built", "geometry", "labels", "units", "state_code"}


def get_bridge_doc(ctx: GatewayContext, tenant: str, name: str) -> gw.Bridge:
    return records.get_owned(ctx.store, tenant, gw.Bridge, name, what="bridge")


def create_bridge(ctx: GatewayContext, tenant: str, req: gw.CreateBridgeRequest) -> gw.CreateBridgeResponse:
    require_in_tenant(tenant, req.parent, what="tenant", field="parent")
    v = check_request(req, service=SERVICE)
    if req.parent != f"tenants/{tenant}":
        v.add("parent", "must be tenants/{tenant}")
    check_id(v, "bridge_id", req.bridge_id)
    check_common(v, "bridge", req.bridge)
    check_geometry(v, req.bridge.geometry, "bridge.geometry")
    check_state_code(v, req.bridge.state_code)
    v.raise_if_any()
    return gw.CreateBridgeResponse(bridge=create_document(
        ctx, tenant, source=req.bridge, parent=req.parent, collection="bridges", resource_id=req.bridge_id,
        request_id=req.request_id, validate_only=req.validate_only, get=get_bridge_doc, fill=_no_inspections))


def _no_inspections(bridge: gw.Bridge) -> None:
    bridge.inspection_count = 0


def get_bridge(ctx: GatewayContext, tenant: str, req: gw.GetBridgeRequest) -> gw.GetBridgeResponse:
    bridge = get_bridge_doc(ctx, tenant, req.name)
    bridge.inspection_count = len(records.child_names(ctx.store, bridge.name, "inspections"))
    return gw.GetBridgeResponse(bridge=bridge)


def list_bridges(ctx: GatewayContext, tenant: str, req: gw.ListBridgesRequest) -> gw.ListBridgesResponse:
    require_in_tenant(tenant, req.parent, what="tenant", field="parent")
    bridges, token, _ = records.list_children(ctx.store, gw.Bridge, req.parent, "bridges", req.page_size,
                                              req.page_token)
    return gw.ListBridgesResponse(bridges=bridges, next_page_token=token)


def update_bridge(ctx: GatewayContext, tenant: str, req: gw.UpdateBridgeRequest) -> gw.UpdateBridgeResponse:
    current = get_bridge_doc(ctx, tenant, req.bridge.name)
    if req.bridge.etag and req.bridge.etag != current.etag:
        raise ServiceError(grpc.StatusCode.ABORTED, "ETAG_MISMATCH",
                           "the bridge changed since it was read; get it again", SERVICE)
    # AIP-134: without a mask, every updatable field the request sets is updated.
    paths = list(req.update_mask.paths) or [f for f in sorted(BRIDGE_MUTABLE) if _is_set(req.bridge, f)]
    v = Violations(SERVICE)
    check_common(v, "bridge", req.bridge)
    check_geometry(v, req.bridge.geometry, "bridge.geometry")
    check_state_code(v, req.bridge.state_code)
    v.raise_if_any()
    _apply_mask(current, req.bridge, paths, mutable=BRIDGE_MUTABLE, field="bridge")
    if not current.display_name:
        raise bad_field("bridge.display_name", "is required", service=SERVICE)
    current.update_time.CopyFrom(now())
    if not req.validate_only:
        records.save(ctx.store, current)
    return gw.UpdateBridgeResponse(bridge=current)


def _is_set(msg: pb_message.Message, field: str) -> bool:
    fd = msg.DESCRIPTOR.fields_by_name[field]
    value = getattr(msg, field)
    if fd.is_repeated:
        return bool(len(value))
    if fd.message_type is not None:
        return msg.HasField(field)
    return bool(value != fd.default_value)


def delete_bridge(ctx: GatewayContext, tenant: str, req: gw.DeleteBridgeRequest) -> gw.DeleteBridgeResponse:
    # allow_missing answers OK for a missing bridge of the caller's tenant only: another tenant's name is
    # NOT_FOUND, as it is for every other method.
    require_in_tenant(tenant, req.name, what="bridge")
    try:
        bridge = get_bridge_doc(ctx, tenant, req.name)
    except ServiceError as exc:
        if exc.code == grpc.StatusCode.NOT_FOUND and req.allow_missing:
            return gw.DeleteBridgeResponse()
        raise
    if req.etag and req.etag != bridge.etag:
        raise ServiceError(grpc.StatusCode.ABORTED, "ETAG_MISMATCH", "the bridge changed since it was read",
                           SERVICE)
    if records.child_names(ctx.store, bridge.name, "inspections") and not req.force:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "BRIDGE_HAS_INSPECTIONS",
                           f"{bridge.name} has inspections; delete them or pass force", SERVICE)
    ctx.store.delete_prefix(f"{bridge.name}/")
    open_uploads.remove_under(ctx.store, bridge.name)
    storage_usage.forget(ctx.store, bridge.name)
    return gw.DeleteBridgeResponse()


# -- inspections ----------------------------------------------------------------------------------------------
INSPECTION_MUTABLE = {"display_name", "description", "type", "state", "inspection_time", "inspectors",
                      "conditions", "camera", "previous_inspection", "labels"}


def get_inspection_doc(ctx: GatewayContext, tenant: str, name: str) -> gw.Inspection:
    return records.get_owned(ctx.store, tenant, gw.Inspection, name, what="inspection")


def create_inspection(ctx: GatewayContext, tenant: str, req: gw.CreateInspectionRequest
                      ) -> gw.CreateInspectionResponse:
    require_in_tenant(tenant, req.parent, what="bridge", field="parent")
    get_bridge_doc(ctx, tenant, req.parent)
    v = check_request(req, service=SERVICE)
    check_id(v, "inspection_id", req.inspection_id)
    check_common(v, "inspection", req.inspection)
    v.raise_if_any()
    check_previous(ctx, tenant, req.parent, req.inspection.previous_inspection, this="")
    inspection = create_document(
        ctx, tenant, source=req.inspection, parent=req.parent, collection="inspections",
        resource_id=req.inspection_id, request_id=req.request_id, validate_only=req.validate_only,
        get=get_inspection_doc, fill=_opened)
    if not req.validate_only:
        artifact_index.create(ctx.store, inspection.name)  # a replay finds it made: created only if absent
    return gw.CreateInspectionResponse(inspection=inspection)


def _opened(inspection: gw.Inspection) -> None:
    inspection.state = gw.INSPECTION_STATE_OPEN
    inspection.image_count = 0


def check_previous(ctx: GatewayContext, tenant: str, bridge: str, previous: str, *, this: str) -> None:
    """A previous inspection must be an existing inspection of the same bridge (NOT_FOUND across tenants)."""
    if not previous:
        return
    field = "inspection.previous_inspection"
    require_in_tenant(tenant, previous, what="inspection", field=field)
    if not previous.startswith(f"{bridge}/inspections/"):
        raise bad_field(field, f"must be an inspection of {bridge}", service=SERVICE)
    if previous == this:
        raise bad_field(field, "must not be the inspection itself", service=SERVICE)
    if records.load(ctx.store, gw.Inspection, previous) is None:
        raise not_found("inspection", previous, service=SERVICE)


def get_inspection(ctx: GatewayContext, tenant: str, req: gw.GetInspectionRequest) -> gw.GetInspectionResponse:
    return gw.GetInspectionResponse(inspection=get_inspection_doc(ctx, tenant, req.name))


def list_inspections(ctx: GatewayContext, tenant: str, req: gw.ListInspectionsRequest
                     ) -> gw.ListInspectionsResponse:
    get_bridge_doc(ctx, tenant, req.parent)
    items, token, _ = records.list_children(ctx.store, gw.Inspection, req.parent, "inspections", req.page_size,
                                            req.page_token)
    return gw.ListInspectionsResponse(inspections=items, next_page_token=token)


def update_inspection(ctx: GatewayContext, tenant: str, req: gw.UpdateInspectionRequest
                      ) -> gw.UpdateInspectionResponse:
    current = get_inspection_doc(ctx, tenant, req.inspection.name)
    if req.inspection.etag and req.inspection.etag != current.etag:
        raise ServiceError(grpc.StatusCode.ABORTED, "ETAG_MISMATCH", "the inspection changed since it was read",
                           SERVICE)
    paths = list(req.update_mask.paths) or [f for f in sorted(INSPECTION_MUTABLE) if _is_set(req.inspection, f)]
    if "state" in paths and req.inspection.state not in (gw.INSPECTION_STATE_ARCHIVED, gw.INSPECTION_STATE_OPEN):
        raise bad_field("inspection.state", "only ARCHIVED (or OPEN to unarchive) can be set", service=SERVICE)
    v = Violations(SERVICE)
    check_common(v, "inspection", req.inspection)
    v.raise_if_any()
    if "previous_inspection" in paths:
        check_previous(ctx, tenant, current.name.rsplit("/inspections/", 1)[0], req.inspection.previous_inspection,
                       this=current.name)
    _apply_mask(current, req.inspection, paths, mutable=INSPECTION_MUTABLE, field="inspection")
    current.update_time.CopyFrom(now())
    if not req.validate_only:
        records.save(ctx.store, current)
    return gw.UpdateInspectionResponse(inspection=current)


def delete_inspection(ctx: GatewayContext, tenant: str, req: gw.DeleteInspectionRequest
                      ) -> gw.DeleteInspectionResponse:
    require_in_tenant(tenant, req.name, what="inspection")
    try:
        inspection = get_inspection_doc(ctx, tenant, req.name)
    except ServiceError as exc:
        if exc.code == grpc.StatusCode.NOT_FOUND and req.allow_missing:
            return gw.DeleteInspectionResponse()
        raise
    if req.etag and req.etag != inspection.etag:
        raise ServiceError(grpc.StatusCode.ABORTED, "ETAG_MISMATCH", "the inspection changed since it was read",
                           SERVICE)
    if inspection.state == gw.INSPECTION_STATE_PROCESSING and not req.force:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "INSPECTION_PROCESSING",
                           f"{inspection.name} has a run in progress; cancel it or pass force", SERVICE)
    ctx.store.delete_prefix(f"{inspection.name}/")
    open_uploads.remove_under(ctx.store, inspection.name)
    storage_usage.forget(ctx.store, inspection.name)
    return gw.DeleteInspectionResponse()


def set_inspection_fields(ctx: GatewayContext, name: str, **fields: object) -> gw.Inspection | None:
    """Update gateway-maintained fields (state, image_count, latest_run) of an inspection."""
    inspection = records.load(ctx.store, gw.Inspection, name)
    if inspection is None:
        return None
    for key, value in fields.items():
        setattr(inspection, key, value)
    inspection.update_time.CopyFrom(now())
    return records.save(ctx.store, inspection)
