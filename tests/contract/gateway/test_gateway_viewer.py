"""The web viewer in headless Chromium (Debian's, software GL) on a real demo inspection (issue #20).

The demo inspection is a twin run through the real quality-sim and bolt-tda services (twin, simulated capture
with poses, sampled cloud, missing bolts with cycles, report). The browser loads
it, toggles every layer, clicks a point and gets its photos, measures a bolt pitch of the twin on the cloud
against the twin's ground truth, places a pin and sees it listed with what the report receives; every step saves a
screenshot under out/viewer/. Another tenant's key gets 404 from every viewer route.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from bridgeinspect.gateway.artifacts import artifact_id
from bridgeinspect.gateway.plyio import read_ply
from tests.contract.gateway.viewer_helpers import (
    OUT,
    Demo,
    browser_page,
    infra,
    run_demo,
    start_processes,
    wait_for,
)
from tests.contract.gateway_helpers import http_of, new_tenant

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def demo(minio_server, zenoh_router, tmp_path_factory) -> Iterator[Demo]:
    tmp = tmp_path_factory.mktemp("viewer")
    procs = start_processes(infra(minio_server, zenoh_router, tmp), tmp / "logs", ["quality-sim", "bolt-tda", "reporter"])
    try:
        yield run_demo(procs["gateway"])
    finally:
        for p in procs.values():
            p.stop()


def _shot(page, name: str) -> Path:
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"{name}.png"
    page.screenshot(path=str(path))
    assert path.stat().st_size > 20_000, path
    return path


def _bolt_pair(demo: Demo) -> tuple[dict, dict, np.ndarray, np.ndarray, np.ndarray]:
    """Two adjacent present bolts of one connection, both well sampled in the cloud; the points on their axes
    where the cloud's outermost bolt surface is (the end the capture saw: head or threaded end), and the side
    it was seen from (the sampled points' mean normal)."""
    truth = demo.artifact_json("twin_ground_truth")
    arts = demo.client.get(f"/v1/{demo.inspection}/artifacts", params={"page_size": 1000}).json()["artifacts"]
    cloud = next(a for a in arts if a["role"] == "sampled_cloud")
    import httpx

    data = httpx.get(demo.client.get(f"/v1/{cloud['name']}").json()["download_url"], timeout=120).content
    v = read_ply(data)["vertex"]
    pts, bolt_ids = np.column_stack([v["x"], v["y"], v["z"]]).astype(float), np.asarray(v["bolt_id"])
    normals = np.column_stack([v["nx"], v["ny"], v["nz"]]).astype(float)
    counts = np.bincount(bolt_ids[bolt_ids >= 0])
    bolts = [b for b in truth["bolts"] if b["present"] and b["id"] < len(counts) and counts[b["id"]] >= 40]
    best = None
    for a in bolts:
        for b in bolts:
            if a["id"] < b["id"] and a["connection_id"] == b["connection_id"]:
                d = float(np.linalg.norm(np.subtract(a["centre"], b["centre"])))
                if best is None or d < best[0]:
                    best = (d, a, b)
    assert best is not None, "no two sampled bolts in one connection"
    _, a, b = best
    axis = np.asarray(a["axis"], float)
    side = np.sign(normals[bolt_ids == a["id"]].mean(axis=0) @ axis) or 1.0
    tops = []
    for bolt in (a, b):
        centre = np.asarray(bolt["centre"], float)
        along = (pts[bolt_ids == bolt["id"]] - centre) @ axis
        tops.append(centre + axis * float(along.max() if side > 0 else along.min()))
    return a, b, tops[0], tops[1], side * axis


def test_viewer_layers_photos_bolt_pitch_and_pin(demo: Demo) -> None:
    with browser_page() as page:
        page.goto(demo.url())
        wait_for(page, "window.bi && window.bi.ready && window.bi.view && window.bi.view.stats().visiblePoints > 0", 300)
        layers = page.evaluate("window.bi.layers")
        for expected in ("cloud", "twin_mesh", "cameras", "missing_bolts"):
            assert layers[expected]["available"], (expected, layers)
        for missing in ("defects", "bolts", "orthoviews", "detections"):
            assert not layers[missing]["available"]
            assert "not available" in page.inner_text(f"#na-{missing}")
        # The inspection list counts the run's simulated capture (it has no uploads).
        wait_for(page, "document.querySelector('#inspections li.sel') !== null", 60)
        simulated = demo.client.get(f"/v1/{demo.inspection}").json()["simulated_image_count"]
        assert simulated > 0 and f"{simulated} simulated images" in page.inner_text("#inspections li.sel")
        _shot(page, "01-loaded")

        # Every layer on, then off again, then the default set back on (twin mesh kept on for the shot).
        available = [k for k, v in layers.items() if v["available"]]
        for layer in available:
            page.check(f"#layer-{layer}")
        page.wait_for_timeout(1500)
        assert all(page.evaluate(f"window.bi.layers['{k}'].shown") for k in available)
        _shot(page, "02-all-layers")
        for layer in available:
            page.uncheck(f"#layer-{layer}")
        assert not any(page.evaluate(f"window.bi.layers['{k}'].shown") for k in available)
        page.check("#layer-cloud")
        page.check("#layer-missing_bolts")
        page.select_option("#colour", "element")

        # Click the cloud at a bolt of the twin: the photos that see it, best first, with its projection.
        a, b, top_a, top_b, facing = _bolt_pair(demo)
        mid = (top_a + top_b) / 2
        page.evaluate(f"window.bi.view.lookAt({mid.tolist()}, {(mid + facing * 0.6 + [0.0, 0.0, 0.05]).tolist()})")
        page.wait_for_timeout(2500)
        x, y = page.evaluate(f"window.bi.view.project({top_a.tolist()})")
        page.mouse.click(x, y)
        wait_for(page, "window.bi.lastPhotos && window.bi.lastPhotos.photos.length > 0", 120)
        photos = page.evaluate("window.bi.lastPhotos")
        assert photos["occlusion_checked"]
        assert all(p["gsd_m"] > 0 for p in photos["photos"])
        scores = [p["footprint_m"] for p in photos["photos"]]
        assert scores == sorted(scores)
        wait_for(page, "document.getElementById('photo-canvas').width > 0", 60)
        _shot(page, "03-photo")
        # The best photo's pixel of that point, back through its camera model onto the twin's mesh, lands on
        # the bolt end (the mesh is the twin's exact surface; the point came from the noisy cloud).
        best = photos["photos"][0]
        back = demo.client.post(f"/v1/{demo.inspection}/viewer/photos/{best['image_id']}:ray",
                                json={"u": best["u"], "v": best["v"]}).json()
        assert back["surface"] == "twin_mesh_ply" and back["hit"] is not None
        picked = np.asarray(page.evaluate("window.bi.lastPick.position"))
        assert np.linalg.norm(np.subtract(back["hit"]["position"], picked)) < 0.01, (back, picked)
        # Measure on the photo: two clicks through the camera model onto the mesh.
        page.click("#photo-measure")
        box = page.locator("#photo-canvas").bounding_box()
        scale = box["width"] / best["width"]
        for du in (0, 12):  # the point itself and a pixel 12 px beside it, on the same connection
            page.mouse.click(box["x"] + (best["u"] + du) * scale, box["y"] + best["v"] * scale)
            page.wait_for_timeout(700)
        wait_for(page, "document.getElementById('photo-measure-value').textContent !== ''", 60)
        page.click("#photo-next")
        page.wait_for_timeout(800)
        page.evaluate("window.bi.showTab('3d')")
        page.wait_for_timeout(1500)  # the canvas is laid out again before anything is projected

        # Measure the bolt pitch on the cloud: two clicks at the bolts' ends, 0.4 m away (a click lands on whole
        # CSS pixels, 0.3 mm here).
        page.evaluate("window.bi.setMode('measure')")
        page.fill("#pick-radius", "24")  # 12 mm at 0.4 m: the sampled end faces are sparse near their axes
        page.evaluate(f"window.bi.view.lookAt({mid.tolist()}, {(mid + facing * 0.4 + [0.0, 0.0, 0.03]).tolist()})")
        page.wait_for_timeout(1500)
        for top in (top_a, top_b):
            x, y = page.evaluate(f"window.bi.view.project({top.tolist()})")
            page.mouse.click(x, y)
            page.wait_for_timeout(300)
            wait_for(page, "window.bi.lastPick !== undefined", 60)
        wait_for(page, "document.getElementById('measure-value').dataset.metres !== ''", 60)
        measured = float(page.get_attribute("#measure-value", "data-metres"))
        truth = float(np.linalg.norm(np.subtract(a["centre"], b["centre"])))
        print(f"bolt pitch: measured {measured * 1000:.2f} mm, truth {truth * 1000:.2f} mm "
              f"(bolts {a['id']} and {b['id']} of {a['connection_id']})")
        assert abs(measured - truth) < 0.002, (measured, truth)
        _shot(page, "04-measure-pitch")

        # Pin the measurement, then find the pin where the report gets it.
        page.click("#measure-pin")
        page.fill("#pin-title", "Bolt pitch check")
        page.select_option("#pin-class", "OBJECT_CLASS_BOLT")
        page.select_option("#pin-cs", "2")
        page.fill("#pin-note", "pitch measured on the cloud")
        page.click("#pin-save")
        wait_for(page, "document.querySelectorAll('#pins li').length > 0", 60)
        pins = demo.client.get(f"/v1/{demo.inspection}/pins").json()["pins"]
        (pin,) = [p for p in pins if p.get("display_name") == "Bolt pitch check"]
        assert pin["condition_state"] == 2 and abs(pin["measurement"]["value"] - measured) < 1e-6
        page.evaluate("window.bi.showTab('ortho')")
        wait_for(page, "document.getElementById('report-pins').textContent.includes('Bolt pitch check')", 60)
        shown = json.loads(page.inner_text("#report-pins"))
        # A bolt-class measurement names no finding: the report leaves it out and the page says why.
        (note,) = [n for n in shown["notes"] if n["pin_id"] == pin["name"].rsplit("/", 1)[-1]]
        assert note["title"] == "Bolt pitch check" and "OBJECT_CLASS_BOLT" in note["reason"], note
        assert not [p for p in shown["pins"] if p["pin_id"] == note["pin_id"]]
        assert pin["position_wgs84"]["latitude_deg"] != 0  # the twin's georeference
        _shot(page, "05-pin-and-report")
        page.evaluate("window.bi.showTab('timeline')")
        wait_for(page, "document.querySelectorAll('.tl-item').length > 0", 60)
        assert "new" in page.inner_text("#timeline")
        _shot(page, "06-timeline")


def test_a_report_link_opens_the_viewer_at_its_finding(demo: Demo) -> None:
    """The reporter's hyperlink of a finding (BuildReportOptions.viewer_base_url) opens the inspection in the
    viewer looking at the finding, with a marker on it."""
    layer = demo.client.get(f"/v1/{demo.inspection}/viewer/layers/report").json()
    assert layer["available"], layer
    linked = [f for f in layer["document"]["findings"] if f["viewer_url"]]
    assert linked and len(linked) == len(layer["document"]["findings"]), layer["document"]["findings"][:2]
    finding = linked[0]
    with browser_page() as page:
        page.goto(f"{finding['viewer_url']}#key={demo.key}")
        focus = wait_for(page, "window.bi && window.bi.ready && window.bi.focus", 300)
        assert focus["finding"] == finding["finding_id"] and focus["photo"] in finding["photos"] + [
            p["image_id"] for p in demo.client.get(f"/v1/{demo.inspection}/viewer/photos", params={
                "at": ",".join(map(str, finding["position_enu"]))}).json()["photos"]]  # seen from a photo of it
        assert np.allclose(focus["at"], finding["position_enu"], atol=1e-3), (focus, finding["position_enu"])
        target = page.evaluate("window.bi.view.controls.target.toArray()")
        assert np.allclose(target, finding["position_enu"], atol=1e-3)
        assert page.evaluate("window.bi.view.stats().visiblePoints") > 0
        page.wait_for_timeout(1500)
        _shot(page, "07-report-link")


def test_another_tenants_key_sees_none_of_it(demo: Demo) -> None:
    _, other = new_tenant(demo.gateway)
    mine, theirs = demo.client, http_of(demo.gateway, other)
    scene = mine.get(f"/v1/{demo.inspection}/viewer/scene").json()
    cloud = next(layer for layer in scene["layers"] if layer["id"] == "cloud")["artifacts"][0]["artifact"]
    built = mine.post(f"/v1/{demo.inspection}/viewer/clouds/{cloud}:tiles").json()
    image = artifact_id("quality-sim/x/images/img_00000.jpg")
    base = f"/v1/{demo.inspection}/viewer"
    ray = {"origin": [0, 0, 10], "direction": [0, 0, -1], "radius_m": 0.05}
    for method, path, body in (("GET", f"{base}/scene", None), ("GET", f"{base}/layers/cameras", None),
                               ("POST", f"{base}/clouds/{cloud}:tiles", None), ("GET", f"{base}/clouds/{cloud}/nodes/r", None),
                               ("POST", f"{base}/clouds/{cloud}:pick", ray), ("GET", f"{base}/photos?at=1,2,3", None),
                               ("POST", f"{base}/photos/img_00000:ray", {"u": 1, "v": 1}),
                               ("GET", f"{base}/files/{image}", None), ("GET", f"{base}/report-pins", None),
                               ("GET", f"/v1/{demo.inspection.rsplit('/inspections/', 1)[0]}/viewer/timeline", None),
                               ("GET", f"/v1/{demo.inspection}/pins", None)):
        got = theirs.request(method, path, json=body)
        assert got.status_code == 404, (path, got.status_code, got.text[:200])
    assert mine.get(f"{base}/clouds/{cloud}/nodes/r").status_code == 200 and built["done"]
