"""Any folder of photos through the Reconstruct pipeline (intake, sparse, optionally dense), against Debian's
COLMAP 3.8 CLI on the same photos in the same run.

Prints per step times, registered images, mean reprojection error, every camera's prior, refined focal length and
provenance; with --calibration (a 3 x 3 K matrix as text, e.g. openMVG's K.txt) the refined focal length against
the published one; with the CLI (on PATH) its registered images, reprojection error and focal length, and the
ratio ours / CLI. --dense SIZES (comma-separated longest sides, 0 = full resolution) runs the CPU dense step at
each size; the finest is the reference the others' completeness and accuracy are measured against (share of its
points within 2 / 5 / 10 of its median point spacings of the other cloud, and back).

    .venv/bin/python services/sfm/bench/real_photos.py /work/data/photos/sceaux/images \
        --calibration /work/data/photos/sceaux/images/K.txt --dense 2000,0

The last printed line is one JSON object. Photos stay where they are (a scratch copy goes to the work folder).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_sfm import _run_measured  # noqa: E402

from bridgeinspect.sfm import dense  # noqa: E402
from bridgeinspect.sfm.pipeline import ImageSource, intake  # noqa: E402
from bridgeinspect.sfm.quality import combined_stats  # noqa: E402
from bridgeinspect.sfm.sparse import SparseOptions, SparseResult, run_sparse  # noqa: E402
from bridgeinspect.sfm.timing import Timings  # noqa: E402

SUFFIXES = {".jpg", ".jpeg", ".png", ".tif", ".tiff"}


def _copier(src: Path) -> Callable[[Path], object]:
    return lambda dst: shutil.copyfile(src, dst)


def ours(photos: list[Path], work: Path, threads: int) -> tuple[dict, object, Path]:
    """Our pipeline; (figures, sparse result, image folder)."""
    timings = Timings()
    sources = [ImageSource(p.name, _copier(p), p.suffix.lower()) for p in photos]
    with timings.step("intake"):
        got = intake(sources, work / "images")
    result = run_sparse(got.images, got.priors, work / "sfm", work / "images", SparseOptions(threads=threads),
                        timings=timings)
    stats = combined_stats([m.reconstruction for m in result.models])
    rec = result.models[0].reconstruction
    return {
        "registered": stats["registered_images"], "images": len(photos), "models": len(result.models),
        "registered_largest": rec.num_reg_images(), "points": stats["points"],
        "mean_reprojection_error_px": stats["mean_reprojection_error_px"],
        "cameras": [c.as_dict() for c in result.calibrations],
        "skipped": [s.image_id for s in got.skipped], "warnings": result.warnings,
        "seconds": {k: v["seconds"] for k, v in timings.as_dict().items()},
        "peak_memory_bytes": max(v["peak_memory_bytes"] for v in timings.as_dict().values()),
    }, result, work / "images"


def colmap_cli(image_dir: Path, work: Path, threads: int) -> dict:
    """The CLI with our extraction options and its own mapper defaults (focal length and distortion refined)."""
    exe = shutil.which("colmap")
    if not exe:
        return {"skipped": "Debian's colmap is not on PATH (apt-get install -y colmap)"}
    import pycolmap

    o = SparseOptions()
    db, out = work / "cli.db", work / "cli_sparse"
    out.mkdir(parents=True)
    steps = [
        ("feature_extraction", [exe, "feature_extractor", "--database_path", db, "--image_path", image_dir,
                                "--ImageReader.camera_model", "RADIAL", "--ImageReader.single_camera", "1",
                                "--SiftExtraction.peak_threshold", str(o.sift_peak_threshold),
                                "--SiftExtraction.first_octave", str(o.sift_first_octave),
                                "--SiftExtraction.max_num_features", str(o.max_features),
                                "--SiftExtraction.max_image_size", str(o.max_image_size_px),
                                "--SiftExtraction.num_threads", str(threads), "--SiftExtraction.use_gpu", "0"]),
        ("matching", [exe, "exhaustive_matcher", "--database_path", db, "--SiftMatching.use_gpu", "0",
                      "--SiftMatching.num_threads", str(threads)]),
        ("mapping", [exe, "mapper", "--database_path", db, "--image_path", image_dir, "--output_path", out,
                     "--Mapper.num_threads", str(threads)]),
    ]
    times, peaks = {}, {}
    for step, cmd in steps:
        t = time.perf_counter()
        code, err, peaks[step] = _run_measured([str(c) for c in cmd])
        times[step] = time.perf_counter() - t
        if code:
            return {"error": f"{step}: {err[-400:]}", "seconds": times}
    models = sorted((pycolmap.Reconstruction(str(p)) for p in out.iterdir() if p.is_dir()),
                    key=lambda m: -m.num_reg_images())
    if not models:
        return {"error": "no model", "seconds": times}
    cam = next(iter(models[0].cameras.values()))
    return {"registered_largest": models[0].num_reg_images(), "models": len(models),
            "mean_reprojection_error_px": float(models[0].compute_mean_reprojection_error()),
            "focal_px": float(cam.params[0]), "params": [float(x) for x in cam.params], "seconds": times,
            "peak_memory_bytes": max(peaks.values())}


def _coverage(a: np.ndarray, b: np.ndarray, spacing: float) -> dict[str, float]:
    """Share of a's points within 2 / 5 / 10 spacings of b."""
    import open3d as o3d

    pa, pb = (o3d.geometry.PointCloud(o3d.utility.Vector3dVector(x.astype(float))) for x in (a, b))
    d = np.asarray(pa.compute_point_cloud_distance(pb))
    return {f"within_{k}_spacings": float((d <= k * spacing).mean()) for k in (2, 5, 10)}


def dense_study(result: SparseResult, image_dir: Path, work: Path, sizes: list[int], threads: int,
                sgbm_mode: str = "sgbm") -> list[dict]:
    """Dense at each size; completeness and accuracy against the first size's cloud (model units)."""
    import open3d as o3d

    rec = result.models[0].reconstruction
    runs, clouds = [], []
    for size in sizes:
        side = size or max(max(c.width, c.height) for c in rec.cameras.values())
        opts = dense.DenseOptions(image_size_px=side, threads=threads, sgbm_mode=sgbm_mode)
        stats: list[dict] = []
        t0, c0 = time.perf_counter(), time.process_time()
        cloud = dense.densify(rec, image_dir, work / f"dense_{size}", opts, stats=stats)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        pts = cloud.points if cloud is not None else np.zeros((0, 3))
        clouds.append(pts)
        runs.append({"size_px": side, "wall_s": wall, "cpu_s": cpu, "points": len(pts),
                     "views": [asdict(v) for v in stats]})
        print(f"dense at {side} px: {len(pts)} points, {wall:.1f} s wall, {cpu:.1f} s CPU (this process)", flush=True)
    best = int(np.argmax([r["size_px"] for r in runs]))  # the reference: the finest resolution run
    if len(clouds) > 1 and len(clouds[best]):
        ref = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(clouds[best].astype(float)))
        spacing = float(np.median(np.asarray(ref.compute_nearest_neighbor_distance())))
        for k, (run, pts) in enumerate(zip(runs, clouds, strict=True)):
            if k != best and len(pts):
                run["reference_size_px"], run["spacing_of_reference"] = runs[best]["size_px"], spacing
                run["accuracy_vs_reference"] = _coverage(pts, clouds[best], spacing)
                run["completeness_vs_reference"] = _coverage(clouds[best], pts, spacing)
    return runs


def _focal_from_k(path: Path) -> float:
    k = np.loadtxt(path).reshape(3, 3)
    return float((k[0, 0] + k[1, 1]) / 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("photos", type=Path)
    ap.add_argument("--calibration", type=Path, help="published 3 x 3 K matrix (text)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--no-cli", action="store_true")
    ap.add_argument("--dense", default="", help="comma-separated longest sides; 0 = full resolution")
    ap.add_argument("--work", type=Path)
    ap.add_argument("--fast-stereo", action="store_true", help="SGBM 3-way (ReconstructOptions.dense_fast_stereo)")
    ap.add_argument("--save-model", type=Path, help="write the largest sparse model (COLMAP binary) here")
    a = ap.parse_args()
    photos = sorted(p for p in a.photos.iterdir() if p.suffix.lower() in SUFFIXES)
    work = a.work or Path(tempfile.mkdtemp(prefix="real-photos-"))
    out: dict = {"photos": str(a.photos), "count": len(photos), "load_before": os.getloadavg()[0]}
    t0 = time.perf_counter()
    out["ours"], result, image_dir = ours(photos, work / "ours", a.threads)
    print(f"ours: {out['ours']['registered']}/{len(photos)} registered, "
          f"{out['ours']['mean_reprojection_error_px']:.3f} px", flush=True)
    for c in out["ours"]["cameras"]:
        print(f"  camera {c['camera_id']}: {c['source']} prior {c['prior_focal_px']:.1f} px -> {c['treatment']} "
              f"{c['refined_focal_px']:.1f} px (data alone {c['data_focal_px']:.1f} px)", flush=True)
    if a.save_model:
        a.save_model.mkdir(parents=True, exist_ok=True)
        result.models[0].reconstruction.write(str(a.save_model))
    if not a.no_cli:
        out["colmap_cli"] = colmap_cli(image_dir, work / "cli", a.threads)
        cli = out["colmap_cli"]
        if "mean_reprojection_error_px" in cli:
            out["reprojection_ratio_ours_over_cli"] = out["ours"]["mean_reprojection_error_px"] / cli["mean_reprojection_error_px"]
            print(f"CLI: {cli['registered_largest']}/{len(photos)}, {cli['mean_reprojection_error_px']:.3f} px, "
                  f"focal {cli['focal_px']:.1f} px; ratio ours / CLI {out['reprojection_ratio_ours_over_cli']:.3f}")
    if a.calibration:
        f_pub = _focal_from_k(a.calibration)
        out["published_focal_px"] = f_pub
        cams = out["ours"]["cameras"]
        if cams:
            out["focal_error_percent"] = {"prior": 100 * (cams[0]["prior_focal_px"] / f_pub - 1),
                                          "ours": 100 * (cams[0]["refined_focal_px"] / f_pub - 1)}
        if "focal_px" in out.get("colmap_cli", {}):
            out["focal_error_percent"]["colmap_cli"] = 100 * (out["colmap_cli"]["focal_px"] / f_pub - 1)
        print(f"published focal {f_pub:.1f} px; error (%): {out.get('focal_error_percent')}")
    if a.dense:
        out["dense"] = dense_study(result, image_dir, work / "dense", [int(s) for s in a.dense.split(",")], a.threads,
                                   "3way" if a.fast_stereo else "sgbm")
    out["wall_s"] = time.perf_counter() - t0
    out["load_after"] = os.getloadavg()[0]
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()
