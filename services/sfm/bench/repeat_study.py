"""Repeat study (issue #12): the same captures reconstructed many times, to show that the sparse pipeline gives
the same model every time, idle or under load, at any thread count.

Each run is the whole sparse pipeline from intake (a fresh work folder, a fresh COLMAP database) on the test-sized
captures, with the options the tests use: splice-plate (33 images, 3 rings of 11 around the plate, the sparse
tests' fixture), splice-ring-17 (every other of those 33, the contract test's 17 images) and girder-span (40 images,
GPS-clustered matching in 3 clusters, window 10). Per run: models, registered images (summed over the models:
never more than the images), camera centre RMSE and worst camera after similarity alignment to the truth, GPS
RMSE, mean reprojection error, wall time, the 1-minute load average, and a SHA-256 over every model's poses,
points and camera parameters (equal digests: bit-identical models).

    python services/sfm/bench/repeat_study.py [--runs 20 --busy 0 --threads 2 --datasets splice-plate,...]

``--busy N`` keeps N CPU-bound processes spinning beside the study (the issue's "two busy processes beside
it"); ``--threads 1,2,4`` cycles the pycolmap thread count over the runs. The last printed line is one JSON
object.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from synthetic_captures import Capture, capture  # noqa: E402

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.sfm.georegistration import alignment_rmse  # noqa: E402
from bridgeinspect.sfm.matching import PairingOptions, Strategy  # noqa: E402
from bridgeinspect.sfm.pipeline import ImageSource, Intake, intake  # noqa: E402
from bridgeinspect.sfm.quality import combined_stats, digest  # noqa: E402
from bridgeinspect.sfm.sparse import SparseOptions, camera_centres, run_sparse  # noqa: E402

if TYPE_CHECKING:
    import pycolmap

ORIGIN = LocalFrame(-33.8166, 150.8710, 30.0)
# name: (capture, count, every k-th image, sparse options beyond threads) as the tests run them
DATASETS = {
    "splice-plate": ("splice-plate", 33, 1, {}),
    "splice-ring-17": ("splice-plate", 33, 2, {}),
    "girder-span": ("girder-span", 40, 1, {"strategy": Strategy.GPS_CLUSTERED,
                                           "pairing": PairingOptions(window=10, cluster_count=3)}),
}


def dense_figures(rec: pycolmap.Reconstruction, cap: Capture, got: Intake, image_dir: Path, views: int) -> dict:
    """The sparse tests' dense check (test_sparse.py: 8 reference views; 0: every view, test_dense_twin.py):
    the model moved onto the twin by its camera centres, SGBM with 4 sources on 2 threads, cleaned, measured."""
    import pycolmap
    from dense_truth import dense_metrics, signed_distances, splice_truth

    from bridgeinspect.sfm import dense, surface
    from bridgeinspect.sfm.georegistration import umeyama
    from bridgeinspect.sfm.sparse import to_sim3d

    rec = pycolmap.Reconstruction(rec)
    cen = camera_centres(rec)
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    rec.transform(to_sim3d(umeyama(np.array(list(cen.values())), cap.centres[idx])))
    with tempfile.TemporaryDirectory() as d:
        cloud = dense.densify(rec, image_dir, Path(d), dense.DenseOptions(neighbor_views=4, threads=2,
                                                                         max_reference_views=views))
    cloud = surface.clean(cloud)
    m = dense_metrics(cloud.points, np.array(list(camera_centres(rec).values())))
    sd = signed_distances(np.array([p.xyz for p in rec.points3D.values()]), splice_truth())
    return {"reference_views": views, "accuracy_5mm": m["accuracy_curve"]["5mm"],
            "accuracy_10mm": m["accuracy_curve"]["10mm"], "completeness_5mm": m["completeness_curve"]["5mm"],
            "completeness_10mm": m["completeness_curve"]["10mm"],
            "median_signed_error_mm": m["median_signed_error_mm"],
            "sparse_offset_mm": float(np.median(sd[np.abs(sd) < 0.02])) * 1000,
            "hole_over_control": m["missing_bolt_holes"][0]["hole_over_control"]}


def one_run(name: str, threads: int, seed: int = 0, dense_views: int | None = None) -> dict:
    cap_name, count, every, extra = DATASETS[name]
    cap = capture(cap_name, count=count)
    names = cap.names[::every]
    work = Path(tempfile.mkdtemp(prefix=f"sfm-repeat-{name}-"))
    try:
        srcs = [ImageSource(n, (lambda p, n=n: shutil.copyfile(cap.images / n, p)), ".jpg") for n in names]
        t0 = time.perf_counter()
        got = intake(srcs, work / "images", frame=ORIGIN)
        res = run_sparse(got.images, got.priors, work / "sfm", work / "images", SparseOptions(threads=threads, seed=seed,
                                                                                           **extra))
        seconds = time.perf_counter() - t0
        recs = [m.reconstruction for m in res.models]
        stats = combined_stats(recs)
        cen = camera_centres(recs[0])
        idx = [cap.names.index(got.image_ids[n]) for n in cen]
        rmse, err = alignment_rmse(np.array(list(cen.values())), cap.centres[idx])
        geo = res.models[0].georegistration
        out = {"images": len(names), "models": len(recs), "model_sizes": [r.num_reg_images() for r in recs],
                "registered": stats["registered_images"],
                "distinct_registered": len(set().union(*(m.registered_names for m in res.models))),
                "camera_rmse_m": rmse, "camera_max_error_m": float(err.max()),
                "gps_rmse_m": geo.rmse_m if geo else None,
                "mean_reprojection_error_px": stats["mean_reprojection_error_px"], "threads": threads,
                "seed": seed, "seconds": seconds, "load_1min": os.getloadavg()[0], "digest": digest(recs)[:16]}
        if dense_views is not None and cap_name == "splice-plate":
            out["dense"] = dense_figures(recs[0], cap, got, work / "images", dense_views)
        return out
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _spin(stop: mp.Event) -> None:  # type: ignore[valid-type]
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x = (x * 1103515245 + 12345) % 2**31


def summarise(runs: list[dict]) -> dict:
    rmse = [r["camera_rmse_m"] for r in runs]
    return {"runs": len(runs), "single_model_runs": sum(r["models"] == 1 for r in runs),
            "model_counts": sorted({r["models"] for r in runs}),
            "registered_min": min(r["registered"] for r in runs), "registered_max": max(r["registered"] for r in runs),
            "registered_exceeds_images": sum(r["registered"] > r["images"] for r in runs),
            "camera_rmse_m_min": min(rmse), "camera_rmse_m_median": statistics.median(rmse),
            "camera_rmse_m_max": max(rmse), "distinct_digests": len({r["digest"] for r in runs}),
            "seconds_min": min(r["seconds"] for r in runs), "seconds_median": statistics.median(r["seconds"] for r in runs),
            "seconds_max": max(r["seconds"] for r in runs), "load_1min_median": statistics.median(r["load_1min"] for r in runs)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--busy", type=int, default=0, help="CPU-bound processes spinning beside the study")
    ap.add_argument("--threads", default="2", help="pycolmap threads, comma-separated: cycled over the runs")
    ap.add_argument("--datasets", default=",".join(DATASETS))
    ap.add_argument("--seeds", action="store_true", help="run k with SparseOptions.seed = k (equally valid models: "
                    "the spread a change of RANSAC samples gives) instead of seed 0 every time")
    ap.add_argument("--dense-views", type=int, default=None,
                    help="also the sparse tests' dense check on splice-plate with this many reference views (0: all)")
    a = ap.parse_args()
    threads = [int(t) for t in a.threads.split(",")]
    import pycolmap

    pycolmap.logging.minloglevel = 2  # COLMAP's progress log: thousands of lines per run
    names = [n for n in a.datasets.split(",") if n]
    for n in names:  # render (or find cached) before any timing
        capture(DATASETS[n][0], count=DATASETS[n][1])
    stop = mp.Event()
    busy = [mp.Process(target=_spin, args=(stop,), daemon=True) for _ in range(a.busy)]
    for p in busy:
        p.start()
    t0 = time.perf_counter()
    result: dict = {"runs": a.runs, "busy_processes": a.busy, "threads": threads, "cpus": os.cpu_count(),
                    "load_before": os.getloadavg()[0], "seeds_varied": a.seeds,
                    "dense_views": a.dense_views}
    try:
        for name in names:
            runs = []
            for k in range(a.runs):
                r = one_run(name, threads[k % len(threads)], k if a.seeds else 0, a.dense_views)
                runs.append(r)
                print(f"{name} run {k + 1}/{a.runs}: {r['models']} model(s) {r['model_sizes']}, {r['registered']}/"
                      f"{r['images']} registered, camera RMSE {r['camera_rmse_m'] * 1000:.2f} mm, {r['threads']} threads, "
                      f"{r['seconds']:.1f} s, load {r['load_1min']:.1f}, digest {r['digest']}", file=sys.stderr, flush=True)
            result[name] = {"summary": summarise(runs), "per_run": runs}
            if any("dense" in r for r in runs):
                result[name]["summary"]["dense"] = {
                    k: [min(r["dense"][k] for r in runs), max(r["dense"][k] for r in runs)]
                    for k in runs[0]["dense"] if k != "reference_views"}
            s = result[name]["summary"]
            print(f"{name}: {s['single_model_runs']}/{s['runs']} single models, registered {s['registered_min']}-"
                  f"{s['registered_max']}, camera RMSE {s['camera_rmse_m_min'] * 1000:.3f} / "
                  f"{s['camera_rmse_m_median'] * 1000:.3f} / {s['camera_rmse_m_max'] * 1000:.3f} mm, "
                  f"{s['distinct_digests']} distinct digest(s)", file=sys.stderr, flush=True)
    finally:
        stop.set()
        for p in busy:
            p.join(5)
    result["seconds"] = time.perf_counter() - t0
    print(json.dumps(result))


if __name__ == "__main__":
    main()
