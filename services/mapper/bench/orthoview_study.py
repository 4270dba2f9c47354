"""Issue #19's orthoview acceptance on the digital twin: the pipeline's capture of the default twin (seed 7,
159 images 640x480, true cameras) and the twin's mesh, through the orthoview library as the operation runs it.

1. GSD: the span's under-deck at the requested GSD, pixels x GSD against the view's extent.
2. Scale: the four flange splices of span 1 (96 bolt heads on a 80 mm pitch, seen from below) measured on
   the texture of an under-deck crop: each head located on the image by its blob (difference of Gaussians,
   sub-pixel centroid), then one similarity from the twin's bolt positions to the measured ones: its scale
   error is the texture's scale error, its residuals the registration.
3. Seams: `orthoview.seam_share` on the span's under-deck, with and without gains and blending.
4. Defects: each twin defect on the span's deck underside drawn from its true outline; its texture's centroid
   (pixels whose colour departs from the surrounding ring) against the drawn centroid, in GSD.
5. Time per square metre of view at 2 mm GSD (a 2 m x 2 m crop under the deck).

    python services/mapper/bench/orthoview_study.py [--gsd-mm 5]

The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import twin_capture as tc  # noqa: E402

from bridgeinspect.mapper import requests as rq  # noqa: E402
from bridgeinspect.mapper.cameras import Views  # noqa: E402
from bridgeinspect.mapper.orthoframes import (  # noqa: E402
    BridgeAxes,
    ViewFrame,
    ViewRequest,
    bridge_axes,
    ray_start,
    view_frame,
)
from bridgeinspect.mapper.orthoview import DepthModel, TextureStats, depth_model, seam_share, texture  # noqa: E402
from bridgeinspect.mapper.surface import Surface, load_surface  # noqa: E402
from bridgeinspect.mapper.v1 import mapper_pb2 as pb  # noqa: E402

OUT = Path(os.environ.get("ORTHOVIEW_STUDY_OUT", "/tmp/orthoview-study"))


def _log(*a: object) -> None:
    print(*a, file=sys.stderr, flush=True)


def _setup() -> tuple[tc.Capture, Views, Surface, BridgeAxes, Callable[[int], np.ndarray]]:
    cap = tc.capture(640, 480)
    views = rq.views_from_inline(pb.CameraSet(images=[si.view for si in cap.images],
                                              cameras=[cap.response.camera])).views
    surface = load_surface(cap.mesh_ply())
    ax = bridge_axes(surface.vertices, axis_hint=views.centres, heading_hint=np.array([1.0, 0.0, 0.0]),
                     cast=surface.cast)

    def image(v: int) -> np.ndarray:
        im = cv2.imread(str(cap.store.root / cap.images[v].view.image.key))
        return cv2.cvtColor(im, cv2.COLOR_BGR2RGB)

    return cap, views, surface, ax, image


def _render(views: Views, surface: Surface, ax: BridgeAxes, image: Callable[[int], np.ndarray], req: ViewRequest, *,
            blend: bool = True) -> tuple[ViewFrame, DepthModel, np.ndarray, np.ndarray, TextureStats, float]:
    fr = view_frame(req, ax)
    start = ray_start(fr, ax, req.kind, views.centres[views.axes[:, 2] > 0.5, 2])
    t0 = time.perf_counter()
    model = depth_model(surface, fr, start_m=start)
    rgb, label, stats = texture(model, surface, views, image, blend=blend)
    return fr, model, rgb, label, stats, time.perf_counter() - t0


def _blob_centre(gray: np.ndarray, uv: np.ndarray, radius_px: float) -> np.ndarray | None:
    """Sub-pixel centre of the dark bolt head nearest `uv` on the texture: the darkest point of the image
    smoothed at the head's scale within 1.5 radii, then the darkness-weighted centroid (darkness below the
    ring 1.6 to 2.4 radii around it) within one radius of it."""
    h, w = gray.shape
    r = int(np.ceil(3 * radius_px))
    c0, r0 = int(uv[0]), int(uv[1])
    if c0 - 2 * r < 0 or r0 - 2 * r < 0 or c0 + 2 * r >= w or r0 + 2 * r >= h:
        return None
    win = gray[r0 - 2 * r:r0 + 2 * r + 1, c0 - 2 * r:c0 + 2 * r + 1]
    smooth = cv2.GaussianBlur(win, (0, 0), 0.7 * radius_px)
    yy, xx = np.mgrid[-2 * r:2 * r + 1, -2 * r:2 * r + 1].astype(float)
    near = np.hypot(xx + c0 + 0.5 - uv[0], yy + r0 + 0.5 - uv[1]) <= 1.5 * radius_px
    k = np.argmin(np.where(near, smooth, np.inf))
    py, px = np.unravel_index(k, smooth.shape)
    d = np.hypot(xx - xx[py, px], yy - yy[py, px])
    ring = (d >= 1.6 * radius_px) & (d <= 2.4 * radius_px)
    wgt = np.clip(np.median(win[ring]) - win, 0, None) * (d <= radius_px)
    if wgt.sum() <= 0:
        return None
    return np.array([c0 + (wgt * xx).sum() / wgt.sum() + 0.5, r0 + (wgt * yy).sum() / wgt.sum() + 0.5])


def _similarity(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray]:
    """Umeyama similarity src -> dst (2D): scale and residuals (N,)."""
    ms, md = src.mean(0), dst.mean(0)
    a, b = src - ms, dst - md
    u, s, vt = np.linalg.svd(b.T @ a / len(src))
    d = np.sign(np.linalg.det(u @ vt))
    rot = u @ np.diag([1, d]) @ vt
    scale = (s * [1, d]).sum() / (a ** 2).sum(1).mean()
    res = dst - (md + scale * (a @ rot.T))
    return float(scale), np.linalg.norm(res, axis=1)


def bolt_scale(cap: tc.Capture, views: Views, surface: Surface, ax: BridgeAxes, image: Callable[[int], np.ndarray],
               gsd_m: float) -> dict:
    gt = cap.ground_truth()
    conns = {c["id"] for c in gt["connections"] if c["kind"] == "flange_splice" and c["centre"][0] < 30}
    rows = [b for b in gt["bolts"] if b["connection_id"] in conns and b["present"]]
    bolts = np.array([b["centre"] for b in rows])
    conn_of = np.array([b["connection_id"] for b in rows])
    centre = bolts.mean(0)
    req = ViewRequest("under_deck", gsd_m, 16384, centre=centre, width_m=0.8, height_m=float(np.ptp(bolts[:, 1])) + 0.4)
    fr, model, rgb, label, stats, secs = _render(views, surface, ax, image, req)
    cv2.imwrite(str(OUT / "flange_splices.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    gray = rgb.astype(np.float32).mean(axis=2)
    uv, _ = fr.to_pixels(bolts)
    radius_px = 0.018 / gsd_m  # the head with its washer, about 36 mm across on an M22
    got = [(_blob_centre(gray, p, radius_px), p, c) for p, c in zip(uv, conn_of, strict=True)]
    meas = np.array([g for g, _, _ in got if g is not None])
    true = np.array([p for g, p, _ in got if g is not None])
    conn = np.array([c for g, _, c in got if g is not None])
    # Each splice's bolt grid on its own (24 heads, 0.4 m x 0.24 m): its size as measured over its true size.
    per_grid = {}
    for c in np.unique(conn):
        m = conn == c
        if m.sum() >= 6:
            sc, rr = _similarity(true[m], meas[m])
            ok = rr < 3 * np.median(rr) + 1e-9
            sc, _ = _similarity(true[m][ok], meas[m][ok])
            per_grid[int(c)] = {"heads": int(ok.sum()), "scale_error_pct": round(100 * (sc - 1), 3)}
    scale, res = _similarity(true, meas)
    keep = res < 3 * np.median(res) + 1e-9
    scale_k, res_k = _similarity(true[keep], meas[keep])
    # The pitch as measured: neighbours 80 mm apart along the girder, their measured distance in metres.
    d_true = np.linalg.norm(true[:, None] - true[None], axis=2) * gsd_m
    pairs = np.argwhere((np.abs(d_true - 0.08) < 1e-3) & np.triu(np.ones_like(d_true, bool), 1))
    d_meas = np.linalg.norm(meas[pairs[:, 0]] - meas[pairs[:, 1]], axis=1) * gsd_m
    return {"bolts": len(bolts), "measured": int(len(meas)), "inliers": int(keep.sum()), "gsd_mm": gsd_m * 1000,
            "scale_error_pct": round(100 * (scale_k - 1), 3), "scale_error_all_pct": round(100 * (scale - 1), 3),
            "residual_median_px": round(float(np.median(res_k)), 3), "residual_p90_px": round(float(np.percentile(res_k, 90)), 3),
            "pitch_pairs": int(len(pairs)), "pitch_measured_mm_median": round(1000 * float(np.median(d_meas)), 2),
            "pitch_true_mm": 80.0, "per_grid": per_grid, "images_used": len(stats.images_used), "seconds": round(secs, 1)}


def _defect_offsets(gt: dict, fr: ViewFrame, rgb: np.ndarray, hit: np.ndarray, max_shift: int = 8) -> list[dict]:
    """Per areal twin defect on the deck underside inside the view: the shift (pixels = GSD) that best lays its
    drawn outline on its texture (pixels whose CIELAB colour departs from the ring around it), searched over
    +-max_shift pixels; 0 means drawn exactly where the photos show it. Cracks are left out: 1-2 mm wide, they
    are no texture at a centimetre GSD."""
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB).astype(np.float32)
    out = []
    for d in gt["defects"]:
        if d["element_id"] != 1 or d["class"] == "crack":
            continue
        uv, _ = fr.to_pixels(np.array(d["points"], float))
        x0, y0 = uv.min(0)
        x1, y1 = uv.max(0)
        pad = int(max(2 * max_shift, 0.5 * max(x1 - x0, y1 - y0)))
        a0, b0, a1, b1 = int(x0) - pad, int(y0) - pad, int(x1) + pad + 1, int(y1) + pad + 1
        if a0 < 0 or b0 < 0 or a1 > rgb.shape[1] or b1 > rgb.shape[0] or not hit[b0:b1, a0:a1].all():
            continue
        crop = lab[b0:b1, a0:a1]
        poly = np.zeros(crop.shape[:2], np.uint8)
        cv2.fillPoly(poly, [np.round((uv - [a0, b0]) * 8).astype(np.int32)], 1, shift=3)
        ring = cv2.dilate(poly, np.ones((2 * max_shift + 1,) * 2, np.uint8)) == 0
        med = np.median(crop[ring], axis=0)
        mad = np.median(np.abs(crop[ring] - med), axis=0) * 1.4826 + 1.0
        z = np.clip(np.sqrt((((crop - med) / mad) ** 2).sum(axis=2)) - 2, 0, 6)
        best, score = (0, 0), -1.0
        for dy in range(-max_shift, max_shift + 1):
            for dx in range(-max_shift, max_shift + 1):
                sh = np.roll(np.roll(poly, dy, 0), dx, 1)
                s = float((z * sh).sum())
                if s > score:
                    best, score = (dx, dy), s
        out.append({"id": d["id"], "class": d["class"], "offset_gsd": round(float(np.hypot(*best)), 2),
                    "shift_px": list(best), "texture_contrast": round(float(z[poly > 0].mean()), 2)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--gsd-mm", type=float, default=10.0, help="GSD of the whole-span views (seams, defects)")
    ap.add_argument("--bolts-only", action="store_true")
    a = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    cap, views, surface, ax, image = _setup()
    out: dict = {"capture": "default twin seed 7, 159 images 640x480, true cameras", "load": os.getloadavg()[0]}
    _log("bolts ...")
    out["bolt_scale"] = bolt_scale(cap, views, surface, ax, image, 0.003)
    _log(out["bolt_scale"])
    if a.bolts_only:
        print(json.dumps(out))
        return
    g = a.gsd_mm / 1000
    span = ViewRequest("under_deck", g, 16384, span=1)
    fr, model, rgb, label, stats, secs = _render(views, surface, ax, image, span)
    cv2.imwrite(str(OUT / "under_deck_span1.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    plain = _render(views, surface, ax, image, span, blend=False)
    cv2.imwrite(str(OUT / "under_deck_span1_unblended.png"), cv2.cvtColor(plain[2], cv2.COLOR_RGB2BGR))
    share, borders = seam_share(rgb, label, model.depth)
    share0, _ = seam_share(plain[2], plain[3], model.depth)
    share_any, _ = seam_share(rgb, label)
    out["span1_under_deck"] = {
        "gsd_requested_mm": a.gsd_mm, "gsd_achieved_mm": fr.gsd_m * 1000, "width_px": fr.width_px,
        "height_px": fr.height_px, "extent_m": [fr.width_px * fr.gsd_m, fr.height_px * fr.gsd_m],
        "coverage_surface": model.coverage, "coverage_textured": float((label >= 0).mean()),
        "images_used": len(stats.images_used), "seconds": round(secs, 1),
        "seam_share_blended": round(share, 4), "seam_share_blended_geometry_edges_too": round(share_any, 4), "seam_share_unblended": round(share0, 4), "borders": borders,
        "defects": _defect_offsets(cap.ground_truth(), fr, rgb, label >= 0)}
    _log(out["span1_under_deck"])
    crop = ViewRequest("under_deck", 0.002, 16384, centre=np.array([15.0, 0.0, 5.0]), width_m=2.0, height_m=2.0)
    t = _render(views, surface, ax, image, crop)
    out["time_per_m2_at_2mm_s"] = round(t[5] / 4.0, 2)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
