"""make bench-mapper: LocateObjects' and MapDetections' libraries on a synthetic long wall (bolt plates every
3 m, defects every 2 m, two camera lines) from 100 to 1,000 images at constant density: seconds per 100
images and per 1,000 detections, and how the time grows (10x the images: ~10x the time when neighbours come
from the k-d tree). The peer is the same library with every view a neighbour of every other (all pairs),
measured on the same machine in the same run at the smaller sizes. RenderOrthoview's library: seconds per
square metre of view at 2 mm GSD on a photographed wall (8 images), against its peer in the same run: the
same view with plain patches (no gains, no multi-band blending). SegmentComponents' library: seconds per million
points on the benchmark-35 twin's cloud (5 cm spacing, 3 cm voxels), per stage, of the region-growing baseline
and of the SC-Transformer (the bundled model, with its voxel refiner when it carries one), the baseline as its peer
in the same run (no outside library recognises bridge components).

    python services/mapper/bench/bench_mapper.py [--sizes 100,200,500,1000] [--peer-sizes 100,200]

The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from simulated_detector import DetectorErrors, simulate  # noqa: E402

from bridgeinspect.mapper.locate import LocateOptions, locate_objects  # noqa: E402
from bridgeinspect.mapper.mapping import MappingOptions, map_set  # noqa: E402
from bridgeinspect.mapper.orthoframes import ViewRequest, bridge_axes, view_frame  # noqa: E402
from bridgeinspect.mapper.orthoview import depth_model, texture  # noqa: E402
from bridgeinspect.mapper.surface import Surface  # noqa: E402
from bridgeinspect.mapper.synthetic import BOLT, boxes_of, long_wall, photographed_wall, squares_boxes  # noqa: E402

SPALL = 2
ALL_PAIRS_M = 1e6


def _scene(n: int) -> tuple:
    views, v, f, bolts, squares = long_wall(n, seed=1)
    rng = np.random.default_rng(2)
    bolt_det = boxes_of(views, bolts, 0.036, rng=rng, centre_sigma_px=0.3)
    gt = squares_boxes(views, squares, SPALL)
    det, _, _ = simulate(gt, views.sizes, DetectorErrors(drop=0.2, false_rate=0.1), seed=3)
    return views, Surface(v, f), bolt_det, det


def _time(fn: Callable[[], object]) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def run(sizes: list[int], peer_sizes: list[int]) -> dict:
    lopts = LocateOptions(classes=(BOLT,), association_distance_m={BOLT: 0.02})
    mopts = MappingOptions(classes=(SPALL,))
    rows = []
    for n in sizes:
        views, surface, bolt_det, det = _scene(n)
        tl, res = _time(lambda: locate_objects(views, bolt_det, lopts, surface=surface))  # noqa: B023
        tm, mres = _time(lambda: map_set(views, det, surface, mopts, ground_truth=False))  # noqa: B023
        row = {"images": n, "bolt_detections": len(bolt_det), "defect_detections": len(det),
               "locate_s": round(tl, 2), "locate_objects": len(res.objects),
               "locate_s_per_100_images": round(100 * tl / n, 3),
               "locate_s_per_1000_detections": round(1000 * tl / max(len(bolt_det), 1), 3),
               "map_s": round(tm, 2), "map_final_boxes": len(mres.final),
               "map_s_per_100_images": round(100 * tm / n, 3),
               "map_s_per_1000_detections": round(1000 * tm / max(len(det), 1), 3)}
        if n in peer_sizes:
            lp = replace(lopts, neighbour_distance_m=ALL_PAIRS_M, neighbour_angle_deg=180.0)
            mp = replace(mopts, max_camera_distance_m=ALL_PAIRS_M, max_camera_angle_deg=180.0)
            pl, _ = _time(lambda: locate_objects(views, bolt_det, lp, surface=surface))  # noqa: B023
            pm, _ = _time(lambda: map_set(views, det, surface, mp, ground_truth=False))  # noqa: B023
            row.update(peer_all_pairs_locate_s=round(pl, 2), peer_all_pairs_map_s=round(pm, 2),
                       locate_ratio_ours_over_peer=round(tl / max(pl, 1e-9), 3),
                       map_ratio_ours_over_peer=round(tm / max(pm, 1e-9), 3))
        print(json.dumps(row), file=sys.stderr)
        rows.append(row)
    out: dict = {"machine_load_1min": os.getloadavg()[0], "cpus": os.cpu_count(), "rows": rows}
    if len(rows) >= 2:
        a, b = rows[0], rows[-1]
        k = b["images"] / a["images"]
        out["growth"] = {"images_factor": k, "locate_time_factor": round(b["locate_s"] / max(a["locate_s"], 1e-9), 2),
                         "map_time_factor": round(b["map_s"] / max(a["map_s"], 1e-9), 2)}
    return out


def orthoview(gsd_m: float = 0.002) -> dict:
    """Seconds per square metre of a 2 m x 1 m elevation of the photographed wall at `gsd_m`."""
    views, surface, photos, _ = photographed_wall()
    ax = bridge_axes(surface.vertices, axis_hint=views.centres)
    fr = view_frame(ViewRequest("custom", gsd_m, 16384, centre=np.array([0.0, 0.0, 1.25]), width_m=2.0, height_m=1.0,
                                direction=np.array([0.0, 1.0, 0.0])), ax)
    area = fr.width_px * fr.height_px * gsd_m ** 2
    out = {"gsd_mm": gsd_m * 1000, "view_m2": round(area, 3), "pixels": fr.width_px * fr.height_px}
    for name, blend in (("ours", True), ("peer_plain_patches", False)):
        t, _ = _time(lambda: texture(depth_model(surface, fr, start_m=-2.0), surface, views,  # noqa: B023
                                     lambda v: photos[v], blend=blend))  # noqa: B023
        out[f"{name}_s_per_m2"] = round(t / area, 3)
    out["ratio_ours_over_peer"] = round(out["ours_s_per_m2"] / max(out["peer_plain_patches_s_per_m2"], 1e-9), 3)
    return out


def segmentation(spacing_m: float = 0.05, voxel_m: float = 0.03, model: object = None) -> dict:
    """Seconds per million points of the recogniser (region growing, or the SC-Transformer `model` on its
    recipe's supervoxels) on the benchmark-35 twin's cloud."""
    from twin_cloud import twin_cloud

    from bridgeinspect.mapper.recognition import RecognitionParams, recognise
    from bridgeinspect.mapper.supervoxels import SupervoxelParams
    from bridgeinspect.quality_sim.twin.bridges import preset

    pts, nrm, col, _, _ = twin_cloud(preset("benchmark-35"), 0, spacing_m=spacing_m)
    sp = SupervoxelParams(voxel_size_m=voxel_m) if model is None else model.graph.supervoxels  # type: ignore[attr-defined]
    t, rec = _time(lambda: recognise(pts, nrm, col, params=RecognitionParams(supervoxels=sp, model=model)))  # type: ignore[arg-type]
    mpts = len(pts) / 1e6
    return {"points": len(pts), "voxel_m": sp.voxel_size_m, "s_per_million_points": round(t / mpts, 2),
            "stage_s_per_million_points": {k: round(v / mpts, 2) for k, v in rec.seconds.items() if k != "total"},
            "load_average": [round(x, 2) for x in os.getloadavg()]}


def segmentation_sc(rg: dict) -> dict:
    """The SC-Transformer's seconds per million points on the same cloud, and its ratio to the baseline's."""
    from bridgeinspect.mapper.scmodel import BUILTIN, SCModel

    model = SCModel.load(BUILTIN.read_bytes())
    out = {"model": model.recipe.get("name"), **segmentation(model=model)}
    out["ratio_sc_over_rg"] = round(out["s_per_million_points"] / max(rg["s_per_million_points"], 1e-9), 3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="100,200,500,1000")
    ap.add_argument("--peer-sizes", default="100,200")
    a = ap.parse_args()
    sizes = [int(x) for x in a.sizes.split(",") if x]
    peers = [int(x) for x in a.peer_sizes.split(",") if x]
    out = run(sizes, peers)
    out["orthoview"] = orthoview()
    out["segmentation"] = segmentation()
    out["segmentation_sc"] = segmentation_sc(out["segmentation"])
    print(json.dumps(out))


if __name__ == "__main__":
    main()
