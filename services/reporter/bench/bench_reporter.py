"""Reporter benchmark: report build time for 50 and 500 findings, per stage, and the acceptance figures on the
digital twin (condition-state quantities reported vs true per element, the comparison with a second inspection).

Findings are the twin's defects and missing bolts as the pipeline reports them (tests/twin_inputs.py: measurement
noise, false detections); for 500 the twin carries about 20 times the default defects. Photos are cut from the
images of a planner-style capture of both spans (quality-sim's girder_span_poses, 1024 px wide) whose pixels are
a fixed synthetic texture: decoding, ranking and cropping cost what real images cost, rendering 300 twin images
would not fit a benchmark. No peer: no other open tool builds this report; the stages are timed one by one.

Run: .venv/bin/python services/reporter/bench/bench_reporter.py [--out DIR]; last line one JSON object.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import twin_inputs as ti  # noqa: E402
from test_twin_report import condition_table  # noqa: E402

from bridgeinspect.core.geodesy import LocalFrame  # noqa: E402
from bridgeinspect.quality_sim.datasets import girder_span_poses  # noqa: E402
from bridgeinspect.quality_sim.render.cameras import camera_from_preset  # noqa: E402
from bridgeinspect.quality_sim.twin.bridges import Bridge, build_bridge, preset  # noqa: E402
from bridgeinspect.quality_sim.twin.groundtruth import ground_truth_document  # noqa: E402
from bridgeinspect.reporter import fhwa, requests  # noqa: E402
from bridgeinspect.reporter.assemble import Prior, ReportInputs, assemble  # noqa: E402
from bridgeinspect.reporter.document import Report, ReportImage, read_record, to_record  # noqa: E402
from bridgeinspect.reporter.elements import Inventory  # noqa: E402
from bridgeinspect.reporter.html import render_html  # noqa: E402
from bridgeinspect.reporter.pdf import render_pdf  # noqa: E402
from bridgeinspect.reporter.photo_set import cut_photos, plan_photos  # noqa: E402
from bridgeinspect.reporter.photos import CameraModel, View  # noqa: E402
from bridgeinspect.reporter.views import schematic_views  # noqa: E402
from bridgeinspect.reporter.xlsx import render_xlsx  # noqa: E402

INSPECTION = "tenants/bench/bridges/twin/inspections/in-1"


def twin_doc(scale: int) -> tuple[dict, object]:
    params = preset("default")
    if scale > 1:
        params = replace(params, defect_counts=tuple((c, n * scale) for c, n in params.defect_counts))
    bridge = build_bridge(params, seed=0)
    return ground_truth_document(bridge), bridge


def capture(bridge: Bridge) -> tuple[list[View], bytes]:
    """Views of a planner-style capture of both spans and one synthetic 1024 px JPEG for all of them."""
    cam = camera_from_preset("phantom4pro", width=1024)
    model = CameraModel(cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy, cam.k1, cam.k2, cam.k3, cam.p1, cam.p2)
    views = []
    for span in range(len(bridge.params.span_lengths)):
        for k, pose in enumerate(girder_span_poses(bridge, span=span)):
            views.append(View(f"S{span + 1}_{k:04d}", model, pose.R, pose.t))
    rng = np.random.default_rng(0)
    texture = (rng.normal(128, 30, (cam.height, cam.width, 3)).clip(0, 255)).astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(texture).save(buf, format="JPEG", quality=90)
    return views, buf.getvalue()


def build(doc: dict, views: list[View], jpeg: bytes, n: int, out: Path | None) -> dict[str, float | int]:
    """Build one report of n findings; seconds per stage."""
    bolts = [requests.missing_bolt_finding(b) for b in ti.reported_missing_bolts(doc, 1)]
    defects = [requests.defect_finding(d) for d in ti.reported_defects(doc, 1, false_detections=0)]
    findings = (bolts + defects)[:n]
    assert len(findings) == n, f"the twin has {len(bolts) + len(defects)} findings, {n} asked"
    g = doc["georeference"]
    frame = LocalFrame(g["latitude_deg"], g["longitude_deg"], g["height_m"])
    t: dict[str, float | int] = {}
    t0 = time.perf_counter()
    inp = ReportInputs(inspection=INSPECTION, bridge={"bridge_id": "TWIN-0001", "name": "Twin", "state_code": "173"},
                       inspection_info={"type_name": "Routine", "time_text": "2026-06-01"},
                       inventory=Inventory([requests.element(e) for e in ti.elements(doc)]), findings=findings,
                       to_wgs84=frame.enu_to_geodetic, viewer_base_url="https://viewer.example/v")
    report = assemble(inp, datetime(2026, 6, 1, tzinfo=UTC))
    t["assemble_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    plans = plan_photos(report, views, 2)
    t["photo_ranking_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    cut_photos(report, plans, fetch=lambda _id: jpeg, put=lambda name, data: name, margin=0.5)
    t["photo_crop_s"] = time.perf_counter() - t1
    t["photos"] = sum(len(p) for p in report.photos.values())
    t1 = time.perf_counter()
    report.images = [ReportImage(title, png) for title, png in schematic_views(inp.inventory, report.findings, inp.axis)]
    t["views_s"] = time.perf_counter() - t1
    files = {}
    for name, fn in (("pdf", lambda: render_pdf(report)[0]), ("xlsx", lambda: render_xlsx(report)),
                     ("html", lambda: render_html(report)), ("json", lambda: json.dumps(to_record(report)).encode()),
                     ("fhwa_xml", lambda: fhwa.to_xml(report.fhwa_rows, state="173", structure_number="TWIN-0001"))):
        t1 = time.perf_counter()
        files[name] = fn()
        t[f"{name}_s"] = time.perf_counter() - t1
    t["total_s"] = time.perf_counter() - t0
    t["pdf_pages"] = render_pdf(report)[1]
    t["pdf_mib"] = len(files["pdf"]) / 2**20
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (out / f"report_{n}.{ {'fhwa_xml': 'xml'}.get(name, name)}").write_bytes(data)
    return t


def comparison_study() -> dict[str, int | bool]:
    first_doc = ti.ground_truth(0)
    inv = Inventory([requests.element(e) for e in ti.elements(first_doc)])

    def report(doc: dict, seed: int, prior: Prior | None) -> Report:
        f = [requests.defect_finding(d) for d in ti.reported_defects(doc, seed)]
        f += [requests.missing_bolt_finding(b) for b in ti.reported_missing_bolts(doc, seed)]
        return assemble(ReportInputs(inspection=INSPECTION, bridge={"bridge_id": "TWIN-0001"}, inspection_info={},
                                     inventory=inv, findings=f, prior=prior), datetime(2026, 6, 1, tzinfo=UTC))

    prior_findings, prior_states, _ = read_record(to_record(report(first_doc, 11, None)))
    doc, grown, new = ti.second_inspection(0)
    second = report(doc, 12, Prior(INSPECTION, prior_findings, prior_states))
    assert second.comparison is not None
    by = {f.source_id: second.comparison.matches[f.finding_id].change for f in second.findings}
    changes = {d["id"]: by[f"defect3d-{d['id']:04d}"] for d in doc["defects"]}
    return {"true_grown": len(grown), "true_new": len(new),
            "reported_grown_of_grown": sum(changes[i] == "grown" for i in grown),
            "reported_new_of_new": sum(changes[i] == "new" for i in new),
            "unchanged_reported_grown": sum(v == "grown" for i, v in changes.items() if i not in grown | new),
            "unchanged_total": sum(1 for i in changes if i not in grown | new)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="write the reports built to this folder")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} CPUs", file=sys.stderr)
    result: dict[str, object] = {"load_average_1m": round(load[0], 2)}
    for n, scale in ((50, 2), (500, 20)):
        doc, bridge = twin_doc(scale)
        views, jpeg = capture(bridge)
        t = build(doc, views, jpeg, n, args.out)
        print(f"{n} findings, {len(views)} images: " + ", ".join(
            f"{k} {v:.2f}" if isinstance(v, float) else f"{k} {v}" for k, v in t.items()), file=sys.stderr)
        result[f"findings_{n}"] = {k: round(v, 3) if isinstance(v, float) else v for k, v in t.items()}
    rows = condition_table(ti.ground_truth(0), 1)
    print(f"{'element':>8} {'name':<32} {'#':>4} {'total':>8}  reported CS1-4 | true CS1-4 | worst error % of total",
          file=sys.stderr)
    for r in rows:
        if sum(r["true"][1:]) or sum(r["reported"][1:]):
            print(f"{r['element_id']:>8} {r['name']:<32} {r['number']:>4} {r['total']:8.2f}  "
                  + " ".join(f"{q:7.2f}" for q in r["reported"]) + " | " + " ".join(f"{q:7.2f}" for q in r["true"])
                  + f" | {100 * r['worst_error_fraction']:.1f}", file=sys.stderr)
    result["condition_states"] = {"elements": len(rows), "damaged": sum(1 for r in rows if sum(r["true"][1:]) > 0),
                                  "worst_error_percent_of_total": round(100 * max(r["worst_error_fraction"] for r in rows), 2),
                                  "within_10_percent": all(r["worst_error_fraction"] <= 0.10 for r in rows)}
    result["comparison"] = comparison_study()
    print(json.dumps(result))


if __name__ == "__main__":
    main()
