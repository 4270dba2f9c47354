"""A 10-million-point cloud stays interactive in the viewer (issue #20): tiles built once, the first frame
with the cloud drawn in under 3 s in headless Chromium with software GL, and the frame time while orbiting.

The cloud (3 girders and a deck soffit over 40 m, 2 mm noise) is uploaded through the HTTP API as a PLY, like an
agency's scan. Figures are printed and written to out/viewer/scale.json with the machine load.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterator

import pytest

from bridgeinspect.core.localstack import ServiceProcess, free_port
from tests.contract.gateway.viewer_helpers import (
    OUT,
    bridge_like_cloud,
    browser_page,
    infra,
    upload_file,
    wait_for,
)
from tests.contract.gateway_helpers import ADMIN, http_of, make_inspection, new_tenant

pytestmark = pytest.mark.slow
POINTS = int(os.environ.get("VIEWER_SCALE_POINTS", 10_000_000))


@pytest.fixture(scope="module")
def gateway_proc(minio_server, zenoh_router, tmp_path_factory) -> Iterator[ServiceProcess]:
    tmp = tmp_path_factory.mktemp("scale")
    proc = ServiceProcess("gateway", "gateway", tmp / "logs", {**infra(minio_server, zenoh_router, tmp),
                                                             "BRIDGEINSPECT_ADMIN_KEY": ADMIN},
                          http_port=free_port()).start(timeout_s=120)
    yield proc
    proc.stop()


def test_ten_million_points_first_frame_and_frame_time(gateway_proc: ServiceProcess) -> None:
    tenant, key = new_tenant(gateway_proc)
    client = http_of(gateway_proc, key)
    inspection = make_inspection(client, tenant)
    t0 = time.perf_counter()
    data = bridge_like_cloud(POINTS)
    upload_file(client, inspection, "scan.ply", data, "application/octet-stream", "UPLOAD_PURPOSE_POINT_CLOUD")
    uploaded_s = time.perf_counter() - t0
    scene = client.get(f"/v1/{inspection}/viewer/scene").json()
    cloud = next(layer for layer in scene["layers"] if layer["id"] == "cloud")["artifacts"][0]["artifact"]
    t0 = time.perf_counter()
    while True:
        st = client.post(f"/v1/{inspection}/viewer/clouds/{cloud}:tiles").json()
        assert "error" not in st, st
        if st["done"]:
            break
        time.sleep(1)
    build_s = time.perf_counter() - t0
    doc = st["octree"]
    assert doc["point_count"] == POINTS and sum(n["count"] for n in doc["nodes"]) == POINTS
    again = client.post(f"/v1/{inspection}/viewer/clouds/{cloud}:tiles").json()
    assert again["operation"] == st["operation"]  # built once: the same operation answers

    bridge, insp = inspection.split("/")[3], inspection.split("/")[5]
    url = f"http://127.0.0.1:{gateway_proc.http_port}/#tenant={tenant}&key={key}&bridge={bridge}&inspection={insp}"
    with browser_page(1280, 800) as page:
        page.goto(url)
        wait_for(page, "window.bi && window.bi.view && window.bi.view.stats().firstCloudFrameMs !== null", 120)
        stats = page.evaluate("window.bi.view.stats()")
        tiles_ready = page.evaluate("performance.getEntriesByType('resource').filter(e => e.name.includes(':tiles'))"
                                    ".map(e => e.responseEnd).pop()")
        first_frame_ms = stats["firstCloudFrameMs"]
        # Settle the level of detail, then orbit for 60 frames and time each (render + GPU finish).
        wait_for(page, "window.bi.view.stats().pendingLoads === 0", 120)
        # Frame time = the interval between animation frames while the view turns every frame (render, the
        # level-of-detail update and compositing); the render call alone is reported too.
        frames = page.evaluate("""async () => {
            const v = window.bi.view, gaps = [];
            v.frameTimes.length = 0;
            let last = performance.now();
            for (let i = 0; i < 60; i++) {
              const t = v.controls.target, p = v.camera.position, a = 0.03;
              const dx = p.x - t.x, dy = p.y - t.y;
              p.x = t.x + dx * Math.cos(a) - dy * Math.sin(a); p.y = t.y + dx * Math.sin(a) + dy * Math.cos(a);
              v.moved();
              await new Promise(r => requestAnimationFrame(r));
              const now = performance.now(); gaps.push(now - last); last = now;
            }
            gaps.sort((x, y) => x - y);
            const moving = v.stats();
            // At rest the view refines to the full budget: the time until that frame is drawn.
            const t0 = performance.now();
            await new Promise(r => setTimeout(r, 320));
            await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
            return {...moving, frameMedianMs: gaps[30], frameP90Ms: gaps[54], refineMs: performance.now() - t0,
                    idlePoints: v.stats().visiblePoints};
        }""")
        marks = page.evaluate("Object.fromEntries(performance.getEntriesByType('mark').map(m => [m.name, Math.round(m.startTime)]))")
        OUT.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(OUT / "07-ten-million.png"))
    result = {"points": POINTS, "tiles": len(doc["nodes"]), "depth": doc["depth"], "upload_s": round(uploaded_s, 1),
              "tile_build_s": round(build_s, 1), "build_seconds_in_operation": doc["build_seconds"],
              "first_cloud_frame_ms": round(first_frame_ms), "tiles_ready_ms": round(tiles_ready or 0),
              "first_frame_after_tiles_ready_ms": round(first_frame_ms - (tiles_ready or 0)),
              "marks_ms": marks, "moving_points": frames["visiblePoints"], "idle_points": frames["idlePoints"],
              "refine_to_idle_ms": round(frames["refineMs"]),
              "frame_median_ms": round(frames["frameMedianMs"], 1), "frame_p90_ms": round(frames["frameP90Ms"], 1),
              "render_call_median_ms": round(frames["medianFrameMs"], 1),
              "load": os.getloadavg()}
    (OUT / "scale.json").write_text(json.dumps(result, indent=1))
    print(json.dumps(result))
    assert first_frame_ms < 3000, result
