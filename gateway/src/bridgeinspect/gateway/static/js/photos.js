// The photo overlay: the photos that see a clicked point, ranked by resolution and angle (Table 4), each opened
// with its detections and the point's projection drawn; step through them; measure and pin on the photo
// through the camera model onto the mesh.
import { $, api, el, fail, formatLength, imageUrl, viewerPath } from "./api.js";

export class PhotoPanel {
  constructor({ onPoint, onPin }) {
    this.hits = []; this.index = 0; this.detections = null; this.mode = "view"; this.picked = [];
    this.onPoint = onPoint; this.onPin = onPin;
    this.canvas = $("photo-canvas"); this.ctx = this.canvas.getContext("2d"); this.image = new Image();
    $("photo-prev").onclick = () => this.step(-1);
    $("photo-next").onclick = () => this.step(1);
    $("photo-measure").onclick = () => { this.mode = this.mode === "measure" ? "view" : "measure"; this.picked = []; this.draw(); };
    $("photo-pin").onclick = () => { this.mode = this.mode === "pin" ? "view" : "pin"; this.draw(); };
    this.canvas.addEventListener("click", (ev) => this.click(ev).catch(fail));
  }

  async setDetections(layer) {
    this.detections = new Map();
    const doc = layer && layer.available ? layer.document : null;
    for (const img of (doc && (doc.images || doc.image_detections)) || []) this.detections.set(img.image_id, img.detections || []);
  }

  async showPoint(point, normal, cloud) {
    const q = new URLSearchParams({ at: point.join(","), limit: "40" });
    if (normal) q.set("normal", normal.join(","));
    if (cloud) q.set("cloud", cloud);
    const res = await api("GET", viewerPath(`/photos?${q}`));
    this.point = point; this.hits = res.photos; this.index = 0;
    const list = $("photo-list"); list.innerHTML = "";
    if (!this.hits.length) { list.append(el("li", {}, "no photo sees this point")); this.clear(); return res; }
    this.hits.forEach((h, i) => list.append(el("li", { class: "photo-item", onclick: () => this.open(i) },
      `${i + 1}. ${h.image_id}`, el("span", { class: "small" },
        ` ${(h.gsd_m * 1000).toFixed(2)} mm/px (${h.resolution_class}), ${h.angle_deg === null ? "angle n/a" : h.angle_deg.toFixed(1) + "°"} (${h.orientation_class})`))));
    await this.open(0);
    return res;
  }

  clear() { this.ctx.clearRect(0, 0, this.canvas.width, this.canvas.height); $("photo-title").textContent = ""; }

  async step(delta) { if (this.hits.length) await this.open((this.index + delta + this.hits.length) % this.hits.length); }

  async open(i) {
    this.index = i; this.picked = [];
    const h = this.hits[i];
    [...$("photo-list").children].forEach((li, k) => li.classList.toggle("sel", k === i));
    $("photo-title").textContent = `${h.image_id} · ${i + 1} of ${this.hits.length} · ${(h.gsd_m * 1000).toFixed(2)} mm/px · ` +
      `${h.distance_m.toFixed(2)} m away${h.angle_deg === null ? "" : ` · ${h.angle_deg.toFixed(1)}° off the normal`}`;
    if (!h.artifact) { this.clear(); $("photo-title").textContent += " (image not stored)"; return; }
    const url = await imageUrl(viewerPath(`/files/${h.artifact}`));
    await new Promise((ok, bad) => { this.image.onload = ok; this.image.onerror = bad; this.image.src = url; });
    this.canvas.width = this.image.naturalWidth; this.canvas.height = this.image.naturalHeight;
    this.draw();
  }

  draw() {
    const h = this.hits[this.index];
    if (!h || !this.image.naturalWidth) return;
    const c = this.ctx, s = Math.max(1, this.canvas.width / 400);
    c.drawImage(this.image, 0, 0);
    const dets = this.detections ? this.detections.get(h.image_id) : null;
    $("photo-detections").textContent = this.detections === null || !this.detections.size
      ? "detections: not available (no detector output yet)" : `detections: ${(dets || []).length}`;
    c.lineWidth = 2 * s; c.font = `${12 * s}px sans-serif`;
    for (const d of dets || []) {
      const b = d.box || {};
      c.strokeStyle = "#ffea00"; c.strokeRect(b.x_min_px, b.y_min_px, b.x_max_px - b.x_min_px, b.y_max_px - b.y_min_px);
      c.fillStyle = "#ffea00"; c.fillText(`${(d.object_class || "").replace("OBJECT_CLASS_", "").toLowerCase()} ${(d.score || 0).toFixed(2)}`, b.x_min_px, b.y_min_px - 3 * s);
    }
    c.strokeStyle = "#00e5ff"; c.beginPath(); c.arc(h.u, h.v, 9 * s, 0, 2 * Math.PI); c.moveTo(h.u - 16 * s, h.v); c.lineTo(h.u + 16 * s, h.v);
    c.moveTo(h.u, h.v - 16 * s); c.lineTo(h.u, h.v + 16 * s); c.stroke();
    c.fillStyle = "#ff4081";
    for (const p of this.picked) { c.beginPath(); c.arc(p.u, p.v, 5 * s, 0, 2 * Math.PI); c.fill(); }
    $("photo-mode").textContent = { view: "", measure: "measure: click two points on the photo", pin: "pin: click on the photo" }[this.mode];
  }

  async click(ev) {
    if (this.mode === "view" || !this.hits.length) return;
    const r = this.canvas.getBoundingClientRect();
    const u = (ev.clientX - r.left) * this.canvas.width / r.width, v = (ev.clientY - r.top) * this.canvas.height / r.height;
    const h = this.hits[this.index];
    const res = await api("POST", viewerPath(`/photos/${encodeURIComponent(h.image_id)}:ray`), { u, v });
    if (!res.hit) { $("photo-mode").textContent = "the ray meets no surface"; return; }
    if (this.mode === "pin") { this.mode = "view"; this.draw(); this.onPin({ position: res.hit.position, image_id: h.image_id, u, v }); return; }
    this.picked.push({ u, v, p: res.hit.position });
    this.draw();
    if (this.picked.length === 2) {
      const [a, b] = this.picked.map((x) => x.p);
      const d = Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      $("photo-mode").textContent = `photo measurement (${res.surface}): ${formatLength(d)}`;
      $("photo-measure-value").textContent = formatLength(d);
      this.onPoint([a, b]);
      this.picked = [];
    }
  }
}
