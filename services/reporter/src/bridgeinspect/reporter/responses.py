"""Library results to BuildReport messages: findings, element conditions (report units) with defect elements and
soundness, FHWA totals (US customary), counts per class and the comparison with the previous inspection."""

from __future__ import annotations

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.proto_enums import enum_value
from bridgeinspect.reporter.v1 import reporter_pb2 as pb

from .comparison import growth_text
from .document import Report
from .elements import DEFECT_KINDS, ELEMENT_KINDS, si_to_units, unit_name

CLASS_ENUM = {"crack": common_pb2.OBJECT_CLASS_CRACK, "spall": common_pb2.OBJECT_CLASS_SPALL,
              "exposed_rebar": common_pb2.OBJECT_CLASS_EXPOSED_REBAR,
              "efflorescence": common_pb2.OBJECT_CLASS_EFFLORESCENCE, "corrosion": common_pb2.OBJECT_CLASS_CORROSION,
              "missing_bolt": common_pb2.OBJECT_CLASS_MISSING_BOLT}
CHANGE_ENUM = {"new": pb.FINDING_CHANGE_NEW, "unchanged": pb.FINDING_CHANGE_UNCHANGED, "grown": pb.FINDING_CHANGE_GROWN}


def findings(r: Report, photo_refs: dict[str, list[common_pb2.ArtifactRef]]) -> list[pb.ReportFinding]:
    out = []
    for f in r.findings:
        e = r.element_of(f)
        m = r.change(f)
        msg = pb.ReportFinding(
            finding_id=f.finding_id, source_id=f.source_id, object_class=CLASS_ENUM.get(f.cls, common_pb2.OBJECT_CLASS_UNSPECIFIED),
            element_id=f.element_id, span_number=e.element.span if e else 0, size_text=r.size(f),
            condition_state=f.condition_state, photos=photo_refs.get(f.finding_id, []),
            photo_image_ids=[p.image_id for p in r.photos.get(f.finding_id, [])],
            viewer_url=r.viewer_urls.get(f.finding_id, ""), note=f.note, defect_element_number=r.defect_number(f),
            confidence=f.confidence, reviewed_by=f.reviewed_by,
            position_enu=common_pb2.Vector3(x=float(f.position[0]), y=float(f.position[1]), z=float(f.position[2])),
        )  # fmt: skip
        if f.wgs84 is not None:
            msg.position.CopyFrom(common_pb2.GeoPoint(latitude_deg=f.wgs84[0], longitude_deg=f.wgs84[1],
                                                      altitude_m=f.wgs84[2]))
        if m is not None:
            msg.change = CHANGE_ENUM[m.change]
            msg.previous_finding_id = m.previous_id
            msg.growth_text = growth_text(m.growth, us=r.us) if m.change == "grown" else ""
        out.append(msg)
    return out


def elements(r: Report) -> list[pb.ElementCondition]:
    """Per member, quantities in the report's units."""
    out = []
    for s in r.states:
        m = s.element.kind.measure
        msg = pb.ElementCondition(
            element_id=s.element.element_id, aashto_element_number=s.element.number, display_name=s.element.name,
            unit=unit_name(m, us=r.us), total_quantity=si_to_units(s.total, m, us=r.us),
            quantity_per_state=[si_to_units(q, m, us=r.us) for q in s.per_state], span_number=s.element.span,
            soundness=enum_value(pb.SoundnessLevel, s.soundness), parent_element_number=s.element.kind.parent,
        )  # fmt: skip
        for d in s.defects:
            msg.defects.add(defect_element_number=d.number, display_name=d.name, finding_ids=d.finding_ids,
                            quantity_per_state=[si_to_units(q, m, us=r.us) for q in d.per_state])
        out.append(msg)
    return out


def element_totals(r: Report) -> list[pb.ElementCondition]:
    """FHWA totals: per element number, its defect elements nested, whole US customary units."""
    out: dict[int, pb.ElementCondition] = {}
    for row in r.fhwa_rows:
        if row.parent == 0:
            kind = ELEMENT_KINDS[row.number]
            out[row.number] = pb.ElementCondition(
                element_id=str(row.number), aashto_element_number=row.number, display_name=kind.name,
                unit=unit_name(kind.measure, us=True), total_quantity=row.total, quantity_per_state=list(row.cs),
                parent_element_number=kind.parent)
        else:
            out[row.parent].defects.add(defect_element_number=row.number, display_name=DEFECT_KINDS[row.number].name,
                                        quantity_per_state=list(row.cs))
    return list(out.values())


def counts(r: Report) -> list[domain_pb2.ObjectClassCount]:
    return [domain_pb2.ObjectClassCount(object_class=CLASS_ENUM[c], instances=n) for c, n in sorted(r.counts().items())]


def comparison(r: Report, record_ref: common_pb2.ArtifactRef | None) -> pb.InspectionComparison | None:
    c = r.comparison
    if c is None:
        return None
    n = {k: sum(1 for m in c.matches.values() if m.change == k) for k in ("new", "unchanged", "grown")}
    msg = pb.InspectionComparison(previous_inspection=c.previous_inspection, new_count=n["new"],
                                  unchanged_count=n["unchanged"], grown_count=n["grown"],
                                  not_found_previous_ids=c.not_found)
    if record_ref is not None:
        msg.previous_record.CopyFrom(record_ref)
    units = {s.element.element_id: s.element.kind.measure for s in r.states}
    for ch in c.changes:
        measure = units.get(ch.element_id, "each")
        msg.elements.add(element_id=ch.element_id, aashto_element_number=ch.number,
                         previous_quantity_per_state=[si_to_units(q, measure, us=r.us) for q in ch.previous],
                         quantity_per_state=[si_to_units(q, measure, us=r.us) for q in ch.current],
                         previous_soundness=ch.previous_soundness, soundness=ch.soundness, worsened=ch.worsened)
    return msg
