"""Benchmark and acceptance study of the sfm pipeline on the digital twin's splice-plate and girder-span captures.

Per dataset: time per step and per image, peak memory, registered share, mean reprojection error, camera
centre RMSE and largest error after similarity alignment to ground truth. For splice-plate also the dense
acceptance (issue #5), per dense resolution: accuracy (share of dense points within 1-20 mm of the true
surface), completeness (share of the seen plate face within 1-10 mm of a dense point), whether the missing
bolt's hole is a gap (points inside it against the plate's density around it and at control discs on the
plain plate beside it), the dense step's wall and CPU time, and the accuracy after a similarity ICP onto the
truth (diagnostic: what is left is stereo error, what it removes is the camera-centre alignment's). A dense
resolution other than the sparse capture's renders the same shots at that size and runs the sparse step on
them too (the service's defaults: full-resolution features and dense).
When Debian's `colmap` is on PATH the same images go through feature_extractor, matches_importer (the same
pairs) and mapper with the same options, and the times are reported as ratios (ours / colmap).
Environment: SFM_BENCH_SIZE=small (test-sized captures, default) or full (the datasets' full plans at
1024 x 768); SFM_BENCH_DENSE: comma-separated dense resolutions for splice-plate (default 640x480,1024x768
for small, 1024x768 for full; empty: no dense); SFM_BENCH_DATASETS: comma-separated datasets (default all).
The last printed line is one JSON object.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from synthetic_captures import Capture, capture  # noqa: E402

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.sfm import dense, surface  # noqa: E402
from bridgeinspect.sfm.georegistration import alignment_rmse, umeyama  # noqa: E402
from bridgeinspect.sfm.pipeline import ImageSource, Intake, intake  # noqa: E402
from bridgeinspect.sfm.quality import combined_stats  # noqa: E402
from bridgeinspect.sfm.sparse import SparseOptions, camera_centres, run_sparse, to_sim3d  # noqa: E402
from bridgeinspect.sfm.timing import Timings  # noqa: E402

if TYPE_CHECKING:
    import pycolmap

ORIGIN = LocalFrame(-33.8166, 150.8710, 30.0)


DENSE = dense.DenseOptions(neighbor_views=4, threads=2)


def _dense_metrics(rec: pycolmap.Reconstruction, cap: Capture, got: Intake, image_dir: Path) -> dict:
    """Dense cloud of a sparse model in the twin's frame (aligned by its camera centres) against the truth."""
    import pycolmap
    from dense_truth import accuracy_curve, dense_metrics, refit_to_truth

    rec = pycolmap.Reconstruction(rec)
    est, truth = _pairs(rec, cap, got)
    rmse, _ = alignment_rmse(est, truth)
    rec.transform(to_sim3d(umeyama(est, truth)))  # into the twin's frame
    cam = next(iter(rec.cameras.values()))
    t0, c0 = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory() as d:
        cloud = dense.densify(rec, image_dir, Path(d), DENSE)
    t1, c1 = time.perf_counter(), time.process_time()
    raw = len(cloud.points)
    cloud = surface.clean(cloud)
    t2 = time.perf_counter()
    out = {"dense_images": rec.num_reg_images(), "dense_resolution": f"{cam.width}x{cam.height}",
           "camera_alignment_rmse_m": rmse, "dense_seconds": t1 - t0, "dense_cpu_seconds": c1 - c0,
           "clean_seconds": t2 - t1, "raw_points": raw}
    out.update(dense_metrics(cloud.points, np.array(list(camera_centres(rec).values()))))
    moved, info = refit_to_truth(cloud.points)
    out["after_icp_to_truth"] = {"accuracy_curve": accuracy_curve(moved), **info}
    return out


def _dense_study(name: str, kw: dict, size: tuple[int, int]) -> dict:
    """The dense acceptance at another resolution: the same shots rendered at `size`, sparse and dense on them."""
    cap = capture(name, **{**kw, "width": size[0], "height": size[1]})
    work = Path(tempfile.mkdtemp(prefix=f"sfm-bench-dense-{name}-"))
    try:
        srcs = [ImageSource(n, (lambda p, n=n: shutil.copyfile(cap.images / n, p)), ".jpg") for n in cap.names]
        got = intake(srcs, work / "images", frame=ORIGIN)
        t0 = time.perf_counter()
        res = run_sparse(got.images, got.priors, work / "sfm", work / "images", SparseOptions(threads=2))
        sparse_seconds = time.perf_counter() - t0
        return {"sparse_seconds": sparse_seconds, **_dense_metrics(res.models[0].reconstruction, cap, got, work / "images")}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _dense_sizes() -> list[tuple[int, int]]:
    size = os.environ.get("SFM_BENCH_SIZE", "small")
    spec = os.environ.get("SFM_BENCH_DENSE", "640x480,1024x768" if size == "small" else "1024x768")
    return [(int(s.split("x")[0]), int(s.split("x")[1])) for s in spec.split(",") if s.strip()]


def run(name: str, kw: dict) -> dict:
    cap = capture(name, **kw)
    work = Path(tempfile.mkdtemp(prefix=f"sfm-bench-{name}-"))
    try:
        srcs = [ImageSource(n, (lambda p, n=n: shutil.copyfile(cap.images / n, p)), ".jpg") for n in cap.names]
        timings = Timings()
        t0 = time.perf_counter()
        with timings.step("intake"):
            got = intake(srcs, work / "images", frame=ORIGIN)
        res = run_sparse(got.images, got.priors, work / "sfm", work / "images", SparseOptions(threads=2), timings=timings)
        total = time.perf_counter() - t0
        recs = [m.reconstruction for m in res.models]
        stats = combined_stats(recs)
        rmse, err = alignment_rmse(*_pairs(recs[0], cap, got))
        out = {"images": len(cap.names), "registered": stats["registered_images"],
               "registered_share": stats["registered_images"] / len(cap.names), "models": len(recs),
               "mean_reprojection_error_px": stats["mean_reprojection_error_px"],
               "camera_rmse_after_alignment_m": rmse, "camera_max_error_m": float(err.max()),
               "gps_rmse_m": res.models[0].georegistration.rmse_m if res.models[0].georegistration else None,
               "strategy": res.strategy.value, "pairs": res.pair_count, "warnings": res.warnings,
               "steps": timings.as_dict(), "sparse_seconds": total, "seconds_per_image": total / len(cap.names)}
        if name == "splice-plate":
            out["dense"] = {}
            for size in _dense_sizes():
                here = size == (kw.get("width", 640), kw.get("height", 480))
                out["dense"][f"{size[0]}x{size[1]}"] = (_dense_metrics(recs[0], cap, got, work / "images") if here
                                                        else _dense_study(name, kw, size))
        out["colmap_cli"] = _colmap_cli(cap, work)
        return out
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _pairs(rec: pycolmap.Reconstruction, cap: Capture, got: Intake) -> tuple[np.ndarray, np.ndarray]:
    cen = camera_centres(rec)
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    return np.array(list(cen.values())), cap.centres[idx]


def _colmap_cli(cap: Capture, work: Path) -> dict:
    exe = shutil.which("colmap")
    if not exe:
        return {"skipped": "Debian's colmap is not on PATH (apt-get install -y colmap)"}
    db, out = work / "cli.db", work / "cli_sparse"
    o = SparseOptions(threads=2)  # the options our run used, passed to the CLI where COLMAP 3.8 has them
    out.mkdir()
    times = {}
    steps = [
        ("feature_extraction", [exe, "feature_extractor", "--database_path", db, "--image_path", cap.images,
                                "--ImageReader.camera_model", "RADIAL", "--ImageReader.single_camera", "1",
                                "--SiftExtraction.peak_threshold", str(o.sift_peak_threshold),
                                "--SiftExtraction.first_octave", str(o.sift_first_octave),
                                "--SiftExtraction.max_num_features", str(o.max_features),
                                "--SiftExtraction.max_image_size", str(o.max_image_size_px),
                                "--SiftExtraction.num_threads", "2", "--SiftExtraction.use_gpu", "0"]),
        # Both datasets are under 60 images, where our auto strategy is exhaustive too.
        ("matching", [exe, "exhaustive_matcher", "--database_path", db, "--SiftMatching.use_gpu", "0",
                      "--SiftMatching.num_threads", "2"]),
        # Our mapper's options: the EXIF focal length held, two-view tracks kept, weak pairs left out.
        ("mapping", [exe, "mapper", "--database_path", db, "--image_path", cap.images, "--output_path", out,
                     "--Mapper.init_min_num_inliers", str(o.init_min_inliers),
                     "--Mapper.abs_pose_min_num_inliers", str(o.abs_pose_min_inliers),
                     "--Mapper.abs_pose_min_inlier_ratio", str(o.abs_pose_min_inlier_ratio),
                     "--Mapper.min_num_matches", str(o.mapper_min_matches),
                     "--Mapper.tri_ignore_two_view_tracks", str(int(not o.two_view_tracks)),
                     "--Mapper.ba_refine_focal_length", "0", "--Mapper.num_threads", "2"]),
    ]
    peaks = {}
    for step, cmd in steps:
        t = time.perf_counter()
        code, err, peaks[step] = _run_measured([str(c) for c in cmd])
        times[step] = time.perf_counter() - t
        if code:
            return {"error": f"{step}: {err[-400:]}", "seconds": times}
    import pycolmap

    models = sorted((pycolmap.Reconstruction(str(p)) for p in out.iterdir() if p.is_dir()), key=lambda m: -m.num_reg_images())
    reg = models[0].num_reg_images() if models else 0
    return {"seconds": times, "models": len(models), "registered_largest": reg,
            "mean_reprojection_error_px": models[0].compute_mean_reprojection_error() if models else None,
            "peak_memory_bytes": peaks, "peak_memory_bytes_max": max(peaks.values())}


def _run_measured(cmd: list[str]) -> tuple[int, str, int]:
    """Run a command; its exit code, stderr tail and peak RSS in bytes (VmHWM read from /proc while it runs:
    getrusage's children maximum would report this Python process's size at the fork)."""
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, text=True)
        peak = 0
        while proc.poll() is None:
            try:
                for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines():
                    if line.startswith("VmHWM:"):
                        peak = max(peak, int(line.split()[1]) * 1024)
            except (FileNotFoundError, ProcessLookupError, ValueError):
                pass
            time.sleep(0.05)
        err.seek(0)
        return proc.returncode, err.read()[-2000:], peak


def main() -> None:
    size = os.environ.get("SFM_BENCH_SIZE", "small")
    plans = {"small": {"splice-plate": {"count": 33}, "girder-span": {"count": 40}},
             "full": {"splice-plate": {"count": 126, "width": 1024, "height": 768},
                      "girder-span": {"count": None, "width": 1024, "height": 768}}}[size]
    only = [n for n in os.environ.get("SFM_BENCH_DATASETS", "").split(",") if n]
    result = {"size": size}
    for name, kw in plans.items():
        if only and name not in only:
            continue
        r = run(name, kw)
        cli = r.get("colmap_cli", {}).get("seconds")
        if cli:
            r["ratio_vs_colmap"] = {k: r["steps"].get(k, {}).get("seconds", 0) / v for k, v in cli.items() if v}
        print(f"{name}: {json.dumps({k: v for k, v in r.items() if k != 'steps'})}", file=sys.stderr)
        result[name] = r
    print(json.dumps(result))


if __name__ == "__main__":
    main()
