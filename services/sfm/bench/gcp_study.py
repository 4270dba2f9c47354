"""Ground control points on real photos: a folder of photos and its OpenDroneMap gcp_list.txt through sparse
reconstruction, then the control-point fit with every point in turn held out as a check point (leave-one-out).

Prints, per held-out point, its check error and the fit's control RMSE; then the fit over all points (control RMSE
and each point's residual), the model's scale against the surveyed distances between points, and timings. The last
printed line is one JSON object. Photos stay where they are (a scratch copy goes to the work folder).

    .venv/bin/python services/sfm/bench/gcp_study.py /work/data/photos/copr/images \
        --gcp-list /work/data/photos/copr/gcp_list.txt --max-image-size 2400
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from real_photos import SUFFIXES, _copier  # noqa: E402

from bridgeinspect.core.geodesy import LocalFrame  # noqa: E402
from bridgeinspect.sfm.control_points import ControlPoint, fit_control  # noqa: E402
from bridgeinspect.sfm.gcp_list import ListedPoint, parse_gcp_list  # noqa: E402
from bridgeinspect.sfm.pipeline import ImageSource, intake  # noqa: E402
from bridgeinspect.sfm.quality import combined_stats  # noqa: E402
from bridgeinspect.sfm.sparse import SparseOptions, run_sparse  # noqa: E402
from bridgeinspect.sfm.timing import Timings  # noqa: E402


def control_points(listed: list[ListedPoint], frame: LocalFrame, held_out: str | None) -> list[ControlPoint]:
    """The listed points in the frame's ENU metres; `held_out` becomes a check point."""
    out = []
    for p in listed:
        enu = frame.geodetic_to_enu(np.array([[p.latitude_deg, p.longitude_deg, p.height_m]]))[0]
        out.append(ControlPoint(p.name, enu, tuple(p.observations), check=p.name == held_out))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("photos", type=Path)
    ap.add_argument("--gcp-list", type=Path, required=True)
    ap.add_argument("--max-image-size", type=int, default=3200, help="longest side for feature extraction, px")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--work", type=Path, default=None)
    ap.add_argument("--model", type=Path, default=None,
                    help="a COLMAP model folder from an earlier run of this study (its work/sfm/sparse/0): skips sparse")
    args = ap.parse_args()

    photos = sorted(p for p in args.photos.iterdir() if p.suffix.lower() in SUFFIXES)
    listed = parse_gcp_list(args.gcp_list.read_text())
    names = {p.name for p in photos}
    for p in listed:  # observations of photos not in the folder cannot be used
        p.observations = [o for o in p.observations if o[0] in names]
    lat = float(np.mean([p.latitude_deg for p in listed]))
    lon = float(np.mean([p.longitude_deg for p in listed]))
    frame = LocalFrame(lat, lon, float(np.mean([p.height_m for p in listed])))

    work = args.work or Path(tempfile.mkdtemp(prefix="gcp-study-"))
    timings = Timings()
    t0 = time.perf_counter()
    if args.model is not None:
        import pycolmap

        rec = pycolmap.Reconstruction(str(args.model))
        model_count = 1
        # intake's file names are NNNNN_<image id><suffix>; the image id is the photo's own name here
        file_of = {im.name.split("_", 1)[1].rsplit(".", 1)[0]: im.name for im in rec.images.values()}
    else:
        sources = [ImageSource(p.name, _copier(p), p.suffix.lower()) for p in photos]
        with timings.step("intake"):
            got = intake(sources, work / "images")
        file_of = {image_id: name for name, image_id in got.image_ids.items()}  # intake renames the files it keeps
        result = run_sparse(got.images, got.priors, work / "sfm", work / "images",
                            SparseOptions(threads=args.threads, max_image_size_px=args.max_image_size),
                            timings=timings)
        model_count = len(result.models)
        rec = max((m.reconstruction for m in result.models), key=lambda r: r.num_reg_images())
    for p in listed:
        p.observations = [(file_of[o[0]], o[1], o[2]) for o in p.observations if o[0] in file_of]
    sparse_s = time.perf_counter() - t0
    stats = combined_stats([rec])
    print(f"sparse: {rec.num_reg_images()} of {len(photos)} images in the largest of {model_count} models, "
          f"{stats['points']} points, {stats['mean_reprojection_error_px']:.3f} px, {sparse_s:.0f} s", flush=True)

    none = np.zeros((0, 3))
    usable = [p.name for p in listed if len(p.observations) >= 2]
    loo = []
    for name in usable:
        fit, warnings = fit_control(rec, control_points(listed, frame, name), none, none, 1.0)
        if fit is None:
            loo.append({"held_out": name, "fit": None, "warnings": warnings})
            print(f"held out {name}: no fit ({'; '.join(warnings)})")
            continue
        check = [r for r in fit.residuals if r.check]
        row = {"held_out": name, "check_error_m": check[0].error_m if check else None,
               "check_residual_enu_m": check[0].residual_enu_m.round(4).tolist() if check else None,
               "control_rmse_m": fit.rmse(False), "controls_in_fit": fit.control_count,
               "left_out_as_mismarked": [r.gcp_id for r in fit.residuals if not r.check and not r.in_fit]}
        loo.append(row)
        print(f"held out {name}: check error {row['check_error_m']}, control RMSE {row['control_rmse_m']:.3f} m "
              f"over {fit.control_count}", flush=True)

    fit_all, warnings_all = fit_control(rec, control_points(listed, frame, None), none, none, 1.0)
    checks = [r["check_error_m"] for r in loo if r.get("check_error_m") is not None]
    summary = {
        "photos": len(photos), "registered_largest": rec.num_reg_images(), "models": model_count,
        "mean_reprojection_error_px": stats["mean_reprojection_error_px"],
        "listed_points": len(listed), "points_with_2_views": len(usable),
        "leave_one_out_check_rmse_m": float(np.sqrt(np.mean(np.square(checks)))) if checks else None,
        "leave_one_out_check_median_m": float(np.median(checks)) if checks else None,
        "leave_one_out_check_max_m": float(np.max(checks)) if checks else None,
        "all_points_control_rmse_m": fit_all.rmse(False) if fit_all else None,
        "all_points_residuals_m": ({r.gcp_id: round(r.error_m, 4) for r in fit_all.residuals} if fit_all else None),
        "all_points_scale": fit_all.transform.scale if fit_all else None,
        "warnings": warnings_all, "sparse_seconds": round(sparse_s, 1),
        "seconds": {k: v["seconds"] for k, v in timings.as_dict().items()},
        "leave_one_out": loo,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
