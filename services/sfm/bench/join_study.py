"""Issue #15's joining studied on a kept capture: the mapper's pieces mapped once from an `e2e_capture.py --keep`
folder (database with features, matches and ENU pose priors, and the images), cached there, then sfm's joining
(cross-piece matching and merging, the GPS tie, GPS-rejected and unregistered images) run on them as the pipeline
runs it, and the result compared with the twin's true camera centres.

It prints what the cross-piece matcher saw at every seam between pieces (candidate pairs, verified pairs, their
inliers, the angle between the views) and the pieces and camera errors before and after joining. Usage:

    python services/sfm/bench/join_study.py --keep DIR --capture response.pb [--gps-sigma 0.03,0.03]

`--capture` is the SimulateCapture response the kept run flew (its cache folder's response.pb). The last printed
line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pycolmap

from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs
from bridgeinspect.sfm import join
from bridgeinspect.sfm.georegistration import alignment_rmse
from bridgeinspect.sfm.mapping import Refinement, _map, incremental_options
from bridgeinspect.sfm.merge import weld
from bridgeinspect.sfm.sparse import SparseOptions, georegister, match_named_pairs, settle_rejected


def truth_of(capture: Path) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """True camera centres (ENU) and optical axes by image id of a SimulateCapture response."""
    from scipy.spatial.transform import Rotation

    sim = qs.SimulateCaptureResponse.FromString(capture.read_bytes())
    centres, axes = {}, {}
    for im in sim.images:
        c, q = im.view.pose.centre_enu, im.view.pose.rotation
        centres[im.view.image_id] = np.array([c.x, c.y, c.z])
        axes[im.view.image_id] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()[2]  # world-to-camera: row 2
    return centres, axes


def stem(name: str) -> str:
    """The image id of an intake file name ("00012_img_00012.jpg" -> "img_00012")."""
    return name.split("_", 1)[1].rsplit(".", 1)[0]


def pieces(keep: Path, options: SparseOptions) -> list[pycolmap.Reconstruction]:
    """The mapper's pieces of the kept database, mapped once and cached under keep/pieces."""
    cache = keep / "pieces"
    if not cache.exists():
        db = pycolmap.Database.open(keep / "database.db")
        cams = [c.camera_id for c in db.read_all_cameras()]
        db.close()
        # the twin's camera is given calibrated (a hint with distortion): held, as sfm holds it
        refine = Refinement(False, False, frozenset(cams))
        tmp = keep / "pieces.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        recs = _map(keep / "database.db", keep / "images", tmp / "mapper", options, refine, True, 0, lambda *a: None)
        for k, r in enumerate(recs):
            (tmp / str(k)).mkdir(parents=True)
            r.write(tmp / str(k))
        shutil.rmtree(tmp / "mapper")
        tmp.rename(cache)
    out = []
    for d in sorted(cache.iterdir(), key=lambda p: int(p.name)):
        r = pycolmap.Reconstruction()
        r.read(d)
        out.append(r)
    return out


def gps_of(database: Path) -> dict[str, np.ndarray]:
    db = pycolmap.Database.open(database)
    try:
        names = {im.image_id: im.name for im in db.read_all_images()}
        return {names[p.corr_data_id.id]: np.asarray(p.position, float) for p in db.read_all_pose_priors()}
    finally:
        db.close()


def seams(recs: list[pycolmap.Reconstruction], database: Path, centres: dict[str, np.ndarray],
          axes: dict[str, np.ndarray]) -> list[dict]:
    """Per pair of pieces: the image pairs between them the database matched, how many were verified (and at
    what inlier counts), the angle between the views and the camera distance (from the truth)."""
    owner = {im.name: k for k, r in enumerate(recs) for im in r.images.values() if im.has_pose}
    db = pycolmap.Database.open(database)
    try:
        names = {im.image_id: im.name for im in db.read_all_images()}
        ids, geoms = db.read_two_view_geometries()
        inl = {}
        for pid, g in zip(ids, geoms, strict=True):
            inl[pid] = len(np.asarray(g.inlier_matches))
        raw_ids, _ = db.read_all_matches()
    finally:
        db.close()
    found: dict[tuple[int, int], list[tuple[int, float, float]]] = {}
    for pid in raw_ids:
        a, b = (names[i] for i in pycolmap.pair_id_to_image_pair(pid))
        ka, kb = owner.get(a), owner.get(b)
        if ka is None or kb is None or ka == kb:
            continue
        sa, sb = stem(a), stem(b)
        ang = float(np.degrees(np.arccos(np.clip(axes[sa] @ axes[sb], -1, 1))))
        found.setdefault((min(ka, kb), max(ka, kb)), []).append(
            (inl.get(pid, 0), ang, float(np.linalg.norm(centres[sa] - centres[sb]))))
    out = []
    for (ka, kb), rows in sorted(found.items()):
        v = np.array(rows)
        ver = v[v[:, 0] > 0]
        out.append({"pieces": [ka, kb], "sizes": [recs[ka].num_reg_images(), recs[kb].num_reg_images()],
                    "pairs_matched": len(v), "pairs_verified": len(ver),
                    "verified_ge_25": int((v[:, 0] >= 25).sum()),
                    "inliers_median": float(np.median(ver[:, 0])) if len(ver) else 0.0,
                    "inliers_max": float(v[:, 0].max()),
                    "angle_deg_median_verified": float(np.median(ver[:, 1])) if len(ver) else None,
                    "angle_deg_median_all": float(np.median(v[:, 1])), "distance_m_median": float(np.median(v[:, 2]))})
    return out


def camera_error(recs: list[pycolmap.Reconstruction], centres: dict[str, np.ndarray]) -> dict:
    names = [im.name for r in recs for im in r.images.values() if im.has_pose]
    est = np.array([im.projection_center() for r in recs for im in r.images.values() if im.has_pose])
    gt = np.array([centres[stem(n)] for n in names])
    rmse, err = alignment_rmse(est, gt)
    return {"registered": len(names), "rmse_m": round(rmse, 4), "max_m": round(float(err.max()), 3),
            "median_m": round(float(np.median(err)), 4), "over_0_1_m": int((err > 0.1).sum())}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--keep", required=True, help="an e2e_capture.py --keep folder")
    ap.add_argument("--capture", required=True, help="the SimulateCapture response.pb it flew")
    ap.add_argument("--gps-sigma", default="0.03,0.03", help="H,V metres the kept run stated")
    ap.add_argument("--seam-points", action="store_true",
                    help="experiment: the GPS tie re-triangulates the joined model across its seams (down to the "
                         "cross-piece minimum of inliers) before its adjustment; not the pipeline's default")
    a = ap.parse_args()
    keep = Path(a.keep)
    sh, sv = (float(x) for x in a.gps_sigma.split(","))
    options = SparseOptions(gps_sigma_h_m=sh, gps_sigma_v_m=sv, threads=2)
    centres, axes = truth_of(Path(a.capture))
    t0 = time.perf_counter()
    recs = pieces(keep, options)
    t_map = time.perf_counter() - t0
    work = keep / "study"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    database = work / "database.db"
    shutil.copyfile(keep / "database.db", database)  # cross-piece matching writes into it
    gps = gps_of(database)
    print(f"{len(recs)} pieces ({', '.join(str(r.num_reg_images()) for r in recs)}), mapped in {t_map:.0f} s",
          file=sys.stderr)
    before = seams(recs, database, centres, axes)
    for s in before:
        print(f"  seam {s}", file=sys.stderr)
    t1 = time.perf_counter()
    mo = incremental_options(options, Refinement(False, False, frozenset(recs[0].cameras)), True)
    models, warnings = join.merge_step([pycolmap.Reconstruction(r) for r in recs], False, database, keep / "images",
                                       work, gps, options, mo, lambda *x: None,
                                       lambda pairs, n: match_named_pairs(database, work, pairs, options,
                                                                          lambda *x: None, min_inliers=n, stage="merge"))
    after_matching = seams([m.reconstruction for m in models], database, centres, axes)
    if len(models) > 1:
        seam = incremental_options(options, Refinement(False, False, frozenset(recs[0].cameras)), True)
        seam.min_num_matches = join.CROSS_MIN_INLIERS
        models, w = join.tie_by_gps(models, gps, options, georegister, None if not a.seam_points else
                                    lambda rec: weld(rec, database, keep / "images", work / "weld_tie", seam))
        warnings += w
    left_out: dict[str, str] = {}
    registered = set().union(*({im.name for im in m.reconstruction.images.values() if im.has_pose} for m in models))
    late = sorted(set(gps) - registered)
    for k, m in enumerate(models):
        if georegister(m, gps, options) is None:
            found, dropped = settle_rejected(m, database, gps, options, late if k == 0 else [])
            warnings += [f"model {k}: {f}" for f in found]
            left_out.update(dropped)
    t_join = time.perf_counter() - t1
    out = {"pieces": [r.num_reg_images() for r in recs], "seams": before, "seams_after_matching": after_matching,
           "models": [m.reconstruction.num_reg_images() for m in models],
           "joins": [[(j.piece, j.method, j.support, round(j.expected_error, 4)) for j in m.joins] for m in models],
           "camera_error_pieces_each": [camera_error([r], centres) for r in recs],
           "camera_error": camera_error([m.reconstruction for m in models], centres), "left_out": left_out,
           "warnings": warnings, "join_seconds": round(t_join, 1)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
