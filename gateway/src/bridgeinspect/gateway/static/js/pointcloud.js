// Level-of-detail point cloud from the gateway's octree tiles (seed 002: an octree of levels of detail, only
// the nodes in view loaded, lazily, as the user approaches). Nodes are chosen each update by projected size
// under a point budget; each node's point size follows the paper's visual depth, eq. (5).
import * as THREE from "three";
import { binary } from "./api.js";

const VERTEX = `
uniform float uSize; uniform float uScale; uniform int uMode; uniform sampler2D uPalette;
uniform vec2 uZRange; uniform float uMaxPx;
attribute float element;
varying vec3 vColor;
vec3 ramp(float t) { return clamp(vec3(1.5 - abs(4.0 * t - 3.0), 1.5 - abs(4.0 * t - 2.0), 1.5 - abs(4.0 * t - 1.0)), 0.0, 1.0); }
void main() {
  vec4 world = modelMatrix * vec4(position, 1.0);
  vec4 mv = viewMatrix * world;
  gl_Position = projectionMatrix * mv;
  gl_PointSize = clamp(uSize * uScale / max(-mv.z, 1e-3), 2.0, uMaxPx);
  if (uMode == 0) { vColor = color; }
  else if (uMode == 3) { vColor = ramp(clamp((world.z - uZRange.x) / max(uZRange.y - uZRange.x, 1e-6), 0.0, 1.0)); }
  else if (element > 65534.0) { vColor = vec3(0.55); }
  else { vColor = texture2D(uPalette, vec2((mod(element, 256.0) + 0.5) / 256.0, (floor(element / 256.0) + 0.5) / 256.0)).rgb; }
}`;
const FRAGMENT = `
varying vec3 vColor;
void main() { vec2 c = gl_PointCoord - 0.5; if (dot(c, c) > 0.25) discard; gl_FragColor = vec4(vColor, 1.0); }`;
export const MODES = { rgb: 0, element: 1, component: 2, height: 3 };

export class PointCloud {
  constructor(doc, tileUrl, { budget = 1_500_000, minNodePx = 30, maxLoads = 6 } = {}) {
    this.doc = doc; this.tileUrl = tileUrl; this.budget = budget; this.minNodePx = minNodePx; this.maxLoads = maxLoads;
    this.group = new THREE.Group();
    this.nodes = new Map(doc.nodes.map((n) => [n.name, { ...n, children: [], points: null, loading: false }]));
    for (const n of this.nodes.values()) if (n.name !== "r") this.nodes.get(n.name.slice(0, -1))?.children.push(n);
    this.root = this.nodes.get("r");
    this.loads = 0; this.loadedPoints = 0; this.visiblePoints = 0; this.onLoad = null;
    this.paletteTex = { element: null, component: null };
    this.uniforms = { uScale: { value: 1 }, uMode: { value: MODES.rgb }, uPalette: { value: null },
                      uZRange: { value: new THREE.Vector2(doc.bounds_min[2], doc.bounds_max[2]) }, uMaxPx: { value: 24 } };
    this.sizeFactor = 1.2;
  }

  setPalette(kind, colours) {  // colours: Map element id -> [r, g, b] 0-255
    const data = new Uint8Array(256 * 256 * 4).fill(140);
    for (const [id, c] of colours) { const i = Number(id); if (i >= 0 && i < 65535) data.set([c[0], c[1], c[2], 255], i * 4); }
    const tex = new THREE.DataTexture(data, 256, 256, THREE.RGBAFormat);
    tex.needsUpdate = true;
    this.paletteTex[kind] = tex;
  }

  setMode(mode) {
    this.uniforms.uMode.value = MODES[mode];
    this.uniforms.uPalette.value = this.paletteTex[mode] || this.paletteTex.element;
  }

  async load(node) {
    node.loading = true; this.loads++;
    try {
      const early = node.name === "r" ? this.rootFetch : null;  // fetched beside the tile-build request
      const buf = await (early ? early.catch(() => binary(this.tileUrl(node.name))) : binary(this.tileUrl(node.name)));
      const n = node.count;
      const geom = new THREE.BufferGeometry();
      geom.setAttribute("position", new THREE.BufferAttribute(new Uint16Array(buf, 0, 3 * n), 3, true));
      geom.setAttribute("element", new THREE.BufferAttribute(new Uint16Array(buf, 6 * n, n), 1, false));
      geom.setAttribute("color", new THREE.BufferAttribute(new Uint8Array(buf, 8 * n, 3 * n), 3, true));
      geom.boundingSphere = new THREE.Sphere(new THREE.Vector3(0.5, 0.5, 0.5), Math.sqrt(3) / 2);
      const mat = new THREE.ShaderMaterial({ vertexShader: VERTEX, fragmentShader: FRAGMENT, vertexColors: true,
        uniforms: { ...this.uniforms, uSize: { value: node.spacing } } });
      const pts = new THREE.Points(geom, mat);
      pts.position.set(...node.min); pts.scale.setScalar(node.size);
      pts.frustumCulled = false; pts.visible = false; pts.matrixAutoUpdate = false; pts.updateMatrix();
      node.points = pts; this.group.add(pts); this.loadedPoints += n;
      if (this.onLoad) this.onLoad(node);
    } finally { node.loading = false; this.loads--; }
  }

  // Choose the nodes to draw: largest projected size first, within the frustum, under the point budget.
  update(camera, height) {
    const frustum = new THREE.Frustum().setFromProjectionMatrix(
      new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse));
    const scale = height / (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2));
    this.uniforms.uScale.value = scale;
    const box = new THREE.Box3(), centre = new THREE.Vector3();
    const chosen = [], queue = [[Infinity, this.root]];
    let points = 0;
    for (const n of this.nodes.values()) n.visibleNow = false;
    while (queue.length) {
      queue.sort((a, b) => a[0] - b[0]);
      const [, node] = queue.pop();
      box.min.set(...node.min); box.max.set(node.min[0] + node.size, node.min[1] + node.size, node.min[2] + node.size);
      if (!frustum.intersectsBox(box)) continue;
      if (points + node.count > this.budget && chosen.length) break;
      if (!node.points) { if (!node.loading && this.loads < this.maxLoads) this.load(node); continue; }
      node.visibleNow = true; chosen.push(node); points += node.count;
      for (const c of node.children) {
        box.getCenter(centre);
        const cc = new THREE.Vector3(c.min[0] + c.size / 2, c.min[1] + c.size / 2, c.min[2] + c.size / 2);
        const dist = Math.max(cc.distanceTo(camera.position) - c.size * 0.866, 1e-3);
        const px = (c.size * 0.866 / dist) * scale;
        if (px > this.minNodePx) queue.push([px, c]);
      }
    }
    for (const n of this.nodes.values()) if (n.points) n.points.visible = n.visibleNow;
    this.visibleDepth(chosen);
    this.visiblePoints = points;
    return chosen.length;
  }

  // Eq. (5): a node's visual depth is the level average of itself and its drawn descendants, weighted by their
  // point counts and w(d) = 2^d; its points are drawn at the spacing of that depth, so a coarse node among
  // finer ones does not show as blobs and the point size stays consistent while the view changes.
  visibleDepth(chosen) {
    const walk = (node) => {
      let num = node.count * 2 ** node.level * node.level, den = node.count * 2 ** node.level;
      for (const c of node.children) if (c.visibleNow) { const [a, b] = walk(c); num += a; den += b; }
      const vd = num / den;
      // A leaf's own spacing is its density (finer than its level's grid): never draw it coarser than that.
      node.points.material.uniforms.uSize.value = this.sizeFactor * Math.min((this.doc.root_size / this.doc.grid) / 2 ** vd, node.spacing);
      return [num, den];
    };
    if (this.root.visibleNow) walk(this.root);
  }
}
