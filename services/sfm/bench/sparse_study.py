"""Sparse-only study on the twin's girder-span (or splice-plate) capture: registered share, reprojection error,
camera centre RMSE and the worst camera after similarity alignment, with the per-image errors of the worst.

    python services/sfm/bench/sparse_study.py [--dataset girder-span --count 40 --strategy auto --mapper incremental]

The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from synthetic_captures import capture  # noqa: E402

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.sfm.georegistration import alignment_rmse  # noqa: E402
from bridgeinspect.sfm.matching import PairingOptions, Strategy  # noqa: E402
from bridgeinspect.sfm.pipeline import ImageSource, intake  # noqa: E402
from bridgeinspect.sfm.quality import combined_stats  # noqa: E402
from bridgeinspect.sfm.sparse import SparseOptions, camera_centres, run_sparse  # noqa: E402
from bridgeinspect.sfm.timing import Timings  # noqa: E402

ORIGIN = LocalFrame(-33.8166, 150.8710, 30.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", default="girder-span")
    ap.add_argument("--count", type=int, default=40)
    ap.add_argument("--strategy", default="auto")
    ap.add_argument("--clusters", type=int, default=0)
    ap.add_argument("--mapper", default="incremental")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--keep", default="", help="keep the work folder here")
    a = ap.parse_args()
    cap = capture(a.dataset, count=a.count or None)
    work = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="sfm-study-"))
    shutil.rmtree(work, ignore_errors=True)
    srcs = [ImageSource(n, (lambda p, n=n: shutil.copyfile(cap.images / n, p)), ".jpg") for n in cap.names]
    timings = Timings()
    t0 = time.perf_counter()
    with timings.step("intake"):
        got = intake(srcs, work / "images", frame=ORIGIN)
    opts = SparseOptions(threads=a.threads, strategy=Strategy(a.strategy), mapper=a.mapper,
                         pairing=PairingOptions(cluster_count=a.clusters))
    res = run_sparse(got.images, got.priors, work / "sfm", work / "images", opts, timings=timings)
    total = time.perf_counter() - t0
    recs = [m.reconstruction for m in res.models]
    stats = combined_stats(recs)
    out = {"dataset": a.dataset, "images": len(cap.names), "registered": stats["registered_images"],
           "models": len(recs), "model_sizes": [r.num_reg_images() for r in recs],
           "mean_reprojection_error_px": stats["mean_reprojection_error_px"], "strategy": res.strategy.value,
           "pairs": res.pair_count, "gps_prior_used": res.gps_prior_used, "warnings": res.warnings,
           "steps": {k: round(v["seconds"], 1) for k, v in timings.as_dict().items()}, "seconds": total}
    cen = camera_centres(recs[0])
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    rmse, err = alignment_rmse(np.array(list(cen.values())), cap.centres[idx])
    worst = np.argsort(-err)[:6]
    out.update(camera_rmse_after_alignment_m=rmse, camera_max_error_m=float(err.max()),
               worst={cap.names[idx[k]]: round(float(err[k]), 3) for k in worst},
               unregistered=sorted(set(cap.names) - {got.image_ids[n] for r in recs for n in camera_centres(r)}))
    for r in recs[:1]:
        for c in r.cameras.values():
            out.setdefault("cameras", []).append([c.model_name, [round(float(x), 4) for x in c.params]])
    out["true_camera"] = cap.camera
    print(json.dumps(out))


if __name__ == "__main__":
    main()
