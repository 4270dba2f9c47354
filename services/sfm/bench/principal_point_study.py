"""How far a sparse model's data move the principal point: global bundle adjustment with it held (as the pipeline
does) and free, the chi-square drop, and the formal standard deviation of cx, cy from the profile's curvature
(each held 20 px off the free optimum, everything else re-adjusted). One thread: reproducible.

    .venv/bin/python services/sfm/bench/real_photos.py PHOTOS --no-cli --save-model /tmp/model
    .venv/bin/python services/sfm/bench/principal_point_study.py /tmp/model --calibration PHOTOS/K.txt

Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pycolmap

STEP_PX = 20.0


def _adjust(rec: pycolmap.Reconstruction, principal_point: bool, focal: bool = True) -> tuple[float, int]:
    bo = pycolmap.BundleAdjustmentOptions()
    bo.refine_focal_length, bo.refine_extra_params, bo.refine_principal_point = focal, True, principal_point
    bo.print_summary = False
    bo.ceres.solver_options.num_threads = 1
    cfg = pycolmap.BundleAdjustmentConfig()
    for iid in rec.reg_image_ids():
        cfg.add_image(iid)
    cfg.fix_gauge(pycolmap.BundleAdjustmentGauge.THREE_POINTS)
    s = pycolmap.create_default_bundle_adjuster(bo, cfg, rec).solve()
    rec.update_point_3d_errors()
    return float(s.todict()["ceres_summary"]["final_cost"]), int(s.num_residuals)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--calibration", type=Path, help="published 3 x 3 K matrix (text)")
    a = ap.parse_args()
    rec = pycolmap.Reconstruction(str(a.model))
    cid = next(iter(rec.cameras))
    held, free = pycolmap.Reconstruction(rec), pycolmap.Reconstruction(rec)
    c_held, n = _adjust(held, False)
    c_free, _ = _adjust(free, True)
    variance = 2 * c_held / n
    out = {"held": list(map(float, held.cameras[cid].params)), "free": list(map(float, free.cameras[cid].params)),
           "reprojection_held_px": float(held.compute_mean_reprojection_error()),
           "reprojection_free_px": float(free.compute_mean_reprojection_error()),
           "chi2_drop": 2 * (c_held - c_free) / variance, "residuals": n}
    pp = np.asarray(free.cameras[cid].params)
    for axis, name in ((1, "cx"), (2, "cy")):
        costs = []
        for s in (-STEP_PX, STEP_PX):
            trial = pycolmap.Reconstruction(free)
            cam = trial.cameras[cid]
            p = pp.copy()
            p[axis] += s
            cam.params = p
            trial.cameras[cid] = cam
            costs.append(_adjust(trial, False)[0])
        k = (2 * costs[0] + 2 * costs[1] - 4 * c_free) / variance / (2 * STEP_PX**2)
        out[f"{name}_sigma_px"] = float(1 / np.sqrt(k)) if k > 0 else None
    if a.calibration:
        K = np.loadtxt(a.calibration).reshape(3, 3)
        out["published_principal_point"] = [float(K[0, 2]), float(K[1, 2])]
        out["free_minus_published_px"] = [float(pp[1] - K[0, 2]), float(pp[2] - K[1, 2])]
    for k, v in out.items():
        print(f"{k}: {v}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
