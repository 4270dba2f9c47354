"""Benchmark of the web viewer on a 10-million-point cloud (issue #20): tile build time, first frame and frame
times in headless Chromium (Debian's, software GL), against a peer that draws every point (no level of detail).

A gateway on a fresh MinIO and Zenoh; the cloud (3 girders and a deck soffit over 40 m, 2 mm noise) is uploaded
through the HTTP API as a PLY. The viewer's figures: the first frame with the cloud drawn (ms from navigation),
the frame interval while the view turns every frame (the moving budget) and the time to the refined frame at
rest. The peer is the same page with unlimited budgets and no screen-size limit, i.e. every point loaded and
drawn each frame: its time to the full cloud and its frame interval. Times are wall milliseconds under the machine's load (reported); nothing here is
a pass/fail limit.

Run: .venv/bin/python gateway/bench/bench_viewer.py [--points 10000000]. The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from bridgeinspect.core.localstack import MinioServer, ServiceProcess, ZenohRouter, free_port  # noqa: E402
from tests.contract.gateway.viewer_helpers import (  # noqa: E402
    bridge_like_cloud,
    browser_page,
    infra,
    upload_file,
    wait_for,
)
from tests.contract.gateway_helpers import ADMIN, http_of, make_inspection, new_tenant  # noqa: E402

TURN = """async (frames) => {
  const v = window.bi.view, gaps = [];
  let last = performance.now();
  for (let i = 0; i < frames; i++) {
    const t = v.controls.target, p = v.camera.position, a = 0.03, dx = p.x - t.x, dy = p.y - t.y;
    p.x = t.x + dx * Math.cos(a) - dy * Math.sin(a); p.y = t.y + dx * Math.sin(a) + dy * Math.cos(a);
    v.moved();
    await new Promise(r => requestAnimationFrame(r));
    const now = performance.now(); gaps.push(now - last); last = now;
  }
  gaps.sort((x, y) => x - y);
  const moving = v.stats(), t0 = performance.now();
  await new Promise(r => setTimeout(r, 320));
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  return {moving_points: moving.visiblePoints, frame_median_ms: gaps[Math.floor(frames / 2)],
          frame_p90_ms: gaps[Math.floor(frames * 0.9)], refine_ms: performance.now() - t0,
          idle_points: v.stats().visiblePoints};
}"""


def measure(url: str, frames: int, *, settle_s: float = 900) -> dict[str, Any]:
    with browser_page(1280, 800) as page:
        page.goto(url)
        wait_for(page, "window.bi && window.bi.view && window.bi.view.stats().firstCloudFrameMs !== null", 300)
        first = page.evaluate("window.bi.view.stats().firstCloudFrameMs")
        try:
            wait_for(page, "window.bi.view.stats().pendingLoads === 0", settle_s)
        except Exception:  # noqa: BLE001 - Playwright's timeout: report how far it got
            stats = page.evaluate("window.bi.view.stats()")
            return {"first_cloud_frame_ms": round(first), "timed_out_after_s": settle_s,
                    "loaded_points": stats["loadedPoints"], "frames_drawn": stats["frames"]}
        settled = page.evaluate("performance.now()")
        marks = page.evaluate("Object.fromEntries(performance.getEntriesByType('mark')"
                              ".map(m => [m.name, Math.round(m.startTime)]))")
        out = page.evaluate(TURN, frames)
    return {"first_cloud_frame_ms": round(first), "all_loaded_ms": round(settled), "marks_ms": marks,
            **{k: round(v, 1) if isinstance(v, float) else v for k, v in out.items()}}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=10_000_000)
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--skip-peer", action="store_true")
    ap.add_argument("--peer-settle-s", type=float, default=600, help="how long the peer may take to load every point")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        minio, zenoh = MinioServer(tmp / "minio").start(), ZenohRouter(tmp / "logs").start()
        proc = ServiceProcess("gateway", "gateway", tmp / "logs", {**infra(minio, zenoh, tmp),
                                                                 "BRIDGEINSPECT_ADMIN_KEY": ADMIN},
                              http_port=free_port()).start(timeout_s=120)
        try:
            tenant, key = new_tenant(proc)
            client = http_of(proc, key)
            inspection = make_inspection(client, tenant)
            t0 = time.perf_counter()
            upload_file(client, inspection, "scan.ply", bridge_like_cloud(args.points), "application/octet-stream",
                        "UPLOAD_PURPOSE_POINT_CLOUD")
            upload_s = time.perf_counter() - t0
            scene = client.get(f"/v1/{inspection}/viewer/scene").json()
            cloud = next(x for x in scene["layers"] if x["id"] == "cloud")["artifacts"][0]["artifact"]
            t0 = time.perf_counter()
            while not (st := client.post(f"/v1/{inspection}/viewer/clouds/{cloud}:tiles").json())["done"]:
                time.sleep(1)
            build_s = time.perf_counter() - t0
            assert "error" not in st and st["octree"]["point_count"] == args.points, st
            bridge, insp = inspection.split("/")[3], inspection.split("/")[5]
            url = f"http://127.0.0.1:{proc.http_port}/#tenant={tenant}&key={key}&bridge={bridge}&inspection={insp}"
            viewer = measure(url, args.frames)
            print(f"viewer: {json.dumps(viewer)}", file=sys.stderr)
            peer = None
            if not args.skip_peer:
                peer = measure(url + f"&budget={args.points}&moving_budget={args.points}&min_node_px=0", 3,
                               settle_s=args.peer_settle_s)
                print(f"peer (every point drawn): {json.dumps(peer)}", file=sys.stderr)
        finally:
            proc.stop()
            zenoh.stop()
            minio.stop()
    result = {"points": args.points, "tiles": len(st["octree"]["nodes"]), "depth": st["octree"]["depth"],
              "upload_s": round(upload_s, 1), "tile_build_s": round(build_s, 1),
              "tile_build_in_operation_s": st["octree"]["build_seconds"], "viewer": viewer, "peer_all_points": peer,
              "load_avg": [round(x, 2) for x in os.getloadavg()]}
    if peer and "frame_median_ms" in peer:
        result["peer_frame_over_viewer_moving_frame"] = round(peer["frame_median_ms"] / viewer["frame_median_ms"], 1)
        result["peer_all_loaded_over_viewer_first_frame"] = round(peer["all_loaded_ms"] / viewer["first_cloud_frame_ms"], 1)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
