"""CPU dense on a saved sparse model at several working resolutions: CPU seconds, wall, points, and each cloud's
completeness and accuracy against a reference cloud (the finest size run, or a saved one).

Run: .venv/bin/python services/sfm/bench/dense_study.py MODEL_DIR IMAGE_DIR --sizes 2832,2000,1600 [--save DIR]
[--reference DIR/2832.npy] [--set sgbm_mode=3way] [--share]. MODEL_DIR is a COLMAP model (real_photos.py --save-model),
IMAGE_DIR the upright images it was mapped on (real_photos.py --work W: W/ours/images). Distances are in model
units, as multiples of the reference cloud's median point spacing (a model without GPS has no scale). CPU seconds are
this process's user + system time (every thread). The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np
import pycolmap
from real_photos import _coverage

from bridgeinspect.sfm import dense


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("images", type=Path)
    ap.add_argument("--sizes", default="2000", help="comma-separated longest sides in pixels")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--save", type=Path, help="write each cloud's points here as SIZE.npy")
    ap.add_argument("--reference", type=Path, help="points (.npy) to measure against; default the finest size run")
    ap.add_argument("--set", action="append", default=[], help="DenseOptions field=value (repeatable)")
    ap.add_argument("--share", action="store_true", help="DenseOptions.share_pairs: one SGBM pair for both its views")
    a = ap.parse_args()
    if a.share:
        a.set.append("share_pairs=true")
    rec = pycolmap.Reconstruction(str(a.model))
    fields = {f.name: f.type for f in dataclasses.fields(dense.DenseOptions)}
    extra = {}
    for kv in a.set:
        k, v = kv.split("=", 1)
        extra[k] = {"int": int, "float": float, "bool": lambda s: s == "true"}.get(str(fields[k]), str)(v)  # type: ignore[operator]
    out: dict = {"model": str(a.model), "options": extra, "shared_pairs": a.share, "load_before": os.getloadavg()[0], "runs": []}
    clouds = {}
    for size in [int(s) for s in a.sizes.split(",")]:
        opts = dense.DenseOptions(image_size_px=size, threads=a.threads, **extra)
        stats: list = []
        t0, c0 = time.perf_counter(), _cpu()
        cloud = dense.densify(rec, a.images, Path("/tmp"), opts, stats=stats)
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
        pts = cloud.points if cloud is not None else np.zeros((0, 3))
        clouds[size] = pts
        if a.save:
            a.save.mkdir(parents=True, exist_ok=True)
            np.save(a.save / f"{size}.npy", pts.astype(np.float32))
        out["runs"].append({"size_px": size, "cpu_s": cpu, "wall_s": wall, "points": len(pts), "load": os.getloadavg()[0],
                            "view_seconds": [round(v.seconds, 1) for v in stats]})
        print(f"{size} px: {len(pts):,} points, {cpu:.1f} CPU s, {wall:.1f} s wall, load {os.getloadavg()[0]:.1f}",
              flush=True)
    ref = np.load(a.reference) if a.reference else clouds[max(clouds)]
    import open3d as o3d

    spacing = float(np.median(np.asarray(o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(ref.astype(float))).compute_nearest_neighbor_distance())))
    out["reference"], out["reference_points"], out["spacing"] = str(a.reference or max(clouds)), len(ref), spacing
    for run in out["runs"]:
        pts = clouds[run["size_px"]]
        if len(pts) and (a.reference or run["size_px"] != max(clouds)):
            run["accuracy"] = _coverage(pts, ref, spacing)  # its points near the reference
            run["completeness"] = _coverage(ref, pts, spacing)  # the reference's points near it
            print(f"{run['size_px']} px vs reference: accuracy {run['accuracy']}, completeness {run['completeness']}")
    out["load_after"] = os.getloadavg()[0]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
