"""Missing bolts on a point cloud sampled from the digital twin: recall and precision per connection.

Run: cd /work/main && .venv/bin/python services/bolt-tda/bench/twin_study.py [--cache /tmp/bolt-tda-twin/cloud.npz]

The cloud is the pipeline's: default twin ``build_bridge(preset("default"), 7)``, capture path
``girder_span_poses`` (span 0), ``sample_point_cloud(density=1/0.004**2, noise_m=0.001, outlier_fraction=0.005,
seed=7, max_range_m=8, min_views=2)`` of the connections' plates and bolts, camera "generic" at 320 x 240.
``--missing-probability 0.15`` studies a variant twin with more missing bolts (same capture; its own cache).
Sampling takes one to two minutes, so the cloud is cached (``--cache``; ``--rebuild`` samples it again).
Regions and per-connection options are the pipeline's (see tests/twin_clouds.py): quality-sim's
``connection_regions`` through bolt-tda's ``build_regions`` / ``connection_options``. Span-0 connections only.

Rule for "seen" (tests/twin_clouds.py): a missing bolt's hole counts in the recall when its rim is closed on the
head-side face: within 3 mm of that face and 1-12 mm outside the hole's edge, all twelve 30-degree sectors
round it hold >= 2 points; or the same on the nut-side face (head-side centre moved back by the grip) for a
plate seen only from behind. A detection is correct within 5 mm (3D) of a missing bolt's hole centre on the
face it was seen from (head side, or nut side); any other detection is a false positive. The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from bridgeinspect.quality_sim.twin.bridges import Bridge

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from twin_clouds import analyse, score, twin_connections  # noqa: E402

from bridgeinspect.bolt_tda.preprocessing import PointCloudError  # noqa: E402


def sample_cloud(cache: Path, rebuild: bool = False, missing_probability: float | None = None,
                 ) -> tuple[Bridge, np.ndarray]:
    """The bridge and the cached span-0 cloud (points, element and bolt ids), sampled on first use."""
    from dataclasses import replace

    from bridgeinspect.quality_sim.datasets import girder_span_poses
    from bridgeinspect.quality_sim.pointclouds import sample_point_cloud
    from bridgeinspect.quality_sim.render.cameras import camera_from_preset
    from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset

    params = preset("default")
    if missing_probability is not None:
        params = replace(params, missing_bolt_probability=missing_probability)
    bridge = build_bridge(params, 7)
    if cache.exists() and not rebuild:
        return bridge, np.load(cache)["points"].astype(float)
    cam = camera_from_preset("generic", width=320, height=240)
    pc = sample_point_cloud(bridge, cam, girder_span_poses(bridge), density=1 / 0.004**2, noise_m=0.001,
                            outlier_fraction=0.005, seed=7, max_range_m=8.0, min_views=2,
                            element_ids={c.element_id for c in bridge.connections})
    cache.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(cache, points=pc.points, element_id=pc.element_id, bolt_id=pc.bolt_id, outlier=pc.outlier)
    return bridge, pc.points.astype(float)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cache", type=Path, default=Path("/tmp/bolt-tda-twin/cloud.npz"))
    ap.add_argument("--rebuild", action="store_true")
    ap.add_argument("--missing-probability", type=float, default=None,
                    help="a variant twin with this probability of a missing bolt (more seen holes; own cache file)")
    args = ap.parse_args(argv)
    cache = args.cache
    if args.missing_probability is not None:
        cache = cache.with_name(f"{cache.stem}-p{args.missing_probability:g}{cache.suffix}")
    t0 = time.perf_counter()
    bridge, points = sample_cloud(cache, args.rebuild, args.missing_probability)
    t_cloud = time.perf_counter() - t0
    span0 = {c.id for c in bridge.connections if c.centre[0] < bridge.params.span_lengths[0]}
    conns = twin_connections(bridge, points, connection_ids=span0, min_points=0)
    tot = dict(connections=0, analysed=0, missing=0, seen=0, seen_found=0, correct=0, false_positives=0, anomalies=0,
               found_from_nut_side=0)
    errs: list[float] = []
    fps: list[list[float]] = []
    t1 = time.perf_counter()
    print(f"{'connection':14s} {'kind':13s} {'points':>7s} {'status':8s} {'present':>7s} {'missing':>7s} {'seen':>4s} "
          f"{'found':>5s} {'ok':>3s} {'fp':>3s} {'anom':>4s}")
    for c in conns:
        tot["connections"] += 1
        tot["missing"] += len(c.missing_centres)
        tot["seen"] += int(c.seen.sum())
        try:
            r = analyse(c)
        except PointCloudError as exc:
            print(f"{c.connection_id:14s} {c.kind:13s} {len(c.points):7d} {exc.kind[:8]:8s} {'':>7s} "
                  f"{len(c.missing_centres):7d} {int(c.seen.sum()):4d}")
            continue
        tot["analysed"] += 1
        tp, fp, sf, _, e = score(c, r)
        tot["correct"] += tp
        tot["false_positives"] += fp
        tot["seen_found"] += sf
        tot["anomalies"] += len(r.anomalies)
        errs += e
        found = np.array([h.position_enu for h in r.missing_bolts]).reshape(-1, 3)
        for f in found:
            d = np.inf
            if len(c.missing_centres):
                d = min(np.linalg.norm(c.missing_centres - f, axis=1).min(),
                        np.linalg.norm(c.nut_side_centres - f, axis=1).min())
                if np.linalg.norm(c.nut_side_centres - f, axis=1).min() <= 0.005:
                    tot["found_from_nut_side"] += 1
            if d > 0.005:
                fps.append([round(float(x), 3) for x in f])
        print(f"{c.connection_id:14s} {c.kind:13s} {len(c.points):7d} {'ok':8s} {len(r.present_bolts_enu):7d} "
              f"{len(c.missing_centres):7d} {int(c.seen.sum()):4d} {len(found):5d} {tp:3d} {fp:3d} {len(r.anomalies):4d}")
    n_found = tot["correct"] + tot["false_positives"]
    out = {
        "twin": "default" if args.missing_probability is None else f"default, missing_bolt_probability={args.missing_probability:g}",
        "cloud_points": int(len(points)),
        "span0_connections": tot["connections"],
        "analysed": tot["analysed"],
        "missing_bolts": tot["missing"],
        "seen_missing_bolts": tot["seen"],
        "recall_seen": round(tot["seen_found"] / tot["seen"], 3) if tot["seen"] else None,
        "precision": round(tot["correct"] / n_found, 3) if n_found else None,
        "correct": tot["correct"],
        "found_from_nut_side": tot["found_from_nut_side"],
        "false_positives": tot["false_positives"],
        "false_positive_positions_enu": fps,
        "anomalies": tot["anomalies"],
        "max_error_mm": round(1000 * max(errs), 2) if errs else None,
        "cloud_seconds": round(t_cloud, 1),
        "analysis_seconds": round(time.perf_counter() - t1, 1),
    }
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
