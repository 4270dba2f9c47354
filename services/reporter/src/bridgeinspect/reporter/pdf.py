"""The report as PDF (reportlab, standard fonts): cover; bridge and inspection identification; element condition
table (AASHTO CS1-CS4 per member with its defect elements, MLIT soundness) and the FHWA totals; findings list;
damage photograph form after seed 002 Fig. 2; orthoview pages; comparison; appendix with flight-plan and sfm
quality. Letter size, as US agencies file.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from typing import Any

from reportlab import rl_config
from reportlab.lib import colors
from reportlab.lib.enums import TA_CENTER
from reportlab.lib.pagesizes import letter
from reportlab.lib.styles import ParagraphStyle, getSampleStyleSheet
from reportlab.lib.units import inch
from reportlab.lib.utils import ImageReader
from reportlab.pdfgen import canvas as rl_canvas
from reportlab.platypus import (
    CondPageBreak,
    Image,
    KeepTogether,
    PageBreak,
    Paragraph,
    SimpleDocTemplate,
    Spacer,
    Table,
    TableStyle,
)

from .document import SOUNDNESS_NAMES, Report
from .elements import DEFECT_KINDS
from .findings import CLASS_NAMES

PAGE_W, PAGE_H = letter
MARGIN = 0.6 * inch
BODY_W = PAGE_W - 2 * MARGIN
_STYLES = getSampleStyleSheet()
S = {
    "title": ParagraphStyle("title", parent=_STYLES["Title"], fontSize=22, leading=28),
    "h1": ParagraphStyle("h1", parent=_STYLES["Heading1"], fontSize=14, leading=18, spaceBefore=4),
    "h2": ParagraphStyle("h2", parent=_STYLES["Heading2"], fontSize=11, leading=14),
    "body": ParagraphStyle("body", parent=_STYLES["BodyText"], fontSize=9, leading=11.5),
    "small": ParagraphStyle("small", parent=_STYLES["BodyText"], fontSize=7, leading=8.6),
    "cell": ParagraphStyle("cell", parent=_STYLES["BodyText"], fontSize=7.2, leading=8.6),
    "centre": ParagraphStyle("centre", parent=_STYLES["BodyText"], fontSize=10, alignment=TA_CENTER),
}
GRID = [("GRID", (0, 0), (-1, -1), 0.4, colors.grey), ("VALIGN", (0, 0), (-1, -1), "TOP"),
        ("FONTSIZE", (0, 0), (-1, -1), 7.2), ("LEADING", (0, 0), (-1, -1), 8.6),
        ("TOPPADDING", (0, 0), (-1, -1), 2), ("BOTTOMPADDING", (0, 0), (-1, -1), 2)]
HEAD = [("BACKGROUND", (0, 0), (-1, 0), colors.HexColor("#dde3ea")), ("FONTNAME", (0, 0), (-1, 0), "Helvetica-Bold")]


def _p(text: object, style: str = "cell") -> Paragraph:
    return Paragraph(str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"), S[style])


def _q(x: float) -> str:
    return f"{x:,.2f}" if abs(x) < 100 else f"{x:,.1f}"


def _table(rows: list[list[object]], widths: list[float], extra: list | None = None, repeat: int = 1) -> Table:
    t = Table(rows, colWidths=widths, repeatRows=repeat)
    t.setStyle(TableStyle(GRID + HEAD + (extra or [])))
    return t


def _numbered(footer: str, counts: list[int]) -> type:
    class NumberedCanvas(rl_canvas.Canvas):
        """Writes "page n of N" once all pages are known (reportlab's two-pass page numbering)."""

        def __init__(self, *args: object, **kwargs: object) -> None:
            super().__init__(*args, **kwargs)
            self._saved: list[dict] = []

        def showPage(self) -> None:
            self._saved.append(dict(self.__dict__))
            self._startPage()

        def save(self) -> None:
            total = len(self._saved)
            for state in self._saved:
                self.__dict__.update(state)
                self.setFont("Helvetica", 7)
                self.setFillColor(colors.grey)
                self.drawString(MARGIN, 0.4 * inch, footer)
                self.drawRightString(PAGE_W - MARGIN, 0.4 * inch, f"page {self._pageNumber} of {total}")
                super().showPage()
            counts.append(total)
            super().save()

    return NumberedCanvas


def _cover(r: Report) -> list:
    b, i = r.bridge, r.inspection_info
    counts = r.counts()
    worst = max((s.soundness for s in r.states), default=1)
    worst_cs = max((f.condition_state for f in r.findings), default=1)
    rows = [["Bridge", f"{b.get('name') or '-'} ({b.get('bridge_id')})"],
            ["Road carried", b.get("road_name") or "-"], ["Jurisdiction", b.get("jurisdiction") or "-"],
            ["Inspection", f"{i.get('type_name')}, {i.get('time_text')}"],
            ["Inspectors", ", ".join(i.get("inspectors") or []) or "-"],
            ["Findings", ", ".join(f"{n} {CLASS_NAMES.get(c, c).lower()}" for c, n in sorted(counts.items())) or "none"],
            ["Worst condition state", f"CS{worst_cs}" if r.findings else "CS1"],
            ["Worst MLIT soundness", SOUNDNESS_NAMES[worst]], ["Report generated", r.generated.strftime("%Y-%m-%d %H:%M UTC")],
            ["Inspection record", r.inspection]]  # fmt: skip
    t = Table([[_p(a, "body"), _p(v, "body")] for a, v in rows], colWidths=[1.8 * inch, BODY_W - 1.8 * inch])
    t.setStyle(TableStyle([("GRID", (0, 0), (-1, -1), 0.4, colors.grey), ("VALIGN", (0, 0), (-1, -1), "TOP"),
                           ("BACKGROUND", (0, 0), (0, -1), colors.HexColor("#eef1f5"))]))
    out = [Spacer(1, 1.2 * inch), Paragraph("Bridge Inspection Report", S["title"]),
           Paragraph(str(b.get("name") or b.get("bridge_id")), S["centre"]), Spacer(1, 0.4 * inch), t,
           Spacer(1, 0.3 * inch),
           _p("Element condition states follow the AASHTO Manual for Bridge Element Inspection (CS1 good, CS2 fair, "
              "CS3 poor, CS4 severe); soundness levels follow the Japanese MLIT periodic inspection guidelines "
              "(I sound, II preventive maintenance, III early action, IV emergency action). Findings were detected "
              "from drone images and mapped in 3D; those reviewed by an inspector are marked.", "small")]
    if r.warnings:
        out += [Spacer(1, 0.15 * inch), _p("Notes: " + "; ".join(r.warnings), "small")]
    return out


def _identification(r: Report) -> list:
    """The header block of seed 002's form: start and end points, ids, names, remarks."""
    b, i = r.bridge, r.inspection_info

    def point(key: str) -> str:
        p = b.get(key)
        return f"{p[0]:.6f}, {p[1]:.6f}" if p else "-"

    rows = [["Start point (lat, lon)", point("start_point"), "End point (lat, lon)", point("end_point")],
            ["Bridge ID", b.get("bridge_id") or "-", "Bridge code", b.get("bridge_code") or "-"],
            ["Bridge name", b.get("name") or "-", "Road name", b.get("road_name") or "-"],
            ["Jurisdiction", b.get("jurisdiction") or "-", "FHWA state code", b.get("state_code") or "-"],
            ["Spans", b.get("span_count") or "-", "Year built", b.get("year_built") or "-"],
            ["Inspection type", i.get("type_name"), "Inspection date", i.get("time_text")],
            ["Inspectors", ", ".join(i.get("inspectors") or []) or "-", "Conditions", i.get("conditions") or "-"],
            ["Remarks", i.get("remarks") or "-", "Units", "US customary" if r.us else "metric"]]
    w = BODY_W / 4
    t = Table([[_p(c) for c in row] for row in rows], colWidths=[w * 0.8, w * 1.2, w * 0.8, w * 1.2])
    t.setStyle(TableStyle(GRID + [("BACKGROUND", (0, 0), (0, -1), colors.HexColor("#eef1f5")),
                                  ("BACKGROUND", (2, 0), (2, -1), colors.HexColor("#eef1f5"))]))
    return [Paragraph("Bridge and inspection identification", S["h1"]), t, Spacer(1, 10)]


def _conditions(r: Report) -> list:
    head: list[Any] = ["Element #", "Member", "Span", "Unit", "Total", "CS1", "CS2", "CS3", "CS4", "MLIT"]
    rows: list[list[Any]] = [head]
    extra = []
    for row in r.quantity_rows():
        indent = "    " if row["level"] else ""
        number = row["number"] or "-"
        cs = [_q(q) if q else "-" for q in row["cs"]]
        rows.append([f"{indent}{number}", _p(("  " if row["level"] else "") + str(row["name"])), row["span"] or "-",
                     row["unit"], _q(row["total"]), *cs, row["soundness"]])
        if row["level"]:
            extra.append(("TEXTCOLOR", (0, len(rows) - 1), (-1, len(rows) - 1), colors.HexColor("#555555")))
            extra.append(("BACKGROUND", (0, len(rows) - 1), (-1, len(rows) - 1), colors.HexColor("#f7f7f7")))
    w = [0.65, 2.15, 0.4, 0.4, 0.75, 0.65, 0.6, 0.6, 0.55, 0.45]
    widths = [x * inch * BODY_W / (sum(w) * inch) for x in w]
    extra.append(("ALIGN", (4, 1), (8, -1), "RIGHT"))
    out = [Paragraph("Element condition states (AASHTO MBEI)", S["h1"]),
           _p("One row per member with its total quantity and the quantity in each condition state "
              "(CS1+CS2+CS3+CS4 = total); the indented rows are its defect elements. MLIT: soundness level of the "
              f"member. Crack-width limits: CS2 from {r.limits.cs2_min_mm:g} mm, CS3 from {r.limits.cs3_min_mm:g} mm.",
              "small"), Spacer(1, 4), _table(rows, widths, extra)]
    if r.fhwa_rows:
        trows: list[list[object]] = [["Element #", "Parent #", "Name", "Total", "CS1", "CS2", "CS3", "CS4"]]
        from .elements import ELEMENT_KINDS

        for fr in r.fhwa_rows:
            name = DEFECT_KINDS[fr.number].name if fr.number in DEFECT_KINDS else ELEMENT_KINDS[fr.number].name
            trows.append([fr.number, fr.parent or "-", _p(name), fr.total, *fr.cs])
        tw = [0.7, 0.7, 2.6, 0.8, 0.7, 0.7, 0.7, 0.7]
        out += [Spacer(1, 8), Paragraph("Element totals as submitted to FHWA (whole ft, sq ft, each)", S["h2"]),
                _table(trows, [x * BODY_W / sum(tw) for x in tw], [("ALIGN", (3, 1), (-1, -1), "RIGHT")])]
    legend: list[list[Any]] = [[_p("Defect"), _p("CS1"), _p("CS2"), _p("CS3"), _p("CS4")]]
    used = sorted({d.number for s in r.states for d in s.defects})
    for n in used:
        k = DEFECT_KINDS[n]
        legend.append([_p(f"{n} {k.name}"), *[_p(t) for t in k.states]])
    if used:
        out += [CondPageBreak(2 * inch), Paragraph("What each condition state means (our paraphrase of the MBEI)", S["h2"]),
                _table(legend, [BODY_W * f for f in (0.16, 0.16, 0.24, 0.24, 0.2)])]
    return out


def _findings_list(r: Report) -> list:
    rows: list[list[object]] = [["Finding", "Class", "Member", "Span", "Lat, lon", "Size", "CS", "Conf.", "Change"]]
    for f in r.findings:
        m = r.change(f)
        pos = f"{f.wgs84[0]:.6f}, {f.wgs84[1]:.6f}" if f.wgs84 else "-"
        e = r.element_of(f)
        link = r.viewer_urls.get(f.finding_id)
        fid = Paragraph(f'<link href="{link}" color="blue">{f.finding_id}</link>', S["cell"]) if link else f.finding_id
        change = "-" if m is None else (m.change + (f" ({m.previous_id})" if m.previous_id else ""))
        rows.append([fid, _p(CLASS_NAMES.get(f.cls, f.cls)), _p(r.element_name(f.element_id)),
                     (e.element.span if e else 0) or "-", _p(pos), _p(r.size(f)), f"CS{f.condition_state}",
                     f"{f.confidence:.2f}" + ("*" if f.reviewed_by else ""), _p(change)])
    w = [0.55, 0.95, 1.2, 0.35, 1.05, 1.55, 0.35, 0.45, 0.75]
    return [Paragraph("Findings", S["h1"]),
            _p("Positions in WGS84; * reviewed by an inspector (pin). Finding ids link to the 3D viewer.", "small"),
            Spacer(1, 4), _table(rows, [x * BODY_W / sum(w) for x in w])]


def _photo_form(r: Report) -> list:
    """Damage photograph form after seed 002 Fig. 2: per finding its identification and two photos."""
    out: list = [PageBreak(), Paragraph("Damage photographs (data recording format, damage photograph)", S["h1"])]
    photo_w = (BODY_W - 12) / 2
    for f in r.findings:
        m = r.change(f)
        e = r.element_of(f)
        prev = "-" if m is None else (f"{m.change}, previously {m.previous_id}" if m.previous_id else m.change)
        info: list[list[Any]] = [["Photo #", ", ".join(p.image_id for p in r.photos.get(f.finding_id, [])) or "no photo",
                 "Span #", (e.element.span if e else 0) or "-"],
                ["Member name", r.element_name(f.element_id), "Element # / defect #",
                 f"{(e.element.number if e else 0) or 'agency'} / {r.defect_number(f) or '-'}"],
                ["Damage type", CLASS_NAMES.get(f.cls, f.cls), "Damage level", f"CS{f.condition_state}"],
                ["Size", r.size(f), "Previous damage level", prev],
                ["Memo", f.note or "-", "Finding", f.finding_id + (f" (reviewed by {f.reviewed_by})" if f.reviewed_by else "")]]
        w = BODY_W / 4
        t = Table([[_p(c) for c in row] for row in info], colWidths=[w * 0.7, w * 1.5, w * 0.8, w])
        t.setStyle(TableStyle(GRID + [("BACKGROUND", (0, 0), (0, -1), colors.HexColor("#eef1f5")),
                                      ("BACKGROUND", (2, 0), (2, -1), colors.HexColor("#eef1f5"))]))
        cells = []
        for p in r.photos.get(f.finding_id, [])[:2]:
            img = ImageReader(io.BytesIO(p.jpeg))
            iw, ih = img.getSize()
            h = min(photo_w * ih / iw, 2.6 * inch)
            cells.append([Image(io.BytesIO(p.jpeg), width=h * iw / ih, height=h),
                          _p(f"{p.image_id}: {p.gsd_mm_per_px:.1f} mm/px, {p.angle_deg:.0f} deg off the normal", "small")])
        block = [t]
        if cells:
            while len(cells) < 2:
                cells.append(["", ""])
            pt = Table([[cells[0][0], cells[1][0]], [cells[0][1], cells[1][1]]], colWidths=[photo_w + 6] * 2)
            pt.setStyle(TableStyle([("ALIGN", (0, 0), (-1, -1), "CENTER"), ("VALIGN", (0, 0), (-1, -1), "MIDDLE")]))
            block.append(pt)
        out += [KeepTogether(block), Spacer(1, 10)]
    return out


def _images(r: Report) -> list:
    out: list = []
    for img in r.images:
        reader = ImageReader(io.BytesIO(img.png))
        iw, ih = reader.getSize()
        w = BODY_W
        h = w * ih / iw
        if h > PAGE_H - 3 * inch:
            h = PAGE_H - 3 * inch
            w = h * iw / ih
        out += [PageBreak(), Paragraph(img.title, S["h1"]), Image(io.BytesIO(img.png), width=w, height=h)]
        if img.caption:
            out.append(_p(img.caption, "small"))
    return out


def _comparison(r: Report) -> list:
    c = r.comparison
    if c is None:
        return []
    counts = {k: sum(1 for m in c.matches.values() if m.change == k) for k in ("new", "unchanged", "grown")}
    out: list = [PageBreak(), Paragraph("Comparison with the previous inspection", S["h1"]),
                 _p(f"Previous inspection {c.previous_inspection}: {counts['new']} new, {counts['unchanged']} unchanged, "
                    f"{counts['grown']} grown; {len(c.not_found)} previous finding(s) not found again"
                    + (f" ({', '.join(c.not_found)})" if c.not_found else "") + ".", "body")]
    grown = [f for f in r.findings if (m := r.change(f)) is not None and m.change in ("grown", "new")]
    if grown:
        from .comparison import growth_text

        rows: list[list[object]] = [["Finding", "Class", "Member", "Change", "Previous", "Growth"]]
        for f in grown:
            m = r.change(f)
            assert m is not None
            rows.append([f.finding_id, CLASS_NAMES.get(f.cls, f.cls), _p(r.element_name(f.element_id)), m.change,
                         m.previous_id or "-", _p(growth_text(m.growth, us=r.us) or "-")])
        w = [0.6, 0.9, 1.6, 0.7, 0.7, 2.6]
        out += [Spacer(1, 4), _table(rows, [x * BODY_W / sum(w) for x in w])]
    worse = [ch for ch in c.changes if ch.worsened]
    if worse:
        rows = [["Member", "Element #", "CS2-4 before", "CS2-4 now", "MLIT before", "MLIT now"]]
        for ch in worse:
            rows.append([_p(r.element_name(ch.element_id)), ch.number, _q(sum(ch.previous[1:])), _q(sum(ch.current[1:])),
                         SOUNDNESS_NAMES.get(ch.previous_soundness, "-"), SOUNDNESS_NAMES.get(ch.soundness, "-")])
        w = [2.2, 0.8, 1.0, 1.0, 0.8, 0.8]
        out += [Spacer(1, 8), Paragraph("Members whose condition worsened (quantities in SI units: m, m2, each)", S["h2"]),
                _table(rows, [x * BODY_W / sum(w) for x in w])]
    return out


def _appendix(r: Report) -> list:
    out: list = [PageBreak(), Paragraph("Appendix: data quality", S["h1"])]
    q = r.appendix.get("flight_plan_quality")
    if q:
        rows: list[list[Any]] = [["Metric", "Not met", "Acceptable", "Satisfactory"]]
        for metric in ("visibility", "redundancy", "resolution", "orientation"):
            m = q.get(metric)
            if isinstance(m, dict):
                rows.append([metric] + [f"{m.get(k, {}).get('count', 0)} ({m.get(k, {}).get('percent', 0):.1f} %)"
                                        for k in ("not_met", "acceptable", "satisfactory")])
        out += [Paragraph("Flight-plan quality (pre-flight evaluation, seed 002 Table 4)", S["h2"]),
                _p(f"{q.get('element_count', '-')} evaluation elements, {q.get('frame_count', '-')} frames.", "small"),
                _table(rows, [BODY_W * f for f in (0.28, 0.24, 0.24, 0.24)]), Spacer(1, 8)]
    else:
        out.append(_p("Flight-plan quality: no evaluation was given.", "body"))
    s = r.appendix.get("sfm_quality")
    if s:
        keys = [("registered_image_count", "registered images"), ("total_image_count", "images"),
                ("model_count", "models"), ("mean_reprojection_error_px", "mean reprojection error, px"),
                ("mean_track_length", "mean track length"), ("gps_rmse_m", "GPS RMSE, m"), ("dense_backend", "dense")]
        rows = [["Quantity", "Value"]] + [[label, _p(s.get(k, "-"))] for k, label in keys if k in s]
        out += [Paragraph("3D reconstruction quality (sfm)", S["h2"]), _table(rows, [BODY_W * 0.4, BODY_W * 0.6])]
        if s.get("warnings"):
            out.append(_p("Warnings: " + "; ".join(str(w) for w in s["warnings"]), "small"))
    else:
        out.append(_p("3D reconstruction quality: no sfm quality report was given.", "body"))
    return out


def render_pdf(r: Report, progress: Callable[[str], None] | None = None) -> tuple[bytes, int]:
    """The PDF and its page count."""
    # Binary image streams: reportlab's pure-Python ASCII85 encoding of the photos took most of the build time.
    rl_config.useA85 = 0
    buf = io.BytesIO()
    footer = f"{r.bridge.get('bridge_id')} - {r.bridge.get('name') or ''} - {r.inspection_info.get('time_text')}"
    doc = SimpleDocTemplate(buf, pagesize=letter, leftMargin=MARGIN, rightMargin=MARGIN, topMargin=MARGIN,
                            bottomMargin=0.75 * inch, title=f"Bridge inspection report {r.bridge.get('bridge_id')}",
                            author="bridgeinspect reporter")
    story = _cover(r) + [PageBreak()] + _identification(r) + _conditions(r) + [PageBreak()] + _findings_list(r)
    if progress:
        progress("tables")
    story += _photo_form(r) + _images(r) + _comparison(r) + _appendix(r)
    counts: list[int] = []
    doc.build(story, canvasmaker=_numbered(footer, counts))
    return buf.getvalue(), counts[-1] if counts else 0
