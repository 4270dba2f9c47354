// The 3D view: renderer, camera, the point cloud and every other layer, and clicks turned into server picks.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { api, binary, viewerPath } from "./api.js";
import { PointCloud } from "./pointcloud.js";

export const CLASS_COLOURS = { OBJECT_CLASS_CRACK: 0xe53935, OBJECT_CLASS_SPALL: 0x8e24aa, OBJECT_CLASS_EXPOSED_REBAR: 0xff6f00,
  OBJECT_CLASS_EFFLORESCENCE: 0x29b6f6, OBJECT_CLASS_CORROSION: 0xa1887f, OBJECT_CLASS_BOLT: 0x43a047,
  OBJECT_CLASS_MISSING_BOLT: 0xd50000, OBJECT_CLASS_UNSPECIFIED: 0xffd600 };
const REFINE_MS = 300;
const MISSION_COLOURS = [0x1e88e5, 0xfb8c00, 0x43a047, 0x8e24aa, 0xe53935, 0x00897b, 0x6d4c41, 0x3949ab];

export function elementColour(id) {  // a stable colour per element id (golden-ratio hues)
  const c = new THREE.Color().setHSL((Number(id) * 0.618034) % 1, 0.65, 0.55);
  return [Math.round(c.r * 255), Math.round(c.g * 255), Math.round(c.b * 255)];
}
const COMPONENT_COLOURS = { deck: [176, 190, 197], steel_girder: [30, 136, 229], concrete_beam: [120, 144, 156],
  cross_frame: [255, 179, 0], splice_plate: [229, 57, 53], pier_cap: [121, 85, 72], pier_column: [141, 110, 99],
  pier_wall: [161, 136, 127], bearing: [0, 172, 193], abutment: [93, 64, 55], barrier: [158, 158, 158],
  diaphragm: [255, 112, 67], ground: [104, 159, 56] };

export class Scene3D {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, powerPreference: "high-performance" });
    this.renderer.setPixelRatio(1);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x1b2631);
    this.camera = new THREE.PerspectiveCamera(55, 1, 0.05, 5000);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener("change", () => this.moved());
    // Point budgets: small while the view moves (software GL draws ~1 M points a second), the full level of
    // detail once it has rested for REFINE_MS.
    this.movingBudget = 120_000; this.idleBudget = 1_000_000; this.lastMoveAt = -1e9; this.refineTimer = null;
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.7));
    const sun = new THREE.DirectionalLight(0xffffff, 0.9); sun.position.set(30, -40, 60); this.scene.add(sun);
    this.layers = new Map();   // id -> THREE.Object3D
    this.cloud = null; this.frames = 0; this.frameTimes = []; this.firstFrameAt = null; this.needsUpdate = true;
    this.markers = new THREE.Group(); this.scene.add(this.markers);
    new ResizeObserver(() => this.resize()).observe(canvas.parentElement);
    this.resize();
    const loop = () => { requestAnimationFrame(loop); this.render(); };
    requestAnimationFrame(loop);
  }

  resize() {
    const w = this.canvas.parentElement.clientWidth, h = this.canvas.parentElement.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h; this.camera.updateProjectionMatrix(); this.dirty();
  }

  dirty() { this.needsUpdate = true; }

  moved() {
    this.lastMoveAt = performance.now(); this.dirty();
    clearTimeout(this.refineTimer); this.refineTimer = setTimeout(() => this.dirty(), REFINE_MS + 20);
  }

  render() {
    if (!this.needsUpdate && !(this.cloud && this.cloud.loads)) return;
    const t0 = performance.now();
    this.needsUpdate = false;
    this.controls.update();
    if (this.cloud) {
      this.cloud.budget = performance.now() - this.lastMoveAt < REFINE_MS ? this.movingBudget : this.idleBudget;
      this.cloud.update(this.camera, this.renderer.domElement.height);
    }
    this.renderer.render(this.scene, this.camera);
    const dt = performance.now() - t0;  // the render call (CPU); the GPU's share shows in the frame interval
    this.frames++; this.frameTimes.push(dt); if (this.frameTimes.length > 240) this.frameTimes.shift();
    if (this.cloud && this.cloud.visiblePoints && this.firstFrameAt === null) {
      this.firstFrameAt = performance.now(); performance.mark("bi:first-cloud-frame");
    }
  }

  stats() {
    const ft = [...this.frameTimes].sort((a, b) => a - b);
    return { frames: this.frames, firstCloudFrameMs: this.firstFrameAt, medianFrameMs: ft[Math.floor(ft.length / 2)] || null,
             visiblePoints: this.cloud ? this.cloud.visiblePoints : 0, loadedPoints: this.cloud ? this.cloud.loadedPoints : 0,
             pendingLoads: this.cloud ? this.cloud.loads : 0 };
  }

  frame(min, max) {  // look at a box from the south-east, above
    const c = new THREE.Vector3().addVectors(new THREE.Vector3(...min), new THREE.Vector3(...max)).multiplyScalar(0.5);
    const r = new THREE.Vector3(...max).distanceTo(new THREE.Vector3(...min)) / 2 || 10;
    this.lookAt(c.toArray(), [c.x + r * 0.9, c.y - r * 1.3, c.z + r * 0.7]);
  }

  lookAt(target, from) {
    this.camera.position.set(...from); this.controls.target.set(...target);
    this.camera.near = Math.max(0.01, this.camera.position.distanceTo(this.controls.target) / 500);
    this.camera.updateProjectionMatrix(); this.controls.update(); this.moved();
  }

  // Screen position (CSS pixels in the canvas) of a world point; for tests and overlays.
  project(p) {
    const v = new THREE.Vector3(...p).project(this.camera);
    const rect = this.canvas.getBoundingClientRect();
    return [rect.left + (v.x + 1) / 2 * rect.width, rect.top + (1 - v.y) / 2 * rect.height];
  }

  rayAt(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2((clientX - rect.left) / rect.width * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    const rc = new THREE.Raycaster(); rc.setFromCamera(ndc, this.camera);
    const radiansPerPx = 2 * Math.tan(THREE.MathUtils.degToRad(this.camera.fov) / 2) / rect.height;
    return { origin: rc.ray.origin.toArray(), direction: rc.ray.direction.toArray(), radians_per_px: radiansPerPx };
  }

  async pickAt(clientX, clientY, radiusPx = 4) {
    if (!this.cloudArtifact) throw new Error("no point cloud to pick on");
    const ray = this.rayAt(clientX, clientY);
    const res = await api("POST", viewerPath(`/clouds/${this.cloudArtifact}:pick`), { ...ray, radius_px: radiusPx });
    return res.hit;
  }

  async setCloud(artifact, doc, rootFetch = null) {
    if (this.cloud) this.scene.remove(this.cloud.group);
    this.cloudArtifact = artifact;
    this.cloud = new PointCloud(doc, (n) => viewerPath(`/clouds/${artifact}/nodes/${n}`));
    this.cloud.rootFetch = rootFetch;
    if (this.minNodePx !== undefined) this.cloud.minNodePx = this.minNodePx;
    // A finished tile starts the next loads at once (a traversal, no drawing): with slow software-GL frames,
    // loads started only once per frame would trickle in.
    this.cloud.onLoad = () => { this.cloud.update(this.camera, this.renderer.domElement.height); this.dirty(); };
    this.scene.add(this.cloud.group); this.layers.set("cloud", this.cloud.group);
    this.frame(doc.bounds_min, doc.bounds_max);
  }

  setColourMode(mode, elements) {
    if (!this.cloud) return;
    const el = new Map(Object.keys(elements || {}).map((id) => [id, elementColour(id)]));
    const comp = new Map(Object.entries(elements || {}).map(([id, e]) => [id, COMPONENT_COLOURS[e.type] || [150, 150, 150]]));
    this.cloud.setPalette("element", el); this.cloud.setPalette("component", comp);
    this.cloud.setMode(mode); this.dirty();
  }

  show(id, on) { const o = this.layers.get(id); if (o) { o.visible = on; this.dirty(); } }

  add(id, object) { const old = this.layers.get(id); if (old) this.scene.remove(old); this.layers.set(id, object); this.scene.add(object); this.dirty(); }

  async addMesh(id, artifact, { colour = 0x9aa5b1, opacity = 1, byElement = null } = {}) {
    const buf = await binary(viewerPath(`/meshes/${artifact}`));
    const headLen = new DataView(buf).getUint32(8, true);
    const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 12, headLen)));
    let off = 12 + headLen;
    const n = head.faces;
    const geom = new THREE.BufferGeometry();
    geom.setAttribute("position", new THREE.BufferAttribute(new Float32Array(buf, off, 9 * n), 3)); off += 36 * n;
    let colours = null;
    if (head.has_rgb) { colours = new Uint8Array(buf, off, 9 * n); off += Math.ceil(9 * n / 4) * 4; }
    if (head.has_elements && byElement) {
      const ids = new Uint16Array(buf, off, n);
      colours = new Uint8Array(9 * n);
      for (let f = 0; f < n; f++) { const c = byElement(ids[f]); for (let k = 0; k < 3; k++) colours.set(c, 9 * f + 3 * k); }
    }
    if (colours) geom.setAttribute("color", new THREE.BufferAttribute(colours, 3, true));
    geom.computeVertexNormals();
    const mat = new THREE.MeshLambertMaterial({ color: colours ? 0xffffff : colour, vertexColors: !!colours, side: THREE.DoubleSide,
                                                transparent: opacity < 1, opacity });
    const mesh = new THREE.Mesh(geom, mat);
    mesh.position.set(...head.offset);
    this.add(id, mesh);
    return mesh;
  }

  addCameras(cams, id = "cameras") {
    const g = new THREE.Group();
    const pts = [];
    for (const c of cams) {
      const R = new THREE.Matrix3().set(...c.rotation.flat()).transpose();  // camera-to-world
      const d = 0.35, corners = [[0, 0], [c.width, 0], [c.width, c.height], [0, c.height]].map(([u, v]) =>
        new THREE.Vector3((u - c.cx) / c.fx * d, (v - c.cy) / c.fy * d, d).applyMatrix3(R).add(new THREE.Vector3(...c.centre)));
      const o = new THREE.Vector3(...c.centre);
      for (let k = 0; k < 4; k++) pts.push(o, corners[k], corners[k], corners[(k + 1) % 4]);
    }
    g.add(new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: 0xffee58 })));
    this.add(id, g);
  }

  addFlightPlan(plan) {
    const g = new THREE.Group();
    plan.missions.forEach((m, i) => {
      const colour = MISSION_COLOURS[i % MISSION_COLOURS.length];
      if (m.path.length > 1) g.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(m.path.map((p) => new THREE.Vector3(...p))),
                                                  new THREE.LineBasicMaterial({ color: colour })));
      if (m.photos.length) {
        const geom = new THREE.BufferGeometry().setAttribute("position", new THREE.Float32BufferAttribute(m.photos.flat(), 3));
        g.add(new THREE.Points(geom, new THREE.PointsMaterial({ color: colour, size: 6, sizeAttenuation: false })));
      }
    });
    this.add("flight_plan", g);
  }

  addMarkers(id, items, { radius = 0.02, lines = true } = {}) {  // items: {position, colour, cycle?, outline?}
    const g = new THREE.Group();
    for (const it of items) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(it.radius || radius, 12, 8),
                               new THREE.MeshBasicMaterial({ color: it.colour, depthTest: !it.onTop }));
      s.position.set(...it.position); s.userData = it; if (it.onTop) s.renderOrder = 10; g.add(s);
      const poly = it.cycle || it.outline;
      if (lines && poly && poly.length > 1) {
        const loop = it.cycle ? [...poly, poly[0]] : poly;
        g.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(loop.map((p) => new THREE.Vector3(...p))),
                             new THREE.LineBasicMaterial({ color: it.colour })));
      }
    }
    this.add(id, g);
    return g;
  }

  drawMeasurement(points, closed) {
    this.markers.clear();
    for (const p of points) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(0.004 * Math.max(1, this.camera.position.distanceTo(new THREE.Vector3(...p))), 10, 6),
                               new THREE.MeshBasicMaterial({ color: 0x00e5ff, depthTest: false }));
      s.position.set(...p); s.renderOrder = 10; this.markers.add(s);
    }
    if (points.length > 1) {
      const loop = closed ? [...points, points[0]] : points;
      const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(loop.map((p) => new THREE.Vector3(...p))),
                                  new THREE.LineBasicMaterial({ color: 0x00e5ff, depthTest: false }));
      line.renderOrder = 10; this.markers.add(line);
    }
    this.dirty();
  }
}
