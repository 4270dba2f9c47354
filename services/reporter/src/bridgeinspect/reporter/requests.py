"""BuildReport requests to library inputs: request-specific validation, every option default in one place, and
the conversion of defects, missing bolts, pins, elements and result files to findings and the inventory.

Units: the contract speaks metres, millimetres and WGS84 degrees; the library local ENU metres and SI sizes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np
from google.protobuf import json_format

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.names import InspectionName
from bridgeinspect.core.validation import Violations
from bridgeinspect.reporter.v1 import reporter_pb2 as pb

from .conditions import CrackLimits
from .elements import ELEMENT_KINDS, TYPE_NUMBERS, Element, elements_from_ground_truth
from .findings import Finding, PinEdit, outline_length, polygon_area
from .photos import quaternion_matrix

DEFAULT_FORMATS = (pb.REPORT_FORMAT_PDF, pb.REPORT_FORMAT_XLSX, pb.REPORT_FORMAT_JSON)
DEFAULT_PHOTOS = 2
MAX_PHOTOS = 6
DEFAULT_MARGIN = 0.5
DEFAULT_MIN_CONFIDENCE = 0.5
DEFAULT_MATCH_M = 0.5
DEFAULT_GROWTH = 0.2
TEMPLATES = ("generic",)
LOCALES = ("en-US", "en")
RESULT_ROLES = ("defects_3d", "missing_bolts", "quality_evaluation", "sfm_quality_report", "twin_ground_truth")
DEFECT_CLASSES = {common_pb2.OBJECT_CLASS_CRACK: "crack", common_pb2.OBJECT_CLASS_SPALL: "spall",
                  common_pb2.OBJECT_CLASS_EXPOSED_REBAR: "exposed_rebar",
                  common_pb2.OBJECT_CLASS_EFFLORESCENCE: "efflorescence", common_pb2.OBJECT_CLASS_CORROSION: "corrosion"}
PIN_CLASSES = {**DEFECT_CLASSES, common_pb2.OBJECT_CLASS_MISSING_BOLT: "missing_bolt"}
PIN_ACTIONS = {pb.PIN_ACTION_CONFIRM: "confirm", pb.PIN_ACTION_CORRECT: "correct", pb.PIN_ACTION_ADD: "add",
               pb.PIN_ACTION_REJECT: "reject"}
STATE_CODE = re.compile(r"^[0-9]{3}$")
STRUCTURE_NUMBER = re.compile(r"^[0-9A-Za-z\-]{1,15}$")
TYPE_NAMES = {v: k.removeprefix("COMPONENT_TYPE_").lower() for k, v in domain_pb2.ComponentType.items()}


@dataclass(frozen=True)
class Options:
    """BuildReportOptions with every default applied."""

    formats: tuple[int, ...]
    us: bool
    viewer_base_url: str
    photos_per_finding: int
    crop_margin: float
    limits: CrackLimits
    min_confidence: float
    omit_orthoviews: bool
    match_m: float
    growth_fraction: float


def options(req: pb.BuildReportRequest) -> Options:
    o = req.options
    return Options(
        formats=tuple(dict.fromkeys(o.formats)) or DEFAULT_FORMATS,
        us=o.units == pb.UNIT_SYSTEM_US_CUSTOMARY, viewer_base_url=o.viewer_base_url,
        photos_per_finding=o.photos_per_finding or DEFAULT_PHOTOS, crop_margin=o.photo_crop_margin or DEFAULT_MARGIN,
        limits=crack_limits(o.crack_width_limits),
        min_confidence=o.min_confidence or DEFAULT_MIN_CONFIDENCE, omit_orthoviews=o.omit_orthoviews,
        match_m=o.comparison.match_distance_m or DEFAULT_MATCH_M,
        growth_fraction=o.comparison.growth_fraction or DEFAULT_GROWTH,
    )  # fmt: skip


def crack_limits(lim: pb.CrackWidthLimits) -> CrackLimits:
    """The crack widths that start condition states 2 and 3, millimetres (0: CrackLimits' defaults)."""
    return CrackLimits(lim.cs2_min_mm or CrackLimits.cs2_min_mm, lim.cs3_min_mm or CrackLimits.cs3_min_mm)


# -- validation ---------------------------------------------------------------------------------------------
def _has_position(v3_set: bool, outline: common_pb2.Polyline3D | None = None) -> bool:
    return v3_set or (outline is not None and len(outline.vertices) > 0)


def check_build_report(req: pb.BuildReportRequest, v: Violations) -> None:
    """Request-specific rules (the contract-level ones, REQUIRED and finite numbers, are checked by core)."""
    if req.HasField("bridge") and not req.bridge.bridge_id:
        v.add("bridge.bridge_id", "is required: the agency's bridge id or NBI structure number")
    o = req.options
    formats = set(o.formats)
    for i, f in enumerate(o.formats):
        v.check(f in pb.ReportFormat.values() and f != pb.REPORT_FORMAT_UNSPECIFIED, f"options.formats[{i}]",
                f"unknown ReportFormat {f}")
    if pb.REPORT_FORMAT_FHWA_ELEMENT_XML in formats:
        v.check(bool(STATE_CODE.match(req.bridge.state_code)), "bridge.state_code",
                "is required for REPORT_FORMAT_FHWA_ELEMENT_XML: three digits, NBI item 1 (for example 263)")
        v.check(bool(STRUCTURE_NUMBER.match(req.bridge.bridge_id)), "bridge.bridge_id",
                "must be 1-15 letters, digits or '-' for REPORT_FORMAT_FHWA_ELEMENT_XML (NBI item 8)")
    v.check(o.units in pb.UnitSystem.values(), "options.units", f"unknown UnitSystem {o.units}")
    v.check(o.template in ("", *TEMPLATES), "options.template", f"unknown template; known: {', '.join(TEMPLATES)}")
    v.check(o.locale in ("", *LOCALES), "options.locale", "only en-US is supported")
    v.check(0 <= o.photos_per_finding <= MAX_PHOTOS, "options.photos_per_finding", f"must be in [0, {MAX_PHOTOS}]")
    v.check(0 <= o.photo_crop_margin <= 5, "options.photo_crop_margin", "must be in [0, 5]")
    v.check(0 <= o.min_confidence <= 1, "options.min_confidence", "must be in [0, 1]")
    v.check(o.comparison.match_distance_m >= 0, "options.comparison.match_distance_m", "must be >= 0 metres")
    v.check(o.comparison.growth_fraction >= 0, "options.comparison.growth_fraction", "must be >= 0")
    lim = o.crack_width_limits
    v.check(lim.cs2_min_mm >= 0 and lim.cs3_min_mm >= 0, "options.crack_width_limits", "must be >= 0 mm")
    resolved = crack_limits(lim)
    if resolved.cs2_min_mm >= resolved.cs3_min_mm:
        v.add("options.crack_width_limits.cs2_min_mm", f"must be below cs3_min_mm (after defaults "
              f"{CrackLimits.cs2_min_mm:g} and {CrackLimits.cs3_min_mm:g} mm)")
    if o.viewer_base_url and not re.match(r"^https?://", o.viewer_base_url):
        v.add("options.viewer_base_url", "must be an http(s) URL")
    element_ids = _check_elements(req, v)
    finding_ids = _check_findings(req, v, element_ids)
    _check_pins(req, v, finding_ids, element_ids)
    if req.HasField("surface"):
        v.check(bool(req.surface.key), "surface.key", "is required when surface is set")
    for i, ref in enumerate(req.result_files):
        v.check(bool(ref.key), f"result_files[{i}].key", "is required")
        v.check(ref.role in RESULT_ROLES, f"result_files[{i}].role", f"must be one of {', '.join(RESULT_ROLES)}")
    if req.previous_inspection:
        _check_previous(req, v)


def _check_elements(req: pb.BuildReportRequest, v: Violations) -> set[str]:
    ids: set[str] = set()
    for i, e in enumerate(req.elements):
        f = f"elements[{i}]"
        if not e.element_id:
            v.add(f"{f}.element_id", "is required")
        elif e.element_id in ids:
            v.add(f"{f}.element_id", f"{e.element_id!r} is given twice; element ids must be unique")
        ids.add(e.element_id)
        if e.aashto_element_number and e.aashto_element_number not in ELEMENT_KINDS:
            v.add(f"{f}.aashto_element_number", f"unknown element number {e.aashto_element_number}; known: "
                  f"{', '.join(str(n) for n in sorted(ELEMENT_KINDS) if n)}")
        h = e.bounds.half_extents_m
        v.check(min(h.x, h.y, h.z) >= 0, f"{f}.bounds.half_extents_m", "must be >= 0 metres")
        v.check(e.area_m2 >= 0, f"{f}.area_m2", "must be >= 0")
    return ids


def _check_findings(req: pb.BuildReportRequest, v: Violations, element_ids: set[str]) -> set[str]:
    ids: set[str] = set()

    def check_element(field: str, element_id: str) -> None:
        if element_id and element_ids and element_id not in element_ids:
            v.add(field, f"unknown element {element_id!r}: not in elements")

    for i, d in enumerate(req.defects):
        f = f"defects[{i}]"
        if not d.defect_id or d.defect_id in ids:
            v.add(f"{f}.defect_id", "is required and must be unique among defects and missing bolts")
        ids.add(d.defect_id)
        v.check(d.object_class in DEFECT_CLASSES, f"{f}.object_class",
                "must be a defect class (crack, spall, exposed rebar, efflorescence, corrosion)")
        v.check(_has_position(d.HasField("centroid_enu"), d.outline), f"{f}.centroid_enu",
                "a finding needs a position: centroid_enu or outline vertices (local ENU)")
        v.check(0 <= d.confidence <= 1, f"{f}.confidence", "must be in [0, 1]")
        check_element(f"{f}.element_id", d.element_id)
    for i, b in enumerate(req.missing_bolts):
        f = f"missing_bolts[{i}]"
        if not b.missing_bolt_id or b.missing_bolt_id in ids:
            v.add(f"{f}.missing_bolt_id", "is required and must be unique among defects and missing bolts")
        ids.add(b.missing_bolt_id)
        v.check(b.HasField("position_enu"), f"{f}.position_enu", "a finding needs a position (local ENU)")
        check_element(f"{f}.element_id", b.element_id)
    return ids


def pin_action(p: pb.Pin) -> str:
    if p.action in PIN_ACTIONS:
        return PIN_ACTIONS[p.action]
    if not p.finding_ref:
        return "add"
    corrects = p.object_class or p.element_id or p.condition_state or p.HasField("measurement") or p.HasField("position_enu")
    return "correct" if corrects else "confirm"


def _check_pins(req: pb.BuildReportRequest, v: Violations, finding_ids: set[str], element_ids: set[str]) -> None:
    seen: set[str] = set()
    from_files = any(r.role in ("defects_3d", "missing_bolts") for r in req.result_files)
    for i, p in enumerate(req.pins):
        f = f"pins[{i}]"
        if not p.pin_id or p.pin_id in seen:
            v.add(f"{f}.pin_id", "is required and unique")
        seen.add(p.pin_id)
        v.check(p.action in pb.PinAction.values(), f"{f}.action", f"unknown PinAction {p.action}")
        action = pin_action(p)
        v.check(0 <= p.condition_state <= 4, f"{f}.condition_state", "must be in [0, 4]")
        if p.object_class:
            v.check(p.object_class in PIN_CLASSES, f"{f}.object_class", "must be a defect class or a missing bolt")
        m = p.measurement
        v.check(min(m.length_m, m.width_mm, m.area_m2, m.depth_mm) >= 0, f"{f}.measurement", "sizes must be >= 0")
        if p.element_id and element_ids and p.element_id not in element_ids:
            v.add(f"{f}.element_id", f"unknown element {p.element_id!r}: not in elements")
        if action == "add":
            v.check(not p.finding_ref, f"{f}.finding_ref", "must be empty for PIN_ACTION_ADD")
            v.check(p.object_class in PIN_CLASSES, f"{f}.object_class", "is required to add a finding")
            v.check(p.HasField("position_enu"), f"{f}.position_enu", "a finding needs a position (local ENU)")
        elif not p.finding_ref:
            v.add(f"{f}.finding_ref", f"is required to {action} a finding")
        elif p.finding_ref not in finding_ids and not from_files:
            v.add(f"{f}.finding_ref", f"{p.finding_ref!r} names no defect or missing bolt of the request")


def _check_previous(req: pb.BuildReportRequest, v: Violations) -> None:
    try:
        prev = InspectionName.parse(req.previous_inspection)
    except ValueError as exc:
        v.add("previous_inspection", str(exc))
        return
    try:
        cur = InspectionName.parse(req.inspection)
    except ValueError:
        return  # reported on inspection
    if prev.tenant != cur.tenant:
        v.add("previous_inspection", f"is of tenant {prev.tenant!r}, not {cur.tenant!r}: a report compares "
              "inspections of one tenant's bridge only")
    elif prev.bridge != cur.bridge:
        v.add("previous_inspection", f"is of bridge {prev.bridge!r}, not {cur.bridge!r}: a report compares "
              "inspections of the same bridge only")
    elif prev == cur:
        v.add("previous_inspection", "is the inspection itself")


# -- conversions --------------------------------------------------------------------------------------------
def _xyz(v: common_pb2.Vector3) -> np.ndarray:
    return np.array([v.x, v.y, v.z], float)


def _geo(g: common_pb2.GeoPoint) -> tuple[float, float, float]:
    return (g.latitude_deg, g.longitude_deg, g.altitude_m)


def defect_finding(d: domain_pb2.Defect3D) -> Finding:
    outline = np.array([_xyz(p) for p in d.outline.vertices], float).reshape(-1, 3)
    position = _xyz(d.centroid_enu) if d.HasField("centroid_enu") else outline.mean(axis=0)
    cls = DEFECT_CLASSES[d.object_class]
    closed = d.outline.closed or cls != "crack"
    return Finding(
        source_id=d.defect_id, cls=cls, position=position, element_id=d.element_id, outline=outline,
        normal=_xyz(d.surface_normal) if d.HasField("surface_normal") else None,
        length_m=d.length_m or outline_length(outline, closed),
        area_m2=0.0 if cls == "crack" else (d.area_m2 or polygon_area(outline)),
        width_mm=d.max_width_mm if cls == "crack" else 0.0, depth_mm=d.depth_mm, confidence=d.confidence,
        image_ids=tuple(d.image_ids), wgs84=_geo(d.centroid_wgs84) if d.HasField("centroid_wgs84") else None,
    )  # fmt: skip


def hole_outline(centre: np.ndarray, normal: np.ndarray, diameter_m: float, n: int = 12) -> np.ndarray:
    """A circle of the hole's diameter in the plate's plane: the box a missing bolt's photo draws."""
    nrm = normal / (np.linalg.norm(normal) or 1.0)
    u = np.cross(nrm, [0.0, 0.0, 1.0]) if abs(nrm[2]) < 0.9 else np.cross(nrm, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(nrm, u)
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return centre + 0.5 * diameter_m * (np.cos(th)[:, None] * u + np.sin(th)[:, None] * v)


def missing_bolt_finding(b: bolt_tda_pb2.MissingBolt) -> Finding:
    cycle = np.array([_xyz(p) for p in b.cycle.vertices], float).reshape(-1, 3)
    if not len(cycle) and b.HasField("normal_enu") and b.hole_diameter_mm > 0:
        cycle = hole_outline(_xyz(b.position_enu), _xyz(b.normal_enu), b.hole_diameter_mm * 1e-3)
    return Finding(
        source_id=b.missing_bolt_id, cls="missing_bolt", position=_xyz(b.position_enu), element_id=b.element_id,
        outline=cycle, normal=_xyz(b.normal_enu) if b.HasField("normal_enu") else None, width_mm=b.hole_diameter_mm,
        confidence=b.confidence, connection_id=b.connection_id, source="missing_bolt",
        wgs84=_geo(b.position_wgs84) if b.HasField("position_wgs84") else None,
    )  # fmt: skip


def pin_edit(p: pb.Pin) -> PinEdit:
    m = p.measurement
    return PinEdit(
        pin_id=p.pin_id, action=pin_action(p), finding_ref=p.finding_ref, cls=PIN_CLASSES.get(p.object_class, ""),
        position=_xyz(p.position_enu) if p.HasField("position_enu") else None, element_id=p.element_id,
        condition_state=p.condition_state, length_m=m.length_m, width_mm=m.width_mm, area_m2=m.area_m2,
        depth_mm=m.depth_mm, note=p.note, inspector=p.inspector, image_id=p.image_id, properties=dict(p.properties),
    )  # fmt: skip


def element(e: domain_pb2.BridgeElement) -> Element:
    """A BridgeElement as an inventory element (its type's AASHTO number when none is given)."""
    type_name = TYPE_NAMES.get(e.type, "other")
    number = e.aashto_element_number or TYPE_NUMBERS.get(type_name, 0)
    b = e.bounds
    rot = quaternion_matrix(b.rotation.w, b.rotation.x, b.rotation.y, b.rotation.z) if b.HasField("rotation") and any(
        (b.rotation.w, b.rotation.x, b.rotation.y, b.rotation.z)) else np.eye(3)
    return Element(element_id=e.element_id, number=number, name=e.display_name or e.element_id, type=type_name,
                   span=e.span_number, centre=_xyz(b.centre), axes=rot, half=np.abs(_xyz(b.half_extents_m)),
                   area_m2=e.area_m2)


def derived_elements(findings: list[Finding]) -> list[Element]:
    """Elements named by findings when no inventory is given: no number, no geometry."""
    ids = sorted({f.element_id for f in findings if f.element_id})
    return [Element(element_id=i, number=0, name=i, type="other_member") for i in ids]


def bridge_info(req: pb.BuildReportRequest) -> dict[str, Any]:
    b = req.bridge
    return {"bridge_id": b.bridge_id, "name": b.name, "road_name": b.road_name, "jurisdiction": b.jurisdiction,
            "bridge_code": b.bridge_code, "state_code": b.state_code, "span_count": b.span_count,
            "year_built": b.year_built, "start_point": _geo(b.start_point) if b.HasField("start_point") else None,
            "end_point": _geo(b.end_point) if b.HasField("end_point") else None}  # fmt: skip


def inspection_info(req: pb.BuildReportRequest) -> dict[str, Any]:
    i = req.inspection_info
    kind = pb.InspectionType.Name(i.type or pb.INSPECTION_TYPE_ROUTINE).removeprefix("INSPECTION_TYPE_")
    when = i.inspection_time.ToDatetime().strftime("%Y-%m-%d") if i.HasField("inspection_time") else "date not given"
    return {"type": kind.replace("_", "-").lower(), "type_name": kind.replace("_", " ").capitalize(),
            "time_text": when, "inspectors": list(i.inspectors), "conditions": i.conditions, "remarks": i.remarks}


# -- result files -------------------------------------------------------------------------------------------
def defects_from_json(doc: object) -> list[domain_pb2.Defect3D]:
    """Defect3D messages of a defects_3d JSON: an object with "defects" (MapDetections) or a bare list."""
    items = doc.get("defects", []) if isinstance(doc, dict) else doc
    if not isinstance(items, list):
        raise ValueError("expected a list of defects or an object with 'defects'")
    return [json_format.ParseDict(d, domain_pb2.Defect3D(), ignore_unknown_fields=True) for d in items]


def missing_bolts_from_json(doc: object) -> list[bolt_tda_pb2.MissingBolt]:
    """MissingBolt messages of bolt-tda's missing_bolts JSON (a FindMissingBoltsResponse)."""
    if not isinstance(doc, dict):
        raise ValueError("expected bolt-tda's FindMissingBoltsResponse as JSON")
    resp = json_format.ParseDict(doc, bolt_tda_pb2.FindMissingBoltsResponse(), ignore_unknown_fields=True)
    return list(resp.missing_bolts)


def inventory_from_ground_truth(doc: object) -> list[Element]:
    if not isinstance(doc, dict) or "elements" not in doc:
        raise ValueError("expected a twin_ground_truth document with 'elements'")
    return elements_from_ground_truth(doc)


def camera_poses(images: list[common_pb2.ImageView]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World-to-camera rotation and translation of every posed image."""
    out = {}
    for im in images:
        if not im.HasField("pose"):
            continue
        q = im.pose.rotation
        out[im.image_id] = (quaternion_matrix(q.w, q.x, q.y, q.z), _xyz(im.pose.translation))
    return out
