// Measurement (distance, polyline, area on the cloud), pins (place, edit, delete; stored through the API),
// orthoviews and report, and the bridge timeline.
import { $, api, el, fail, formatArea, formatLength, imageUrl, state, viewerPath } from "./api.js";
import { CLASS_COLOURS } from "./scene3d.js";

const CLASSES = ["OBJECT_CLASS_UNSPECIFIED", "OBJECT_CLASS_CRACK", "OBJECT_CLASS_SPALL", "OBJECT_CLASS_EXPOSED_REBAR",
  "OBJECT_CLASS_EFFLORESCENCE", "OBJECT_CLASS_CORROSION", "OBJECT_CLASS_BOLT", "OBJECT_CLASS_MISSING_BOLT"];
const KIND = { distance: "MEASUREMENT_KIND_DISTANCE", polyline: "MEASUREMENT_KIND_POLYLINE", area: "MEASUREMENT_KIND_AREA" };

export function measureValue(kind, pts) {
  const d = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  if (kind === "area") {  // vector area about the centroid, as the gateway computes it
    const c = [0, 1, 2].map((k) => pts.reduce((s, p) => s + p[k], 0) / pts.length);
    const q = pts.map((p) => p.map((x, k) => x - c[k])), s = [0, 0, 0];
    q.forEach((a, i) => { const b = q[(i + 1) % q.length]; s[0] += a[1] * b[2] - a[2] * b[1]; s[1] += a[2] * b[0] - a[0] * b[2]; s[2] += a[0] * b[1] - a[1] * b[0]; });
    return 0.5 * Math.hypot(...s);
  }
  let sum = 0; for (let i = 1; i < pts.length; i++) sum += d(pts[i - 1], pts[i]);
  return sum;
}

export class Measure {
  constructor(scene3d) { this.s = scene3d; this.kind = null; this.points = []; }
  start(kind) { this.kind = kind; this.points = []; this.s.drawMeasurement([], false); this.show(); }
  stop() { this.kind = null; this.show(); }
  add(p) {
    if (this.kind === "distance" && this.points.length === 2) this.points = [];
    this.points.push(p); this.s.drawMeasurement(this.points, this.kind === "area"); this.show();
  }
  value() {
    const need = { distance: 2, polyline: 2, area: 3 }[this.kind];
    return this.kind && this.points.length >= need ? measureValue(this.kind, this.points) : null;
  }
  show() {
    const v = this.value();
    $("measure-value").textContent = !this.kind ? "" : v === null ? `${this.kind}: pick ${this.points.length ? "more" : "points"} on the cloud`
      : `${this.kind}: ${this.kind === "area" ? formatArea(v) : formatLength(v)} (${this.points.length} points)`;
    $("measure-value").dataset.metres = v === null ? "" : String(v);
  }
  asPinMeasurement() {
    return this.value() === null ? null : { kind: KIND[this.kind], points_enu: this.points.map(([x, y, z]) => ({ x, y, z })) };
  }
}

export class Pins {
  constructor(scene3d) { this.s = scene3d; this.items = []; this.editing = null; this.draft = null;
    const sel = $("pin-class"); CLASSES.forEach((c) => sel.append(el("option", { value: c }, c.replace("OBJECT_CLASS_", "").toLowerCase())));
    $("pin-save").onclick = () => this.save().catch(fail);
    $("pin-cancel").onclick = () => this.closeForm();
    $("pin-delete").onclick = () => this.remove().catch(fail);
  }
  path(suffix = "") { return `/v1/${state.inspection.name}/pins${suffix}`; }
  async refresh() {
    this.items = (await api("GET", this.path("?page_size=1000"))).pins || [];
    const list = $("pins"); list.innerHTML = "";
    for (const p of this.items) list.append(el("li", { class: "pin-item", onclick: () => this.openForm(p) },
      `${p.display_name || p.name.split("/").pop()} · CS${p.condition_state || "-"}`, el("div", { class: "small" },
      `${(p.object_class || "OBJECT_CLASS_UNSPECIFIED").replace("OBJECT_CLASS_", "").toLowerCase()}${p.image_id ? " · on " + p.image_id : ""}${p.measurement ? " · " + measureText(p.measurement) : ""}`)));
    this.s.addMarkers("pins", this.items.map((p) => ({ position: [p.position_enu.x || 0, p.position_enu.y || 0, p.position_enu.z || 0],
      colour: CLASS_COLOURS[p.object_class || "OBJECT_CLASS_UNSPECIFIED"], radius: 0.03 })), { lines: false });
  }
  place(draft) { this.draft = draft; this.openForm(null); }
  openForm(pin) {
    this.editing = pin; $("pin-form").hidden = false; $("pin-delete").hidden = !pin;
    $("pin-title").value = pin ? pin.display_name || "" : ""; $("pin-note").value = pin ? pin.note || "" : "";
    $("pin-class").value = pin ? pin.object_class || CLASSES[0] : CLASSES[0];
    $("pin-cs").value = String(pin ? pin.condition_state || 0 : 0);
    $("pin-finding").value = pin ? pin.finding_ref || "" : "";
    $("pin-action").value = pin ? pin.action || "PIN_ACTION_UNSPECIFIED" : "PIN_ACTION_UNSPECIFIED";
    const at = pin ? pin.position_enu : { x: this.draft.position[0], y: this.draft.position[1], z: this.draft.position[2] };
    $("pin-where").textContent = `at ${(at.x || 0).toFixed(3)}, ${(at.y || 0).toFixed(3)}, ${(at.z || 0).toFixed(3)} m` +
      (pin && pin.image_id ? ` · photo ${pin.image_id}` : this.draft && this.draft.image_id ? ` · photo ${this.draft.image_id}` : "");
  }
  closeForm() { $("pin-form").hidden = true; this.editing = null; this.draft = null; }
  async save() {
    const body = { display_name: $("pin-title").value, note: $("pin-note").value, object_class: $("pin-class").value,
                   condition_state: Number($("pin-cs").value), finding_ref: $("pin-finding").value.trim(),
                   action: $("pin-action").value };
    if (this.editing) {
      await api("PATCH", `/v1/${this.editing.name}?update_mask=display_name,note,object_class,condition_state,finding_ref,action`, body);
    } else {
      const d = this.draft;
      Object.assign(body, { position_enu: { x: d.position[0], y: d.position[1], z: d.position[2] } });
      if (d.image_id) Object.assign(body, { image_id: d.image_id, image_x_px: d.u, image_y_px: d.v });
      if (d.measurement) body.measurement = d.measurement;
      await api("POST", this.path(), body);
    }
    this.closeForm(); await this.refresh();
  }
  async remove() { await api("DELETE", `/v1/${this.editing.name}`); this.closeForm(); await this.refresh(); }
}

function measureText(m) {
  const v = m.value || 0;
  return m.kind === "MEASUREMENT_KIND_AREA" ? formatArea(v) : formatLength(v);
}

export async function showOrthoviewsAndReport(scene) {
  const box = $("ortho"); box.innerHTML = "";
  const layer = (id) => scene.layers.find((l) => l.id === id);
  const ortho = layer("orthoviews");
  if (!ortho || !ortho.available) box.append(el("p", { class: "small" }, ortho ? ortho.reason : "not available"));
  else for (const a of ortho.artifacts) {
    const img = el("img", { class: "ortho", alt: a.display_name }); box.append(el("figure", {}, img, el("figcaption", {}, a.display_name)));
    imageUrl(viewerPath(`/files/${a.artifact}`)).then((u) => { img.src = u; }).catch(fail);
  }
  const rep = $("report"); rep.innerHTML = "";
  const report = layer("report");
  if (!report || !report.available) rep.append(el("p", { class: "small" }, report ? report.reason : "not available"));
  else {
    const got = await api("GET", viewerPath("/layers/report"));
    const findings = (got.document && got.document.findings) || [];
    rep.append(el("p", {}, `${findings.length} findings`));
    for (const f of findings) rep.append(el("div", { class: "small" }, `${f.finding_id || ""} ${f.source_id || ""} ${f.object_class || ""}`));
    for (const a of report.artifacts.filter((x) => x.role !== "report_json")) {
      rep.append(el("a", { href: "#", onclick: async (ev) => { ev.preventDefault(); window.open(await imageUrl(viewerPath(`/files/${a.artifact}`))); } }, a.display_name), " ");
    }
  }
  const pins = await api("GET", viewerPath("/report-pins"));
  $("report-pins").textContent = JSON.stringify(pins, null, 1);
}

export async function showTimeline() {
  const box = $("timeline"); box.innerHTML = "";
  const t = await api("GET", `/v1/${state.bridge.name}/viewer/timeline`);
  for (const col of t.inspections) {
    const div = el("div", { class: "tl-col" + (col.inspection === state.inspection.name ? " sel" : "") },
      el("h3", {}, col.display_name || col.inspection.split("/").pop()),
      el("div", { class: "small" }, `${col.time} · ${col.state.replace("INSPECTION_STATE_", "")}`),
      el("div", { class: "small" }, `new ${col.counts.new} · unchanged ${col.counts.unchanged} · grown ${col.counts.grown}`));
    for (const f of col.findings) div.append(el("div", { class: `tl-item ${f.change}` }, `${f.change} · ${f.kind} ${f.finding_id}`));
    if (!col.findings.length) div.append(el("div", { class: "small" }, "no findings"));
    box.append(div);
  }
}
