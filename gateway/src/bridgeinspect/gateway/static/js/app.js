// The viewer's entry: tenant, bridges and inspections; the run with live progress (SSE); the 3D view and its
// layers; clicks routed to the photo overlay, the measurement tool or pins.
import { $, api, binary, el, fail, idOf, note, short, state, viewerPath } from "./api.js";
import { PhotoPanel } from "./photos.js";
import { CLASS_COLOURS, Scene3D, elementColour } from "./scene3d.js";
import { Measure, Pins, showOrthoviewsAndReport, showTimeline } from "./tools.js";
import { followEvents, refreshArtifacts, renderRun, watchRun } from "./run.js";

performance.mark("bi:modules-loaded");  // three.js and the viewer's modules are parsed by now
let view3d = null, measure = null, pins = null, photos = null;
let mode = "photo";
const hooks = { ready: false, layers: {}, lastPick: null, lastPhotos: null };
window.bi = hooks;

// The link's parameters: the hash (#tenant=…&key=…&bridge=…&inspection=…), or a report's finding link (the
// reporter's viewer_url: ?inspection=tenants/t/bridges/b/inspections/i&finding=F-001&x=…&y=…&z=…), which opens
// that inspection looking at the finding; the key then comes from the hash or this session.
function linkParams() {
  const hash = new URLSearchParams(location.hash.slice(1)), query = new URLSearchParams(location.search);
  const m = /^tenants\/([^/]+)\/bridges\/([^/]+)\/inspections\/([^/]+)$/.exec(query.get("inspection") || "");
  if (m) { hash.set("tenant", m[1]); hash.set("bridge", m[2]); hash.set("inspection", m[3]); }
  const at = ["x", "y", "z"].map((k) => Number(query.get(k)));
  const focus = m && ["x", "y", "z"].every((k) => query.has(k)) && at.every(Number.isFinite)
    ? { at, finding: query.get("finding") || "" } : null;
  return { hash, focus };
}

function fromHash() {
  const params = linkParams().hash;
  $("tenant").value = params.get("tenant") || sessionStorage.getItem("bi-tenant") || "";
  $("key").value = params.get("key") || sessionStorage.getItem("bi-key") || "";
}

function item(list, label, sub, onClick) {
  const li = el("li", {}, el("div", {}, label), el("div", { class: "small" }, sub));
  li.onclick = () => { [...list.children].forEach((c) => c.classList.remove("sel")); li.classList.add("sel"); onClick(); };
  list.append(li);
  return li;
}

async function openTenant() {
  state.tenant = $("tenant").value.trim(); state.key = $("key").value.trim();
  sessionStorage.setItem("bi-tenant", state.tenant); sessionStorage.setItem("bi-key", state.key);
  $("error").textContent = ""; $("bridges").innerHTML = "";
  const hash = linkParams().hash;
  const wantBridge = hash.get("bridge"), wantInspection = hash.get("inspection");
  // A link to an inspection opens it at once (the scene brings the bridge's units); the lists fill in beside it.
  if (wantBridge && wantInspection) {
    const bridgeName = `tenants/${state.tenant}/bridges/${wantBridge}`;
    state.bridge = { name: bridgeName };
    const name = `${bridgeName}/inspections/${wantInspection}`;
    const doc = api("GET", `/v1/${name}`);
    openInspection({ name }, doc).catch(fail);
  }
  try {
    const page = await api("GET", `/v1/tenants/${state.tenant}/bridges?page_size=200`);
    $("who").textContent = `tenants/${state.tenant}: ${(page.bridges || []).length} bridges`;
    for (const b of page.bridges || []) {
      const li = item($("bridges"), b.display_name, idOf(b.name) + (b.synthetic_twin ? " · digital twin" : ""), () => openBridge(b));
      if (wantBridge && idOf(b.name) === wantBridge) { li.classList.add("sel"); openBridge(b, wantInspection); }
    }
  } catch (err) { fail(err); }
}

function setBridge(bridge) {
  state.bridge = bridge; state.units = bridge.units === "UNIT_SYSTEM_US_CUSTOMARY" ? "us_customary" : "metric";
}

// Uploaded photos and the latest run's simulated capture of the twin are counted apart: both are photos.
function imageWords(inspection) {
  const uploaded = inspection.image_count || 0, simulated = inspection.simulated_image_count || 0;
  if (simulated && uploaded) return `${uploaded} uploaded + ${simulated} simulated images`;
  if (simulated) return `${simulated} simulated images`;
  return `${uploaded} images`;
}

async function openBridge(bridge, alreadyOpen = null) {
  if (!alreadyOpen) setBridge(bridge);
  $("inspections").innerHTML = "";
  try {
    const page = await api("GET", `/v1/${bridge.name}/inspections?page_size=200`);
    for (const i of page.inspections || []) {
      const li = item($("inspections"), i.display_name, `${idOf(i.name)} · ${(i.state || "").replace("INSPECTION_STATE_", "")} · ${imageWords(i)}`,
                      () => openInspection(i));
      if (alreadyOpen && idOf(i.name) === alreadyOpen) li.classList.add("sel");
    }
  } catch (err) { fail(err); }
}

// `pending`, when given, is the inspection's document still on its way: the scene (which needs only the name)
// loads beside it.
async function openInspection(inspection, pending = null) {
  state.inspection = inspection; hooks.ready = false;
  $("summary").textContent = inspection.name; $("start").disabled = false;
  if (state.stream) state.stream.abort();
  $("events").textContent = "";
  followEvents(inspection.name);
  const scene = openScene().catch(fail);
  if (pending) { inspection = await pending; state.inspection = inspection; }
  if (inspection.latest_run) { state.run = inspection.latest_run; watchRun(); } else { state.run = null; renderRun(null); }
  await scene;
  refreshArtifacts();
}

async function openScene() {
  const sc = await api("GET", viewerPath("/scene"));
  performance.mark("bi:scene");
  state.scene = sc; state.units = sc.units;
  $("units").textContent = sc.units === "us_customary" ? "feet" : "metres";
  if (!view3d) {
    try { view3d = new Scene3D($("view3d")); } catch (err) { $("layers").textContent = `3D view unavailable: ${err.message}`; return; }
    // Point budgets from the link (#budget=…&moving_budget=…), for a machine with a real GPU or a benchmark.
    const hash = linkParams().hash;
    if (hash.get("budget")) view3d.idleBudget = Number(hash.get("budget"));
    if (hash.get("moving_budget")) view3d.movingBudget = Number(hash.get("moving_budget"));
    if (hash.get("min_node_px")) view3d.minNodePx = Number(hash.get("min_node_px"));
    measure = new Measure(view3d); pins = new Pins(view3d);
    photos = new PhotoPanel({ onPoint: (pts) => view3d.drawMeasurement(pts, false), onPin: (d) => pins.place(d) });
    hooks.view = view3d; hooks.measure = measure; hooks.pins = pins; hooks.photos = photos;
    $("view3d").addEventListener("click", (ev) => clickCloud(ev).catch(fail));
  }
  const list = $("layers"); list.innerHTML = "";
  for (const layer of sc.layers) {
    const box = el("input", { type: "checkbox", id: `layer-${layer.id}`, "data-layer": layer.id });
    box.checked = layer.available && !["mesh", "plan_quality"].includes(layer.id);
    box.disabled = !layer.available;
    box.onchange = () => toggle(layer.id, box.checked).catch(fail);
    list.append(el("li", {}, el("label", {}, box, ` ${layer.title}`),
                   layer.available ? "" : el("div", { class: "small na", id: `na-${layer.id}` }, layer.reason)));
    hooks.layers[layer.id] = { available: layer.available, loaded: false, shown: false };
  }
  const clouds = (sc.layers.find((l) => l.id === "cloud") || {}).artifacts || [];
  const pick = $("cloud-select"); pick.innerHTML = "";
  for (const c of clouds) pick.append(el("option", { value: c.artifact }, `${c.display_name} (${c.role})`));
  pick.onchange = () => loadCloud(pick.value).catch(fail);
  $("colour").disabled = !clouds.length;
  const pinsLoaded = pins.refresh();
  if (clouds.length) await loadCloud(clouds[0].artifact);
  await pinsLoaded;
  for (const layer of sc.layers) if ($(`layer-${layer.id}`).checked && layer.id !== "cloud") await toggle(layer.id, true);
  photos.setDetections(await api("GET", viewerPath("/layers/detections")));
  const { focus } = linkParams();
  if (focus) await lookAtFinding(focus, clouds.length ? clouds[0].artifact : "");
  hooks.ready = true;
}

// The finding seen from where its best photo was taken (pulled back to 1.5 m at least): a surface between an
// arbitrary viewpoint and the finding would hide it. The marker is drawn over everything.
async function lookAtFinding(focus, cloud) {
  const [x, y, z] = focus.at;
  let eye = [x + 1.6, y - 3.2, z + 1.8];
  const seen = await api("GET", viewerPath(`/photos?at=${x},${y},${z}&limit=1${cloud ? `&cloud=${cloud}` : ""}`));
  if (seen.photos.length) {
    const c = seen.photos[0].centre, d = Math.hypot(c[0] - x, c[1] - y, c[2] - z), k = Math.max(1, 1.5 / (d || 1));
    eye = [x + (c[0] - x) * k, y + (c[1] - y) * k, z + (c[2] - z) * k];
    focus.photo = seen.photos[0].image_id;
  }
  view3d.lookAt(focus.at, eye);
  view3d.addMarkers("finding", [{ position: focus.at, colour: 0xffea00, radius: 0.02, onTop: true }], { lines: false });
  note(`finding ${focus.finding} at ${focus.at.map((v) => v.toFixed(3)).join(", ")} m` +
       (focus.photo ? `, seen from ${focus.photo}` : ""));
  hooks.focus = focus;
}

async function loadCloud(artifact) {
  note("building the cloud's tiles (once per cloud)…");
  // The root tile's name is always "r": once the tiles exist it comes in beside the build request.
  const rootFetch = binary(viewerPath(`/clouds/${artifact}/nodes/r`));
  rootFetch.catch(() => null);
  for (;;) {
    const st = await api("POST", viewerPath(`/clouds/${artifact}:tiles`));
    if (st.error) throw new Error(`tile build failed: ${st.error.message}`);
    if (st.done) {
      performance.mark("bi:tiles-ready");
      await view3d.setCloud(artifact, st.octree, rootFetch);
      const hasEl = st.octree.has_elements && Object.keys(state.scene.elements || {}).length;
      for (const opt of $("colour").options) opt.disabled = (opt.value === "element" || opt.value === "component") && !hasEl;
      view3d.setColourMode($("colour").value === "rgb" || hasEl ? $("colour").value : "rgb", state.scene.elements);
      note(`${st.octree.point_count.toLocaleString()} points in ${st.octree.nodes.length} tiles (depth ${st.octree.depth})`);
      hooks.layers.cloud = { available: true, loaded: true, shown: true, points: st.octree.point_count };
      return st.octree;
    }
    note(`building tiles: ${st.stage} ${Math.round(st.percent)} %`);
    await new Promise((r) => setTimeout(r, 700));
  }
}

async function toggle(id, on) {
  const h = hooks.layers[id];
  if (on && !h.loaded) { await loadLayer(id); h.loaded = true; }
  view3d.show(id, on); h.shown = on;
}

async function loadLayer(id) {
  const art = (state.scene.layers.find((l) => l.id === id) || {}).artifacts || [];
  if (id === "cloud") { view3d.show("cloud", true); return; }
  if (id === "mesh") { await view3d.addMesh(id, art[0].artifact, { colour: 0xb0bec5 }); return; }
  if (id === "twin_mesh") { await view3d.addMesh(id, art[0].artifact, { opacity: 0.6, byElement: (e) => elementColour(e) }); return; }
  if (id === "plan_quality") {
    const which = $("quality-metric").value;
    const a = art.find((x) => x.role === `quality_${which}_ply`) || art[0];
    await view3d.addMesh(id, a.artifact); return;
  }
  // Shown elsewhere: orthoviews and the report in their tab, detections on the photos, components as a colour.
  if (["orthoviews", "report", "detections", "components"].includes(id)) return;
  const got = await api("GET", viewerPath(`/layers/${id}`));
  if (id === "cameras") view3d.addCameras(got.cameras);
  else if (id === "flight_plan") view3d.addFlightPlan(got);
  else if (id === "missing_bolts") view3d.addMarkers(id, got.items.map((m) => ({ ...m, colour: m.kind === "missing_bolt" ? 0xd50000 : 0xff9100, radius: 0.012 })));
  else if (id === "bolts") view3d.addMarkers(id, ((got.document || {}).objects || []).map((o) => ({ position: [o.centre_enu.x, o.centre_enu.y, o.centre_enu.z], colour: CLASS_COLOURS.OBJECT_CLASS_BOLT, radius: 0.01 })));
  else if (id === "defects") view3d.addMarkers(id, ((got.document || {}).defects || []).map((d) => ({ position: [d.centroid_enu.x, d.centroid_enu.y, d.centroid_enu.z], colour: CLASS_COLOURS[d.object_class], outline: (d.outline && d.outline.vertices || []).map((v) => [v.x, v.y, v.z]) })));
}

async function clickCloud(ev) {
  if (!view3d || !view3d.cloudArtifact) return;
  const hit = await view3d.pickAt(ev.clientX, ev.clientY, Number($("pick-radius").value));
  hooks.lastPick = hit;
  if (!hit) { note("no point under the cursor"); return; }
  note(`picked ${hit.position.map((x) => x.toFixed(4)).join(", ")} (${hit.method}, ${hit.support} points)`);
  if (mode === "measure") measure.add(hit.position);
  else if (mode === "pin") pins.place({ position: hit.position, measurement: measure.asPinMeasurement() });
  else { showTab("photo"); hooks.lastPhotos = await photos.showPoint(hit.position, hit.normal, view3d.cloudArtifact); }
}

function setMode(m) {
  mode = m;
  for (const b of document.querySelectorAll("[data-mode]")) b.classList.toggle("on", b.dataset.mode === m);
  if (m === "measure") measure.start($("measure-kind").value); else if (measure) measure.stop();
}

function showTab(name) {
  for (const t of document.querySelectorAll(".tab")) t.hidden = t.id !== `tab-${name}`;
  for (const b of document.querySelectorAll("[data-tab]")) b.classList.toggle("on", b.dataset.tab === name);
  if (name === "ortho" && state.scene) showOrthoviewsAndReport(state.scene).catch(fail);
  if (name === "timeline" && state.bridge) showTimeline().catch(fail);
}

$("connect").onclick = openTenant;
$("start").onclick = async () => {
  try { const started = await api("POST", `/v1/${state.inspection.name}/runs`, {}); state.run = started.run.name; watchRun(); } catch (err) { fail(err); }
};
$("cancel").onclick = async () => { try { await api("POST", `/v1/${state.run}:cancel`); } catch (err) { fail(err); } };
for (const b of document.querySelectorAll("[data-mode]")) b.onclick = () => setMode(b.dataset.mode);
for (const b of document.querySelectorAll("[data-tab]")) b.onclick = () => showTab(b.dataset.tab);
$("measure-kind").onchange = () => { if (mode === "measure") measure.start($("measure-kind").value); };
$("colour").onchange = () => view3d && view3d.setColourMode($("colour").value, state.scene.elements);
$("quality-metric").onchange = async () => { if (hooks.layers.plan_quality && hooks.layers.plan_quality.shown) { hooks.layers.plan_quality.loaded = false; await toggle("plan_quality", true); } };
$("measure-pin").onclick = () => { if (measure.value() !== null) pins.place({ position: measure.points[measure.points.length - 1], measurement: measure.asPinMeasurement() }); };
hooks.setMode = setMode; hooks.showTab = showTab; hooks.toggle = toggle;
showTab("3d");
fromHash();
if ($("tenant").value && $("key").value) openTenant();
