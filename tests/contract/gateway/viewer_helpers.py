"""The viewer tests' demo inspection and browser: a twin run through real quality-sim and bolt-tda services,
and Debian's Chromium driven by Playwright (never Playwright's own browser download)."""

from __future__ import annotations

import hashlib
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import httpx
import numpy as np

from bridgeinspect.core.localstack import ServiceProcess, free_port, infra_env
from tests.contract.gateway_helpers import ADMIN, MiB, http_of, new_tenant

if TYPE_CHECKING:
    from playwright.sync_api import Page

    from bridgeinspect.core.localstack import MinioServer, ZenohRouter

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
TWIN = {"preset": "TWIN_PRESET_STEEL_PLATE_GIRDER", "seed": "7"}
STAGES = ["PIPELINE_STAGE_GENERATE_TWIN", "PIPELINE_STAGE_SIMULATE_CAPTURE", "PIPELINE_STAGE_SAMPLE_POINT_CLOUD",
          "PIPELINE_STAGE_FIND_MISSING_BOLTS", "PIPELINE_STAGE_BUILD_REPORT"]
OUT = Path(__file__).resolve().parents[3] / "out" / "viewer"


@dataclass
class Demo:
    gateway: ServiceProcess
    tenant: str
    key: str
    inspection: str
    client: httpx.Client

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.gateway.http_port}"

    def url(self, key: str | None = None) -> str:
        bridge, inspection = self.inspection.split("/")[3], self.inspection.split("/")[5]
        return f"{self.base}/#tenant={self.tenant}&key={key or self.key}&bridge={bridge}&inspection={inspection}"

    def artifact_json(self, role: str) -> dict:
        arts = self.client.get(f"/v1/{self.inspection}/artifacts", params={"page_size": 1000}).json()["artifacts"]
        art = next(a for a in arts if a["role"] == role)
        return httpx.get(self.client.get(f"/v1/{art['name']}").json()["download_url"], timeout=60).json()


def start_processes(env: dict[str, str], log_dir: Path, names: list[str]) -> dict[str, ServiceProcess]:
    procs: dict[str, ServiceProcess] = {}
    for name in names:
        procs[name] = ServiceProcess(name, name.replace("-", "_"), log_dir, env).start(timeout_s=120)
    targets = {f"BRIDGEINSPECT_{n.upper().replace('-', '_')}_TARGET": p.address for n, p in procs.items()}
    procs["gateway"] = ServiceProcess("gateway", "gateway", log_dir, {**env, **targets, "BRIDGEINSPECT_ADMIN_KEY": ADMIN},
                                      http_port=free_port()).start(timeout_s=120)
    return procs


def run_demo(gateway: ServiceProcess, *, spacing_mm: float = 4.0, size: tuple[int, int] = (320, 240)) -> Demo:
    """A twin bridge and one inspection whose run generates the twin, captures, samples, finds holes and reports."""
    tenant, key = new_tenant(gateway)
    client = http_of(gateway, key)
    bridge = client.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": "twin-1"},
                         json={"display_name": "Synthetic plate-girder bridge", "synthetic_twin": TWIN}).json()
    insp = client.post(f"/v1/{bridge['name']}/inspections", params={"inspection_id": "demo"},
                       json={"display_name": "Demo inspection"}).json()
    spec = {"spec": {"stages": STAGES, "simulate_capture": {"width_px": size[0], "height_px": size[1]},
                     "sample_point_cloud": {"point_spacing_mm": spacing_mm, "max_view_distance_m": 8.0},
                     # the report links each finding to this viewer
                     "build_report": {"viewer_base_url": f"http://127.0.0.1:{gateway.http_port}/"}}}
    run = client.post(f"/v1/{insp['name']}/runs", params={"run_id": "run-1"}, json=spec).json()["run"]["name"]
    deadline = time.monotonic() + 1500
    while time.monotonic() < deadline:
        state = client.get(f"/v1/{run}").json()
        if state["state"] in ("OPERATION_STATE_SUCCEEDED", "OPERATION_STATE_FAILED", "OPERATION_STATE_CANCELLED"):
            break
        time.sleep(2)
    assert state["state"] == "OPERATION_STATE_SUCCEEDED", state
    return Demo(gateway, tenant, key, insp["name"], client)


def upload_file(client: httpx.Client, inspection: str, name: str, data: bytes, media_type: str, purpose: str) -> dict:
    """A chunked upload through the gateway (64 MiB chunks), committed."""
    chunk = 64 * MiB
    up = client.post(f"/v1/{inspection}/uploads", json={
        "file_name": name, "size_bytes": str(len(data)), "sha256": hashlib.sha256(data).hexdigest(),
        "media_type": media_type, "purpose": purpose, "chunk_size_bytes": str(chunk)},
        params={"request_id": str(uuid.uuid4())})
    assert up.status_code == 201, up.text
    body = up.json()
    for c in body["chunks"]:
        start, size = int(c.get("offset_bytes", 0)), int(c["size_bytes"])
        put = client.put(f"/v1/{body['name']}/chunks/{c.get('index', 0)}", content=data[start:start + size])
        assert put.status_code == 200, put.text
    done = client.post(f"/v1/{body['name']}:commit", timeout=600)
    assert done.status_code == 200, done.text
    return done.json()


def bridge_like_cloud(n: int, seed: int = 11) -> bytes:
    """A binary PLY of n points on a 3-girder, 40 m span: deck soffit, girder webs and flanges, colours by height."""
    rng = np.random.default_rng(seed)
    part = rng.integers(0, 4, n)
    x = rng.random(n) * 40.0
    y, z = np.empty(n), np.empty(n)
    soffit = part == 0
    y[soffit], z[soffit] = rng.random(soffit.sum()) * 8 - 4, 5.0
    web = part >= 1
    g = (part[web] - 2) * 2.6  # girders at y = -2.6, 0, 2.6
    y[web] = g + np.where(rng.random(web.sum()) < 0.5, -0.006, 0.006)
    z[web] = 3.8 + rng.random(web.sum()) * 1.2
    pts = np.column_stack([x, y, z]) + rng.normal(0, 0.002, (n, 3))
    arr = np.empty(n, [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    arr["x"], arr["y"], arr["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    shade = (120 + 100 * (pts[:, 2] - 3.8) / 1.2).clip(0, 255).astype(np.uint8)
    arr["red"], arr["green"], arr["blue"] = shade, shade, (shade * 0.8).astype(np.uint8)
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n").encode()
    return head + arr.tobytes()


@contextmanager
def browser_page(width: int = 1500, height: int = 950) -> Iterator[Page]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            yield page
        finally:
            browser.close()


def wait_for(page: Page, expression: str, timeout_s: float = 120) -> object:
    """The expression's value once truthy; on timeout, an error carrying what the page showed (its error and
    status lines), so a viewer that never gets ready says why."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        page.wait_for_function(expression, timeout=timeout_s * 1000, polling=250)
    except PlaywrightTimeout:
        shown = page.evaluate("['error', 'status'].map((id) => (document.getElementById(id) || {}).textContent)")
        raise AssertionError(f"{expression} not true after {timeout_s:g} s; the page's error line {shown[0]!r}, "
                             f"status line {shown[1]!r}") from None
    return page.evaluate(expression)


def infra(minio: MinioServer, zenoh: ZenohRouter, tmp: Path) -> dict[str, str]:
    import os

    return {**infra_env(minio, zenoh, f"viewer-{uuid.uuid4().hex[:10]}"), "BRIDGEINSPECT_WORK_DIR": str(tmp / "work"),
            "PYTHONUNBUFFERED": "1", "PATH": os.environ.get("PATH", "")}
