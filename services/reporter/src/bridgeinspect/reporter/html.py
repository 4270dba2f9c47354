"""The report as one self-contained HTML file (jinja2): every photo and view embedded as a data URI."""

from __future__ import annotations

import base64
import json

from jinja2 import Environment, PackageLoader, select_autoescape

from .comparison import growth_text
from .document import Report, finding_record
from .elements import DEFECT_KINDS, ELEMENT_KINDS


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _flat(doc: dict, prefix: str = "") -> list[tuple[str, str]]:
    out = []
    for k, v in doc.items():
        if isinstance(v, dict):
            out += _flat(v, f"{prefix}{k}.")
        elif not isinstance(v, list) or len(v) <= 12:
            out.append((f"{prefix}{k}", v if isinstance(v, str) else json.dumps(v)))
    return out


def render_html(r: Report) -> bytes:
    env = Environment(loader=PackageLoader("bridgeinspect.reporter", "templates"), autoescape=select_autoescape())
    b, i = r.bridge, r.inspection_info
    findings = []
    for f in r.findings:
        rec = finding_record(f, r)
        m = r.change(f)
        e = r.element_of(f)
        rec["growth"] = growth_text(m.growth, us=r.us) if m else ""
        rec["element_number"] = e.element.number if e else 0
        rec["photo_data"] = [{"b64": _b64(p.jpeg), "caption": f"{p.image_id}: {p.gsd_mm_per_px:.1f} mm/px, "
                              f"{p.angle_deg:.0f} deg"} for p in r.photos.get(f.finding_id, [])]
        findings.append(rec)
    fhwa = [{"number": x.number, "parent": x.parent, "total": x.total, "cs": x.cs,
             "name": DEFECT_KINDS[x.number].name if x.number in DEFECT_KINDS else ELEMENT_KINDS[x.number].name}
            for x in r.fhwa_rows]
    ident = [("Bridge ID", b.get("bridge_id")), ("Bridge name", b.get("name")), ("Road name", b.get("road_name")),
             ("Jurisdiction", b.get("jurisdiction")), ("Bridge code", b.get("bridge_code")),
             ("FHWA state code", b.get("state_code")), ("Spans", b.get("span_count")), ("Year built", b.get("year_built")),
             ("Inspection", r.inspection), ("Inspection type", i.get("type_name")), ("Inspection date", i.get("time_text")),
             ("Inspectors", ", ".join(i.get("inspectors") or [])), ("Conditions", i.get("conditions")),
             ("Remarks", i.get("remarks")), ("Units", "US customary" if r.us else "metric")]  # fmt: skip
    comparison = None
    if r.comparison is not None:
        c = r.comparison
        n = {k: sum(1 for m in c.matches.values() if m.change == k) for k in ("new", "unchanged", "grown")}
        comparison = {"summary": f"Previous inspection {c.previous_inspection}: {n['new']} new, {n['unchanged']} "
                      f"unchanged, {n['grown']} grown; {len(c.not_found)} previous finding(s) not found again."}
    appendix = [(name.replace("_", " "), _flat(doc)) for name, doc in r.appendix.items() if doc]
    html = env.get_template("report.html.j2").render(
        bridge=b, info=i, generated=r.generated.strftime("%Y-%m-%d %H:%M UTC"), findings=findings,
        table=r.quantity_rows(), fhwa=fhwa, ident=[(k, "-" if v in (None, "") else v) for k, v in ident],
        limits=r.limits, views=[{"title": v.title, "caption": v.caption, "b64": _b64(v.png)} for v in r.images],
        comparison=comparison, appendix=appendix, warnings=r.warnings)
    return html.encode("utf-8")
