"""Benchmark: frames/s and rays/s at 1024x768 for girder-span; pycolmap SIFT features per image and
geometrically verified matches between neighbouring views on splice-plate and girder-span renders.

    .venv/bin/python services/quality-sim/bench/bench_render.py [--frames 6] [--views 6]

Prints figures and, last, one JSON object. Never gates CI on a time.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import cv2
import numpy as np
import pycolmap

from bridgeinspect.quality_sim.datasets import lock_exposure, plan
from bridgeinspect.quality_sim.render.raycaster import Renderer
from bridgeinspect.quality_sim.twin.bridges import build_bridge


def sift_stats(images: list[np.ndarray]) -> tuple[float, float]:
    """Mean SIFT features per image and mean RANSAC-verified matches between consecutive images."""
    sift = pycolmap.Sift(pycolmap.FeatureExtractionOptions())
    feats = []
    for im in images:
        gray = cv2.cvtColor(im, cv2.COLOR_RGB2GRAY).astype(np.float32) / 255.0
        kp, desc = sift.extract(gray)
        feats.append((np.asarray(kp)[:, :2], np.asarray(desc, np.float32)))
    counts = [f[0].shape[0] for f in feats]
    matcher = cv2.BFMatcher(cv2.NORM_L2)
    verified = []
    for (k1, d1), (k2, d2) in zip(feats[:-1], feats[1:], strict=False):
        pairs = matcher.knnMatch(d1, d2, k=2)
        good = [m for m, n in (p for p in pairs if len(p) == 2) if m.distance < 0.8 * n.distance]
        if len(good) < 8:
            verified.append(0)
            continue
        a = k1[[m.queryIdx for m in good]]
        b = k2[[m.trainIdx for m in good]]
        _, inl = cv2.findFundamentalMat(a, b, cv2.FM_RANSAC, 1.5, 0.999)
        verified.append(int(inl.sum()) if inl is not None else 0)
    return float(np.mean(counts)), float(np.mean(verified))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--views", type=int, default=6)
    a = ap.parse_args()
    result: dict = {}
    shots = lock_exposure(plan("girder-span", seed=0))
    r = Renderer(build_bridge(shots[0].params, shots[0].bridge_seed), lighting=shots[0].lighting)
    r.render(shots[0].camera, shots[0].pose, shots[0].settings)  # warm-up (ray cache, textures)
    sel = shots[:: max(len(shots) // a.frames, 1)][: a.frames]
    t0 = time.perf_counter()
    c0 = time.process_time()
    rays = 0
    for s in sel:
        rays += r.render(s.camera, s.pose, s.settings).rays_cast
    dt = time.perf_counter() - t0
    result["girder_span_fps"] = round(len(sel) / dt, 3)
    result["cpu_s_per_frame"] = round((time.process_time() - c0) / len(sel), 3)
    result["load_average_1min"] = round(os.getloadavg()[0], 2)
    result["cpus"] = os.cpu_count()
    result["rays_per_s"] = round(rays / dt)
    result["rays_per_frame"] = round(rays / len(sel))
    print(f"girder-span 1024x768: {result['girder_span_fps']} frames/s ({result['cpu_s_per_frame']} CPU s/frame, load {result['load_average_1min']}), {result['rays_per_s']:.3g} rays/s ({result['rays_per_frame']} rays/frame)")
    for name in ("splice-plate", "girder-span"):
        shots = lock_exposure(plan(name, seed=0))
        rr = r if name == "girder-span" else Renderer(build_bridge(shots[0].params, shots[0].bridge_seed), lighting=shots[0].lighting)
        start = len(shots) // 3
        imgs = [rr.render(s.camera, s.pose, s.settings).image for s in shots[start : start + a.views]]
        f, m = sift_stats(imgs)
        key = name.replace("-", "_")
        result[f"{key}_sift_features_per_image"] = round(f, 1)
        result[f"{key}_verified_matches_neighbours"] = round(m, 1)
        print(f"{name}: {f:.0f} SIFT features/image, {m:.0f} verified matches between neighbours ({len(imgs)} views)")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
