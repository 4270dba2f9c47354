"""The main job on the built-in synthetic bridge, driven through the gateway's HTTP API like a client would.

Creates a tenant, a bridge that is the built-in digital twin, and an inspection; renders a few drone photos
of the twin locally and uploads them in chunks; starts a pipeline run and follows it through the
Server-Sent Events feed with a progress bar; writes a summary of every stage to out/demo/summary.json.
"""

from __future__ import annotations

import hashlib
import json
import sys
import threading
import time
import uuid
from collections import Counter
from datetime import datetime
from pathlib import Path
from typing import Any

import httpx
from tqdm import tqdm

CHUNK = 5 * 1024 * 1024
TWIN = {"preset": "TWIN_PRESET_STEEL_PLATE_GIRDER", "seed": "7"}


class Client:
    """A thin HTTP client for the gateway."""

    def __init__(self, base: str, key: str) -> None:
        self.http = httpx.Client(base_url=base, headers={"x-api-key": key}, timeout=60)

    def call(self, method: str, path: str, **kw: Any) -> dict[str, Any]:
        """The response's JSON object; {} for an empty body (a chunk PUT, a delete)."""
        resp = self.http.request(method, path, **kw)
        if resp.status_code >= 400:
            raise RuntimeError(f"{method} {path}: {resp.status_code} {resp.text}")
        return resp.json() if resp.content else {}


def render_photos(out: Path, count: int) -> list[Path]:
    """A few photos of the twin's girder span (the library, not the service: this is the client's camera)."""
    from bridgeinspect.quality_sim import datasets

    for sub in ("images", "labels", "labels_yolo"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    shots = datasets.plan("girder-span", seed=7, small=True)[:count]
    paths = []
    for shot in tqdm(shots, desc="rendering photos", unit="img", file=sys.stderr):
        record = datasets.render_shot(shot, out)
        paths.append(out / record["image"])
    return paths


def upload(client: Client, inspection: str, path: Path) -> dict[str, Any]:
    data = path.read_bytes()
    body = {"file_name": path.name, "size_bytes": str(len(data)), "sha256": hashlib.sha256(data).hexdigest(),
            "media_type": "image/jpeg", "chunk_size_bytes": str(CHUNK)}
    up = client.call("POST", f"/v1/{inspection}/uploads", json=body, params={"request_id": str(uuid.uuid4())})
    for chunk in up["chunks"]:
        start, size = int(chunk.get("offset_bytes", 0)), int(chunk["size_bytes"])
        client.call("PUT", f"/v1/{up['name']}/chunks/{chunk.get('index', 0)}", content=data[start:start + size])
    return client.call("POST", f"/v1/{up['name']}:commit")


def follow_events(base: str, key: str, inspection: str, seen: list[dict[str, Any]], stop: threading.Event) -> None:
    with httpx.stream("GET", f"{base}/v1/{inspection}/events", headers={"x-api-key": key},
                      params={"heartbeat_s": 2}, timeout=None) as resp:
        kind = ""
        for line in resp.iter_lines():
            if stop.is_set():
                return
            if line.startswith("event: "):
                kind = line[7:]
            elif line.startswith("data: "):
                seen.append({"kind": kind, **json.loads(line[6:])})


def artifact_json(client: Client, artifacts: list[dict[str, Any]], role: str) -> dict[str, Any] | None:
    """The JSON content of the first artifact with `role`, through its presigned URL; None when absent."""
    for art in artifacts:
        if art.get("role") == role:
            url = client.call("GET", f"/v1/{art['name']}")["download_url"]
            return httpx.get(url, timeout=60).json()
    return None


def detections_against_labels(client: Client, listed: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The detector's boxes on the simulated capture against its labels, per class (IoU 0.5, one to one)."""
    import numpy as np

    from bridgeinspect.detector.matching import tally

    found, coco = artifact_json(client, listed, "detections"), artifact_json(client, listed, "labels_coco")
    if not found or not coco:
        return []
    names = [c["name"] for c in sorted(coco["categories"], key=lambda c: c["id"])]
    index = {name: k for k, name in enumerate(names)}
    labels: dict[str, list[tuple[list[float], int]]] = {}
    stems = {im["id"]: Path(im["file_name"]).stem for im in coco["images"]}
    for im in coco["images"]:
        labels[stems[im["id"]]] = []
    for a in coco["annotations"]:
        x, y, w, h = a["bbox"]
        labels[stems[a["image_id"]]].append(([x, y, x + w, y + h], a["category_id"] - 1))
    gt, det = [], []
    for image in found.get("images", []):
        image_id = image.get("image_id", image.get("imageId", ""))
        if image_id not in labels:
            continue  # an uploaded photo: no labels
        g = labels[image_id]
        gt.append((np.array([b for b, _ in g], float).reshape(-1, 4), np.array([c for _, c in g], int)))
        boxes, classes, scores = [], [], []
        for d in image.get("detections", []):
            name = d.get("object_class", d.get("objectClass", "")).removeprefix("OBJECT_CLASS_").lower()
            if name not in index:
                continue
            b = d["box"]
            boxes.append([b.get(k, 0.0) for k in ("x_min_px", "y_min_px", "x_max_px", "y_max_px")])
            classes.append(index[name])
            scores.append(float(d.get("score", 0.0)))
        det.append((np.array(boxes, float).reshape(-1, 4), np.array(classes, int), np.array(scores, float)))
    return [{"class": names[c], **t.as_dict()} for c, t in sorted(tally(gt, det).items())]


def findings_against_truth(client: Client, listed: list[dict[str, Any]], truth: dict[str, Any]) -> dict[str, Any]:
    """Detections, located bolts and the report's condition states against the twin's ground truth."""
    out: dict[str, Any] = {"detections_vs_truth": detections_against_labels(client, listed)}
    evaluation = artifact_json(client, listed, "mapping_evaluation") or {}
    # The mapper's scores of its five defect classes against the capture's labels, once mapped (seed 002).
    out["mapped_detections_vs_truth"] = [{"class": c["class"], **c["after_vs_raw_ground_truth"]}
                                         for c in evaluation.get("classes", [])]
    located = artifact_json(client, listed, "located_objects") or {}
    objects = located.get("objects", [])
    out["located_bolts"] = sum(1 for o in objects if o.get("object_class") == "OBJECT_CLASS_BOLT")
    out["located_connections"] = len(located.get("connections", []))
    record = artifact_json(client, listed, "report_record")
    if record and truth:
        from bridgeinspect.reporter.twin_truth import compare_with_truth

        rows = compare_with_truth({e["element_id"]: e["per_state_si"] for e in record.get("elements", [])}, truth)
        out["condition_states_vs_truth"] = [
            {"element_id": r["element_id"], "name": r["name"], "worst_error_fraction": round(r["worst_error_fraction"], 4)}
            for r in rows]
    components = artifact_json(client, listed, "components_evaluation") or {}
    out["components_vs_truth"] = {k: components[k] for k in ("miou", "iou", "precision", "recall", "predicted",
                                                              "ground_truth") if k in components}
    instances = (artifact_json(client, listed, "components") or {}).get("instances", [])
    out["components_found"] = dict(sorted(Counter(str(i.get("type", "")) for i in instances).items()))
    out["report_pdf"] = next((a["name"] for a in listed if a.get("role") == "report_pdf"), "")
    return out


def stage_seconds(stage: dict[str, Any]) -> float | None:
    """Wall seconds of a stage from its RFC 3339 start and end times; None when it did not run."""
    if not stage.get("start_time") or not stage.get("end_time"):
        return None
    start, end = (datetime.fromisoformat(stage[k].replace("Z", "+00:00")) for k in ("start_time", "end_time"))
    return round((end - start).total_seconds(), 1)


def _distance(a: list[float], b: list[float]) -> float:
    return float(sum((x - y) ** 2 for x, y in zip(a, b, strict=True)) ** 0.5)


def run_demo(*, http: str, admin_key: str, out: Path, zenoh: str = "", photos: int = 4,
             capture_size: tuple[int, int] = (640, 480), stages: list[str] | None = None,
             sample_spacing_mm: float = 3.0, fly_plan: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    admin = httpx.Client(base_url=http, headers={"x-api-key": admin_key}, timeout=60)
    tenant_id = f"demo-{uuid.uuid4().hex[:6]}"
    created = admin.post("/v1/tenants", json={"tenant_id": tenant_id, "display_name": "Demo agency"})
    created.raise_for_status()
    key = created.json()["api_key"]
    client = Client(http, key)
    bridge = client.call("POST", f"/v1/tenants/{tenant_id}/bridges", params={"bridge_id": "twin-1"}, json={
        "display_name": "Built-in synthetic plate-girder bridge", "structure_type": "steel plate girder",
        "span_count": 2, "synthetic_twin": TWIN})
    inspection = client.call("POST", f"/v1/{bridge['name']}/inspections", params={"inspection_id": "demo"},
                             json={"display_name": "Demo inspection", "inspectors": ["bridgeinspect demo"],
                                   "inspection_time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
    name = inspection["name"]
    print(f"tenant {tenant_id}, inspection {name}", file=sys.stderr)

    events: list[dict[str, Any]] = []
    stop = threading.Event()
    listener = threading.Thread(target=follow_events, args=(http, key, name, events, stop), daemon=True)
    listener.start()
    time.sleep(0.5)

    photo_dir = out / "photos"
    committed = [upload(client, name, p) for p in render_photos(photo_dir, photos)]
    print(f"uploaded {len(committed)} photos in chunks", file=sys.stderr)

    spec: dict[str, Any] = {"spec": {
        "simulate_capture": {"width_px": capture_size[0], "height_px": capture_size[1]},
        "sample_point_cloud": {"point_spacing_mm": sample_spacing_mm, "max_view_distance_m": 8.0},
        # The photographed span from below and one side, at 20 mm/px: about a minute each on 2 cores.
        "orthoviews": [
            {"view_id": "under-deck-span-1", "kind": "ORTHOVIEW_KIND_UNDER_DECK", "span_number": 1,
             "gsd_mm_per_px": 20},
            {"view_id": "elevation-right", "kind": "ORTHOVIEW_KIND_ELEVATION_RIGHT", "gsd_mm_per_px": 20},
        ],
    }}
    if not fly_plan:  # else the gateway's default: the planned flight over span 1's right side and soffit
        spec["spec"]["capture_path"] = "CAPTURE_PATH_BUILT_IN"
    if stages:
        spec["spec"]["stages"] = stages
    started = client.call("POST", f"/v1/{name}/runs", params={"run_id": "run-1", "request_id": str(uuid.uuid4())},
                          json=spec)
    run_name = started["run"]["name"]
    bar = tqdm(total=100, desc="pipeline", unit="%", file=sys.stderr, bar_format="{l_bar}{bar}| {n:.0f}% {postfix}")
    run_started = time.monotonic()
    deadline = run_started + 3600
    run: dict[str, Any] = started["run"]
    while time.monotonic() < deadline:
        run = client.call("GET", f"/v1/{run_name}")
        progress = run.get("progress", {})
        bar.n = float(progress.get("percent", 0.0))
        bar.set_postfix_str(f"{progress.get('stage', '')} {progress.get('message', '')}"[:70])
        if run.get("state") in ("OPERATION_STATE_SUCCEEDED", "OPERATION_STATE_FAILED", "OPERATION_STATE_CANCELLED"):
            break
        time.sleep(1.0)
    bar.close()
    run_seconds = round(time.monotonic() - run_started, 1)
    time.sleep(1.0)
    stop.set()
    artifacts = client.call("GET", f"/v1/{name}/artifacts", params={"page_size": 1000})
    listed = artifacts.get("artifacts", [])
    truth = artifact_json(client, listed, "twin_ground_truth") or {}
    inspection_now = client.call("GET", f"/v1/{name}")
    found = artifact_json(client, listed, "missing_bolts") or {}
    summary = {
        "inspection": name,
        "run": run_name,
        "state": run.get("state"),
        "run_seconds": run_seconds,
        "stages": [{"stage": s["stage"], "state": s.get("state"), "service": s.get("service"),
                    "operation": s.get("operation", ""), "skip_reason": s.get("skip_reason", ""),
                    "outputs": len(s.get("outputs", [])), "seconds": stage_seconds(s)}
                   for s in run.get("stages", [])],
        "uploads": [c["file_name"] for c in committed],
        "images": {"uploaded": inspection_now.get("image_count", 0),
                   "simulated": inspection_now.get("simulated_image_count", 0)},
        "artifacts": len(listed),
        "twin_missing_bolts_enu": [b["centre"] for b in truth.get("bolts", []) if not b.get("present", True)],
        "missing_bolts_enu": [[m["position_enu"].get(k, 0.0) for k in ("x", "y", "z")]
                              for m in found.get("missing_bolts", found.get("missingBolts", []))],
        "events_received": {k: sum(1 for e in events if e["kind"] == k) for k in {e["kind"] for e in events}},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    for stage in summary["stages"]:
        took = f"{stage['seconds']:7.1f} s" if stage["seconds"] is not None else " " * 9
        line = f"  {stage['stage'].removeprefix('PIPELINE_STAGE_').lower():<20} {stage['state']:<28} {took}"
        print(line + (f" {stage['skip_reason']}" if stage["skip_reason"] else ""), file=sys.stderr)
    summary.update(findings_against_truth(client, listed, truth))
    for row in summary["detections_vs_truth"]:
        print(f"  detected {row['class']:<16} {row['true_positives']:>5} of {row['ground_truth']:>5} labelled boxes, "
              f"{row['false_positives']} false (IoU 0.5)", file=sys.stderr)
    seg = summary["components_vs_truth"]
    if summary["components_found"]:
        kinds = ", ".join(f"{k} {n}" for k, n in summary["components_found"].items())
        print(f"components recognised: {kinds}" + ("" if seg else " (not scored: sfm's cloud is in its own "
                                                               "GPS-registered frame, not the twin's)"), file=sys.stderr)
    if seg:
        per_class = ", ".join(f"{k} {v:.2f}" for k, v in seg.get("iou", {}).items())
        print(f"components: mean IoU {seg['miou']:.3f} against the twin ({per_class}); instances precision "
              f"{seg['precision']:.2f}, recall {seg['recall']:.2f}", file=sys.stderr)
    print(f"located {summary['located_bolts']} bolts in {summary['located_connections']} connections", file=sys.stderr)
    cs = summary.get("condition_states_vs_truth", [])
    if cs:
        good = sum(1 for r in cs if r["worst_error_fraction"] <= 0.05)
        print(f"condition states: {good} of {len(cs)} members within 5 % of the twin's true quantities",
              file=sys.stderr)
    if summary["report_pdf"]:
        print(f"report: {summary['report_pdf']}", file=sys.stderr)
    found, truth = summary["missing_bolts_enu"], summary["twin_missing_bolts_enu"]
    within = [t for t in truth if found and min(_distance(t, f) for f in found) < 0.005]
    summary["missing_bolts_matching_truth_5mm"] = len(within)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"missing bolts: {len(found)} reported by bolt-tda, {len(within)} of the twin's {len(truth)} "
          "found within 5 mm (the capture covers the first span only)", file=sys.stderr)
    print(f"run {summary['state']} in {run_seconds:.0f} s; {summary['artifacts']} artifacts; events {summary['events_received']}",
          file=sys.stderr)
    print(f"summary: {out / 'summary.json'}", file=sys.stderr)
    print(json.dumps({k: summary[k] for k in ("inspection", "run", "state", "artifacts", "events_received")}))
    return 0 if summary["state"] == "OPERATION_STATE_SUCCEEDED" else 1
