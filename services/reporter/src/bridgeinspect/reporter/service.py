"""reporter service, gRPC layer: BuildReport, the report an agency files (seed 002, "Report Generation").

The servicer checks the request (and that a named previous inspection has a report to compare with) and starts
an operation; the handler reads the result files and cameras, assembles the report, crops the finding photos,
draws the page images, renders each format and writes the report record last. Conversions live in
``requests`` and ``responses``; algorithms know no gRPC. A failure deletes every output (nothing half-written).
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import grpc
import numpy as np

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.cameras_document import ColmapLens, Lens, parse_cameras_document
from bridgeinspect.core.errors import bad_field, not_found
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.operations import OperationContext, OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import OperationServicer, long_running
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore, IntegrityError
from bridgeinspect.reporter.v1 import reporter_pb2 as pb
from bridgeinspect.reporter.v1 import reporter_pb2_grpc

from . import fhwa, requests, responses
from .assemble import Prior, ReportInputs, assemble
from .document import Report, ReportImage, read_record, to_record
from .elements import Element, Inventory
from .html import render_html
from .occlusion import LineOfSight
from .pdf import render_pdf
from .photo_set import PhotoPlan, cut_photos, plan_photos
from .photos import CameraModel, View, colmap_camera
from .views import annotate_orthoview, schematic_views
from .xlsx import render_xlsx

SERVICE = "reporter"
RECORD_NAME = "report_record.json"


def _previous_report_exists(servicer: OperationServicer, request: pb.BuildReportRequest) -> None:
    if request.previous_inspection and latest_record(servicer.runtime.store, request.previous_inspection) is None:
        raise not_found("previous inspection report", request.previous_inspection, service=SERVICE)


class ReporterServicer(OperationServicer, reporter_pb2_grpc.ReporterServiceServicer):
    """Validates each request and hands it to the operation manager."""

    service = SERVICE
    BuildReport = long_running(requests.check_build_report, then=_previous_report_exists)


def latest_record(store: ArtifactStore, inspection: str) -> str | None:
    """Key of the newest report record of an inspection (operation ids start with their time), or None."""
    keys = [k for k in store.list(f"{inspection}/{SERVICE}/") if k.endswith(f"/{RECORD_NAME}")]
    return max(keys) if keys else None


# -- inputs ---------------------------------------------------------------------------------------------------
def _json(ctx: OperationContext, ref: common_pb2.ArtifactRef, field: str) -> object:
    try:
        return json.loads(ctx.store.get_bytes(ref.key))
    except ArtifactNotFound:
        raise bad_field(field, f"artifact {ref.key!r} not found in the store", service=SERVICE) from None
    except ValueError as exc:
        raise bad_field(field, f"artifact {ref.key!r} is not JSON: {exc}", service=SERVICE) from None


@dataclass
class ResultFiles:
    """What the result files hold: findings with the field that named their file, appendix documents, the
    twin's element inventory and georeference."""

    defects: list[tuple[str, domain_pb2.Defect3D]] = field(default_factory=list)
    bolts: list[tuple[str, bolt_tda_pb2.MissingBolt]] = field(default_factory=list)
    appendix: dict[str, dict] = field(default_factory=dict)
    inventory: list[Element] = field(default_factory=list)
    geo: dict | None = None


def _result_files(ctx: OperationContext, req: pb.BuildReportRequest) -> ResultFiles:
    out = ResultFiles()
    for i, ref in enumerate(req.result_files):
        name = f"result_files[{i}]"
        doc: Any = _json(ctx, ref, name)  # any JSON; a document of the wrong shape fails below, naming it
        try:
            if ref.role == "defects_3d":
                out.defects += [(name, d) for d in requests.defects_from_json(doc)]
            elif ref.role == "missing_bolts":
                out.bolts += [(name, b) for b in requests.missing_bolts_from_json(doc)]
            elif ref.role == "quality_evaluation":
                out.appendix["flight_plan_quality"] = dict(doc.get("summary", doc))
            elif ref.role == "sfm_quality_report":
                out.appendix["sfm_quality"] = dict(doc)
            elif ref.role == "twin_ground_truth":
                out.inventory = requests.inventory_from_ground_truth(doc)
                out.geo = doc.get("georeference")
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            raise bad_field(name, f"artifact {ref.key!r} is not a {ref.role} document: {exc}", service=SERVICE) from None
    return out


def _frame(req: pb.BuildReportRequest, gt_geo: dict | None, cams: dict | None) -> tuple[LocalFrame | None, float | None]:
    """The local ENU frame and bridge heading: the cameras' georeference, else the twin's."""
    if req.cameras.HasField("georeference"):
        g = req.cameras.georeference
        return LocalFrame.from_geo_point(g.origin), g.heading_deg
    if cams and "origin_wgs84" in cams:
        o = cams["origin_wgs84"]
        return LocalFrame(o["latitude_deg"], o["longitude_deg"], o["altitude_m"]), None
    if gt_geo:
        return LocalFrame(gt_geo["latitude_deg"], gt_geo["longitude_deg"], gt_geo["height_m"]), gt_geo.get("heading_deg")
    return None, None


def _camera_model(c: common_pb2.Camera) -> CameraModel | None:
    k = c.intrinsics
    if not (k.width_px and k.fx_px):
        return None
    return CameraModel(k.width_px, k.height_px, k.fx_px, k.fy_px or k.fx_px, k.cx_px, k.cy_px, k.k1, k.k2, k.k3, k.p1, k.p2)


def _camera(lens: Lens) -> CameraModel:
    if isinstance(lens, ColmapLens):
        return colmap_camera(lens.model, list(lens.params), lens.width, lens.height)
    model = _camera_model(lens)
    if model is None:
        raise ValueError("the capture's camera has no intrinsics")
    return model


def _views(req: pb.BuildReportRequest, cams: dict | None) -> tuple[list[View], dict[str, common_pb2.ArtifactRef]]:
    """Posed views and the image artifact of each (inline images give the artifacts; sfm's JSON the poses)."""
    refs = {im.image_id: im.image for im in req.cameras.images if im.HasField("image") and im.image.key}
    if cams is not None:  # sfm's cameras JSON or quality-sim's cameras_ground_truth (core.cameras_document)
        try:
            read = parse_cameras_document(cams, _camera)
        except ValueError as exc:
            raise bad_field("cameras.cameras_json", str(exc), service=SERVICE) from None
        return [View(im.image_id, read.lenses[im.camera_id], im.rotation, im.translation) for im in read.images], refs
    views = []
    models = {c.camera_id: m for c in req.cameras.cameras if (m := _camera_model(c)) is not None}
    for image_id, (rot, t) in requests.camera_poses(list(req.cameras.images)).items():
        cam_id = next(im.camera_id for im in req.cameras.images if im.image_id == image_id)
        if cam_id in models or len(models) == 1:
            views.append(View(image_id, models.get(cam_id) or next(iter(models.values())), rot, t))
    return views, refs


def _line_of_sight(ctx: OperationContext, req: pb.BuildReportRequest) -> LineOfSight | None:
    if not req.surface.key:
        return None
    path = ctx.work_dir() / "surface.ply"
    try:
        ctx.store.download(req.surface, path)
        return LineOfSight.from_ply(path)
    except ArtifactNotFound:
        raise bad_field("surface", f"artifact {req.surface.key!r} not found in the store", service=SERVICE) from None
    except IntegrityError as exc:
        raise bad_field("surface", f"artifact {req.surface.key!r} does not match its sha256: {exc}",
                        service=SERVICE) from None
    except ValueError as exc:
        raise bad_field("surface", f"artifact {req.surface.key!r}: {exc}", service=SERVICE) from None
    finally:
        path.unlink(missing_ok=True)


def _photos(ctx: OperationContext, req: pb.BuildReportRequest, report: Report, views: list[View],
            refs: dict[str, common_pb2.ArtifactRef], count: int, margin: float) -> dict[str, list[common_pb2.ArtifactRef]]:
    meta: pb.BuildReportMetadata = ctx.metadata
    ctx.progress("photos", 15, "choosing the best views of every finding")
    sight = _line_of_sight(ctx, req)
    plans = plan_photos(report, [v for v in views if v.image_id in refs], count,
                        sight.visible_fraction if sight is not None else None)

    def fetch(image_id: str) -> bytes:
        try:
            return ctx.store.get_bytes(refs[image_id].key)
        except ArtifactNotFound:
            raise bad_field("cameras.images", f"image artifact {refs[image_id].key!r} not found in the store",
                            service=SERVICE) from None

    def put(name: str, data: bytes) -> common_pb2.ArtifactRef:
        return ctx.put_bytes(data, name, role="report_photo", media_type="image/jpeg")

    def progress(done: int, total: int, p: PhotoPlan) -> None:
        meta.findings_done = len(report.photos) + 1
        ctx.progress("photos", 20 + 30 * done / total, f"{p.finding_id}: photo {p.rank + 1} from {p.choice.image_id}",
                     done=done, total=total)

    return cut_photos(report, plans, fetch=fetch, put=put, margin=margin, progress=progress)


def _page_images(ctx: OperationContext, req: pb.BuildReportRequest, report: Report, inventory: Inventory,
                 axis: np.ndarray, omit: bool) -> None:
    if omit:
        return
    for i, ov in enumerate(req.orthoviews):
        ref = ov.orthophoto if ov.orthophoto.key else ov.annotated
        if not ref.key:
            continue
        try:
            png = ctx.store.get_bytes(ref.key)
        except ArtifactNotFound:
            raise bad_field(f"orthoviews[{i}].orthophoto", f"artifact {ref.key!r} not found", service=SERVICE) from None
        p = requests._xyz
        drawn, n = annotate_orthoview(png, origin=p(ov.origin_enu), step_x=p(ov.pixel_x_enu), step_y=p(ov.pixel_y_enu),
                                      findings=report.findings)
        title = f"Orthoview {ov.spec.view_id or i + 1}"
        report.images.append(ReportImage(title, drawn, f"{n} findings drawn; {ov.gsd_mm_per_px:.1f} mm/px"))
    if not report.images and inventory.members:
        for title, png in schematic_views(inventory, report.findings, axis):
            report.images.append(ReportImage(title, png, "No orthoview was given: drawn from the element inventory."))


def _previous(ctx: OperationContext, req: pb.BuildReportRequest, frame: LocalFrame | None) -> tuple[Prior | None, common_pb2.ArtifactRef | None]:
    if not req.previous_inspection:
        return None, None
    key = latest_record(ctx.store, req.previous_inspection)
    if key is None:
        raise not_found("previous inspection report", req.previous_inspection, service=SERVICE)
    doc = json.loads(ctx.store.get_bytes(key))
    try:
        findings, states, bridge = read_record(doc, frame.geodetic_to_enu if frame is not None else None)
    except (ValueError, KeyError) as exc:
        raise bad_field("previous_inspection", f"its report record {key!r} cannot be read: {exc}", service=SERVICE) from None
    if bridge.get("bridge_id") and bridge["bridge_id"] != req.bridge.bridge_id:
        raise bad_field("previous_inspection", f"its report is of bridge {bridge['bridge_id']!r}, not "
                        f"{req.bridge.bridge_id!r}", service=SERVICE)
    return Prior(req.previous_inspection, findings, states), ctx.store.stat(key)


# -- the operation --------------------------------------------------------------------------------------------
def build_report(ctx: OperationContext, req: pb.BuildReportRequest) -> pb.BuildReportResponse:
    """The BuildReport operation; its scratch folder is removed whatever the outcome."""
    try:
        return _build_report(ctx, req)
    finally:
        shutil.rmtree(ctx.work_dir(), ignore_errors=True)


def _build_report(ctx: OperationContext, req: pb.BuildReportRequest) -> pb.BuildReportResponse:
    meta: pb.BuildReportMetadata = ctx.metadata
    opts = requests.options(req)
    ctx.progress("inputs", 2, "reading result files and cameras")
    files = _result_files(ctx, req)
    cams = _json(ctx, req.cameras.cameras_json, "cameras.cameras_json") if req.cameras.cameras_json.key else None
    if cams is not None and not isinstance(cams, dict):
        raise bad_field("cameras.cameras_json", "must hold a JSON object", service=SERVICE)
    findings = [requests.defect_finding(d) for d in req.defects]
    findings += [requests.missing_bolt_finding(b) for b in req.missing_bolts]
    ids = {f.source_id for f in findings}
    elements = [requests.element(e) for e in req.elements] or files.inventory
    known = {e.element_id for e in elements} | {a for e in elements for a in e.aliases} if elements else set()
    from_files = [(n, requests.defect_finding(d)) for n, d in files.defects]
    from_files += [(n, requests.missing_bolt_finding(b)) for n, b in files.bolts]
    for name, f in from_files:
        if not f.source_id or f.source_id in ids:
            raise bad_field(name, f"finding id {f.source_id!r} is empty or given twice", service=SERVICE)
        if known and f.element_id and f.element_id not in known:
            raise bad_field(name, f"{f.source_id}: unknown element {f.element_id!r}: not in elements", service=SERVICE)
        ids.add(f.source_id)
        findings.append(f)
    for i, p in enumerate(req.pins):
        if p.finding_ref and p.finding_ref not in ids:
            raise bad_field(f"pins[{i}].finding_ref", f"{p.finding_ref!r} names no finding", service=SERVICE)
    inventory = Inventory(elements or requests.derived_elements(findings))
    warnings = [] if elements else ["no element inventory was given: the members the findings name are counted "
                                    "each, without AASHTO numbers; FHWA totals need elements"]
    frame, heading = _frame(req, files.geo, cams)
    axis = np.array([np.sin(np.radians(heading)), np.cos(np.radians(heading)), 0.0]) if heading is not None else (
        next((e.axis for e in inventory.members if e.type == "deck" and e.has_geometry), np.array([1.0, 0.0, 0.0])))
    prior, prior_ref = _previous(ctx, req, frame)
    ctx.progress("conditions", 10, f"{len(findings)} findings on {len(inventory.members)} members")
    report = assemble(ReportInputs(
        inspection=req.inspection, bridge=requests.bridge_info(req), inspection_info=requests.inspection_info(req),
        inventory=inventory, findings=findings, pins=[requests.pin_edit(p) for p in req.pins], limits=opts.limits,
        us=opts.us, min_confidence=opts.min_confidence, to_wgs84=frame.enu_to_geodetic if frame else None,
        frame_origin=(frame.latitude_deg, frame.longitude_deg, frame.height_m) if frame else None, axis=axis,
        viewer_base_url=opts.viewer_base_url, prior=prior, match_m=opts.match_m,
        growth_fraction=opts.growth_fraction, appendix=files.appendix, warnings=warnings,
    ), datetime.now(UTC))  # fmt: skip
    meta.findings_total = len(report.findings)
    views, refs = _views(req, cams)
    photo_refs = _photos(ctx, req, report, views, refs, opts.photos_per_finding, opts.crop_margin) if views else {}
    if report.findings and not photo_refs:
        report.warnings.append("no photos: no posed camera with a stored image sees a finding" if views else
                               "no photos: no cameras were given")
    ctx.progress("views", 52, "page images")
    _page_images(ctx, req, report, inventory, axis, opts.omit_orthoviews)
    resp = pb.BuildReportResponse(findings=responses.findings(report, photo_refs), elements=responses.elements(report),
                                  element_totals=responses.element_totals(report), finding_counts=responses.counts(report),
                                  photo_count=sum(len(v) for v in photo_refs.values()))
    formats = set(opts.formats)
    if pb.REPORT_FORMAT_PDF in formats:
        ctx.progress("pdf", 60, "rendering the PDF")
        data, pages = render_pdf(report)
        resp.page_count = meta.pages_rendered = pages
        resp.pdf.CopyFrom(ctx.put_bytes(data, "report.pdf", role="report_pdf", media_type="application/pdf"))
    if pb.REPORT_FORMAT_XLSX in formats:
        ctx.progress("xlsx", 80, "writing the workbook")
        # relative to the workbook: the photos lie beside it under photos/
        links = {fid: [r.key.removeprefix(ctx.artifact_prefix) for r in refs_] for fid, refs_ in photo_refs.items()}
        resp.xlsx.CopyFrom(ctx.put_bytes(render_xlsx(report, links), "report.xlsx", role="report_xlsx",
                                         media_type="application/vnd.openxmlformats-officedocument.spreadsheetml.sheet"))
    if pb.REPORT_FORMAT_HTML in formats:
        ctx.progress("html", 88, "writing the HTML")
        resp.html.CopyFrom(ctx.put_bytes(render_html(report), "report.html", role="report_html", media_type="text/html"))
    if pb.REPORT_FORMAT_FHWA_ELEMENT_XML in formats:
        ctx.progress("fhwa_xml", 92, "writing the FHWA element data")
        xml = fhwa.to_xml(report.fhwa_rows, state=req.bridge.state_code, structure_number=req.bridge.bridge_id)
        errors = fhwa.validate(xml)
        if errors:
            raise RuntimeError(f"FHWA element data does not validate: {errors[:3]}")
        resp.fhwa_xml.CopyFrom(ctx.put_bytes(xml, "fhwa_element_data.xml", role="report_fhwa_xml",
                                             media_type="application/xml"))
    comparison = responses.comparison(report, prior_ref)
    if comparison is not None:
        resp.comparison.CopyFrom(comparison)
    resp.warnings.extend(report.warnings)
    record = to_record(report)
    if pb.REPORT_FORMAT_JSON in formats:
        resp.json.CopyFrom(ctx.put_json(record, "report.json", role="report_json"))
    ctx.progress("record", 97, "writing the report record")
    resp.record.CopyFrom(ctx.put_json(record, RECORD_NAME, role="report_record"))  # last: a record means a whole report
    return resp


def register(server: grpc.Server, runtime: Runtime) -> None:
    runtime.operations.register(OperationSpec(pb.BuildReportRequest, pb.BuildReportResponse, pb.BuildReportMetadata,
                                              build_report))
    reporter_pb2_grpc.add_ReporterServiceServicer_to_server(ReporterServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["ReporterService"].full_name,),
    register=register,
)
