"""Benchmark: frames/s and rays/s at 1024x768 for girder-span, in one process and in `--procs`
worker processes (one Renderer each, as generate() renders long datasets); pycolmap SIFT features
per image and geometrically verified matches between neighbouring views on splice-plate and
girder-span renders.

    .venv/bin/python services/quality-sim/bench/bench_render.py [--frames 6] [--views 6] [--procs 2]

CPU seconds per frame (time.process_time, all threads of the rendering process) is the figure to
compare on a busy machine; frames/s are wall clock. The speed target (issue 3) is 4 frames/s with
2 processes on 2 cores, i.e. at most 0.5 CPU s per frame. Prints figures and, last, one JSON
object. Never gates CI on a time.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor

import cv2
import numpy as np
import pycolmap

from bridgeinspect.quality_sim.datasets import Shot, lock_exposure, plan
from bridgeinspect.quality_sim.render.raycaster import Renderer
from bridgeinspect.quality_sim.twin.bridges import build_bridge

_WORKER: dict = {}


def _init_worker(shot: Shot) -> None:
    """One Renderer per worker process, warmed up (ray cache, textures) before any timed frame."""
    r = Renderer(build_bridge(shot.params, shot.bridge_seed), lighting=shot.lighting)
    r.render(shot.camera, shot.pose, shot.settings)
    _WORKER["renderer"] = r


def _ready(_: int) -> int:
    time.sleep(0.5)  # each worker takes one of these: both are initialised before the timed batch
    return os.getpid()


def _render_timed(shot: Shot) -> tuple[float, int]:
    c0 = time.process_time()
    rays = _WORKER["renderer"].render(shot.camera, shot.pose, shot.settings).rays_cast
    return time.process_time() - c0, rays


def multi_process(shots: list[Shot], procs: int) -> tuple[float, float]:
    """Frames/s (wall) rendering `shots` in `procs` processes, and the mean CPU s per frame in the workers."""
    with ProcessPoolExecutor(procs, initializer=_init_worker, initargs=(shots[0],)) as ex:
        list(ex.map(_ready, range(procs)))
        t0 = time.perf_counter()
        out = list(ex.map(_render_timed, shots))
        dt = time.perf_counter() - t0
    return len(shots) / dt, float(np.mean([c for c, _ in out]))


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
    ap.add_argument("--procs", type=int, default=2, help="worker processes for the throughput figure (0: skip)")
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
    if a.procs > 0:
        many = shots[:: max(len(shots) // (a.frames * a.procs), 1)][: a.frames * a.procs]
        fps, cpu = multi_process(many, a.procs)
        result[f"girder_span_fps_{a.procs}proc"] = round(fps, 3)
        result[f"cpu_s_per_frame_{a.procs}proc"] = round(cpu, 3)
        print(f"girder-span 1024x768, {a.procs} processes: {fps:.3f} frames/s ({cpu:.3f} CPU s/frame per process, {len(many)} frames)")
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
