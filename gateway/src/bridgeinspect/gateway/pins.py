"""Inspector pins of an inspection (seed 002 Fig. 8b): AIP standard methods over documents in the object store.

A pin is a document under its resource name, like every other resource, so it is scoped by the same name
grammar and tenancy rules: another tenant's pin answers NOT_FOUND. `report_pins` turns an inspection's pins into
the reporter's `Pin` messages that BuildReportRequest.pins carries; a pin that is only a note (no finding_ref and
no finding class) stays out of them, since the reporter takes pins as edits of its findings.
"""

from __future__ import annotations

import math
import re

import grpc

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.names import valid_id
from bridgeinspect.core.validation import Violations, check_request
from bridgeinspect.gateway import measurements, records
from bridgeinspect.gateway.inventory import inspection_frame
from bridgeinspect.gateway.resources import (
    GatewayContext,
    _apply_mask,
    _is_set,
    check_id,
    check_text,
    create_document,
    get_inspection_doc,
    now,
)
from bridgeinspect.gateway.tenancy import SERVICE, require_in_tenant
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.reporter.v1 import reporter_pb2

PIN_MUTABLE = {"display_name", "position_enu", "image_id", "image_x_px", "image_y_px", "object_class",
               "condition_state", "note", "inspector", "properties", "finding_ref", "element_id", "measurement",
               "action"}
MAX_PROPERTIES = 32
MAX_PROPERTY_VALUE = 200
MAX_MEASUREMENT_POINTS = 1000
PROPERTY_KEY = re.compile(r"^[a-z][a-z0-9_-]{0,62}$")
# The classes the reporter accepts on a pin (its PIN_CLASSES): the defect classes and a missing bolt.
FINDING_CLASSES = frozenset({common_pb2.OBJECT_CLASS_CRACK, common_pb2.OBJECT_CLASS_SPALL,
                             common_pb2.OBJECT_CLASS_EXPOSED_REBAR, common_pb2.OBJECT_CLASS_EFFLORESCENCE,
                             common_pb2.OBJECT_CLASS_CORROSION, common_pb2.OBJECT_CLASS_MISSING_BOLT})
KINDS: dict[int, measurements.Kind] = {gw.MEASUREMENT_KIND_DISTANCE: "distance",
                                       gw.MEASUREMENT_KIND_POLYLINE: "polyline",
                                       gw.MEASUREMENT_KIND_AREA: "area"}


def split_pin_name(tenant: str, name: str, *, field: str = "name") -> str:
    """The inspection of a pin name after checking the name's grammar and tenant (NOT_FOUND across tenants)."""
    inspection, sep, pin_id = name.partition("/pins/")
    if not sep or not valid_id(pin_id):
        raise bad_field(field, "must be tenants/{t}/bridges/{b}/inspections/{i}/pins/{pin} with AIP-122 ids",
                        service=SERVICE)
    require_in_tenant(tenant, inspection, what="inspection", field=field)
    return inspection


def get_pin_doc(ctx: GatewayContext, tenant: str, name: str) -> gw.Pin:
    split_pin_name(tenant, name)
    pin = records.load(ctx.store, gw.Pin, name)
    if pin is None:
        raise not_found("pin", name, service=SERVICE)
    return pin


def _writable_inspection(ctx: GatewayContext, tenant: str, name: str) -> gw.Inspection:
    inspection = get_inspection_doc(ctx, tenant, name)
    if inspection.state == gw.INSPECTION_STATE_ARCHIVED:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "INSPECTION_ARCHIVED",
                           f"{inspection.name} is archived", SERVICE)
    return inspection


def check_pin(v: Violations, pin: gw.Pin, field: str = "pin") -> None:
    """The pin's own rules beyond the contract's required fields and finite numbers."""
    check_text(v, field, pin)
    if not 0 <= pin.condition_state <= 4:
        v.add(f"{field}.condition_state", "must be 0 (not assessed) or a condition state 1-4")
    if pin.image_x_px < 0 or pin.image_y_px < 0:
        v.add(f"{field}.image_x_px", "pixel coordinates are not negative")
    if (pin.image_x_px or pin.image_y_px) and not pin.image_id:
        v.add(f"{field}.image_id", "is required with image_x_px / image_y_px")
    if pin.object_class not in common_pb2.ObjectClass.values():
        v.add(f"{field}.object_class", "is not an ObjectClass")
    _check_action(v, pin, field)
    if len(pin.properties) > MAX_PROPERTIES:
        v.add(f"{field}.properties", f"at most {MAX_PROPERTIES} properties")
    for key, value in list(pin.properties.items())[:MAX_PROPERTIES]:
        if not PROPERTY_KEY.fullmatch(key):
            v.add(f"{field}.properties.{key[:63]}", "keys are 1-63 characters of [a-z0-9_-], starting with a letter")
        if len(value) > MAX_PROPERTY_VALUE:
            v.add(f"{field}.properties.{key[:63]}", f"values are at most {MAX_PROPERTY_VALUE} characters")
    if pin.HasField("measurement"):
        m = pin.measurement
        kind = KINDS.get(m.kind)
        if kind is None:
            v.add(f"{field}.measurement.kind", "must be DISTANCE, POLYLINE or AREA")
        elif len(m.points_enu) > MAX_MEASUREMENT_POINTS:
            v.add(f"{field}.measurement.points_enu", f"at most {MAX_MEASUREMENT_POINTS} points")
        else:
            try:
                measurements.measure(kind, [(p.x, p.y, p.z) for p in m.points_enu])
            except ValueError as exc:
                v.add(f"{field}.measurement.points_enu", str(exc))


def _check_action(v: Violations, pin: gw.Pin, field: str) -> None:
    """An explicit action follows the reporter's rules, so a pin the API accepted never fails the report."""
    if pin.action not in reporter_pb2.PinAction.values():
        v.add(f"{field}.action", "is not a PinAction")
    elif pin.action == reporter_pb2.PIN_ACTION_ADD:
        if pin.object_class not in FINDING_CLASSES:
            v.add(f"{field}.object_class", "PIN_ACTION_ADD needs a defect class or OBJECT_CLASS_MISSING_BOLT")
        if pin.finding_ref:
            v.add(f"{field}.finding_ref", "must be empty for PIN_ACTION_ADD")
    elif pin.action:
        if not pin.finding_ref:
            v.add(f"{field}.finding_ref", f"is required for {reporter_pb2.PinAction.Name(pin.action)}")
        if pin.object_class and pin.object_class not in FINDING_CLASSES:
            v.add(f"{field}.object_class", "a finding's class is a defect class or OBJECT_CLASS_MISSING_BOLT")


def _finish(ctx: GatewayContext, inspection: gw.Inspection, pin: gw.Pin) -> None:
    """Output-only fields: the measurement's value and the WGS84 position."""
    if pin.HasField("measurement"):
        pts = [(p.x, p.y, p.z) for p in pin.measurement.points_enu]
        pin.measurement.value = measurements.measure(KINDS[pin.measurement.kind], pts)
    pin.ClearField("position_wgs84")
    frame = inspection_frame(ctx, inspection)
    if frame is not None:
        lat, lon, h = frame.enu_to_geodetic([[pin.position_enu.x, pin.position_enu.y, pin.position_enu.z]])[0]
        if all(math.isfinite(x) for x in (lat, lon, h)):
            pin.position_wgs84.CopyFrom(common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon, altitude_m=h))


def create_pin(ctx: GatewayContext, tenant: str, req: gw.CreatePinRequest) -> gw.CreatePinResponse:
    require_in_tenant(tenant, req.parent, what="inspection", field="parent")
    inspection = _writable_inspection(ctx, tenant, req.parent)
    v = check_request(req, service=SERVICE)
    check_id(v, "pin_id", req.pin_id)
    check_pin(v, req.pin)
    v.raise_if_any()
    return gw.CreatePinResponse(pin=create_document(
        ctx, tenant, source=req.pin, parent=inspection.name, collection="pins", resource_id=req.pin_id,
        request_id=req.request_id, validate_only=req.validate_only, get=get_pin_doc,
        fill=lambda pin: _finish(ctx, inspection, pin)))


def get_pin(ctx: GatewayContext, tenant: str, req: gw.GetPinRequest) -> gw.GetPinResponse:
    return gw.GetPinResponse(pin=get_pin_doc(ctx, tenant, req.name))


def list_pins(ctx: GatewayContext, tenant: str, req: gw.ListPinsRequest) -> gw.ListPinsResponse:
    inspection = get_inspection_doc(ctx, tenant, req.parent)
    pins, token, total = records.list_children(ctx.store, gw.Pin, inspection.name, "pins", req.page_size,
                                               req.page_token)
    return gw.ListPinsResponse(pins=pins, next_page_token=token, total_size=total)


def update_pin(ctx: GatewayContext, tenant: str, req: gw.UpdatePinRequest) -> gw.UpdatePinResponse:
    inspection_name = split_pin_name(tenant, req.pin.name, field="pin.name")
    inspection = _writable_inspection(ctx, tenant, inspection_name)
    current = get_pin_doc(ctx, tenant, req.pin.name)
    if req.pin.etag and req.pin.etag != current.etag:
        raise ServiceError(grpc.StatusCode.ABORTED, "ETAG_MISMATCH", "the pin changed since it was read; get it "
                           "again", SERVICE)
    paths = list(req.update_mask.paths) or [f for f in sorted(PIN_MUTABLE) if _is_set(req.pin, f)]
    _apply_mask(current, req.pin, paths, mutable=PIN_MUTABLE, field="pin")
    v = check_request(gw.UpdatePinRequest(pin=current), service=SERVICE)
    check_pin(v, current)
    v.raise_if_any()
    current.update_time.CopyFrom(now())
    _finish(ctx, inspection, current)
    if not req.validate_only:
        records.save(ctx.store, current)
    return gw.UpdatePinResponse(pin=current)


def delete_pin(ctx: GatewayContext, tenant: str, req: gw.DeletePinRequest) -> gw.DeletePinResponse:
    inspection_name = split_pin_name(tenant, req.name)
    _writable_inspection(ctx, tenant, inspection_name)
    try:
        pin = get_pin_doc(ctx, tenant, req.name)
    except ServiceError as exc:
        if exc.code == grpc.StatusCode.NOT_FOUND and req.allow_missing:
            return gw.DeletePinResponse()
        raise
    if req.etag and req.etag != pin.etag:
        raise ServiceError(grpc.StatusCode.ABORTED, "ETAG_MISMATCH", "the pin changed since it was read", SERVICE)
    ctx.store.delete(records.doc_key(pin.name))
    return gw.DeletePinResponse()


def note_reason(pin: gw.Pin) -> str:
    """Why the report does not receive the pin ("" when it does): it names no finding and adds none."""
    if pin.object_class and pin.object_class not in FINDING_CLASSES:
        return (f"{common_pb2.ObjectClass.Name(pin.object_class)} is not a finding class (a defect class or "
                "OBJECT_CLASS_MISSING_BOLT): the pin is a note")
    if not pin.object_class and not pin.finding_ref:
        return "no finding_ref and no finding class: the pin is a note"
    return ""


def report_pin(pin: gw.Pin) -> reporter_pb2.Pin:
    """The reporter's Pin for BuildReportRequest.pins: the same fields; the measurement's value as length_m
    (distance, polyline) or area_m2 (area), SI whatever the bridge's units; the title as properties["title"]."""
    out = reporter_pb2.Pin(pin_id=pin.name.rsplit("/", 1)[-1], image_id=pin.image_id,
                           object_class=pin.object_class, condition_state=pin.condition_state, note=pin.note,
                           inspector=pin.inspector, finding_ref=pin.finding_ref, element_id=pin.element_id,
                           action=pin.action)
    out.position_enu.CopyFrom(pin.position_enu)
    if pin.HasField("position_wgs84"):
        out.position_wgs84.CopyFrom(pin.position_wgs84)
    out.properties.update(pin.properties)
    if pin.display_name:
        out.properties["title"] = pin.display_name
    if pin.HasField("measurement") and pin.measurement.kind in KINDS:
        if KINDS[pin.measurement.kind] == "area":
            out.measurement.area_m2 = pin.measurement.value
        else:
            out.measurement.length_m = pin.measurement.value
    return out


def inspection_pins(ctx: GatewayContext, inspection: str) -> list[gw.Pin]:
    """Every pin of an inspection (a name the caller already resolved), oldest first."""
    names = records.child_names(ctx.store, inspection, "pins")
    pins = [p for p in (records.load(ctx.store, gw.Pin, n) for n in names) if p is not None]
    pins.sort(key=lambda p: (p.create_time.seconds, p.create_time.nanos, p.name))
    return pins


def report_pins(ctx: GatewayContext, inspection: str) -> list[reporter_pb2.Pin]:
    """BuildReportRequest.pins of an inspection: its pins that are not notes, oldest first."""
    return [report_pin(p) for p in inspection_pins(ctx, inspection) if not note_reason(p)]
