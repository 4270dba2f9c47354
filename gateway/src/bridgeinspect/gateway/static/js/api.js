// The gateway's HTTP API as the viewer uses it: the tenant's key on every call, problem JSON as errors.
"use strict";

export const state = { tenant: "", key: "", bridge: null, inspection: null, run: null, stream: null, poll: null,
                       scene: null, units: "metric" };

export const $ = (id) => document.getElementById(id);

export async function api(method, path, body) {
  const resp = await fetch(path, { method, headers: { "x-api-key": state.key, "content-type": "application/json" },
                                   body: body === undefined ? undefined : JSON.stringify(body) });
  const data = resp.status === 204 ? {} : await resp.json();
  if (!resp.ok) throw new Error(`${resp.status} ${data.reason || ""}: ${data.detail || resp.statusText}`);
  return data;
}

export async function binary(path) {
  const resp = await fetch(path, { headers: { "x-api-key": state.key } });
  if (!resp.ok) throw new Error(`${resp.status} ${path}`);
  return resp.arrayBuffer();
}

// Images need the key header too, so they are fetched and shown as object URLs.
export async function imageUrl(path) {
  const resp = await fetch(path, { headers: { "x-api-key": state.key } });
  if (!resp.ok) throw new Error(`${resp.status} ${path}`);
  return URL.createObjectURL(await resp.blob());
}

export function fail(err) { $("error").textContent = String((err && err.message) || err); }
export function note(text) { $("status").textContent = text; }
export function idOf(name) { return name.split("/").pop(); }
export function short(stateName) { return (stateName || "").replace("OPERATION_STATE_", ""); }
export function viewerPath(suffix) { return `/v1/${state.inspection.name}/viewer${suffix}`; }

export const FOOT = 0.3048;
export function formatLength(m) {
  return state.units === "us_customary" ? `${(m / FOOT).toFixed(4)} ft` : `${(m * 1000).toFixed(1)} mm`;
}
export function formatArea(m2) {
  return state.units === "us_customary" ? `${(m2 / FOOT / FOOT).toFixed(4)} ft²` : `${m2.toFixed(4)} m²`;
}

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") node.className = v;
    else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else if (v !== undefined && v !== null) node.setAttribute(k, v);
  }
  for (const c of children) node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return node;
}
