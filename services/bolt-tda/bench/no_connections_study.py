"""Missing bolts on clouds without bolted connections: the concrete-beam twin, split automatically (issue #14).

Run: .venv/bin/python services/bolt-tda/bench/no_connections_study.py [--cache /tmp/bolt-tda-concrete.npz]

The cloud: quality-sim's concrete-beam twin (`build_bridge(preset("concrete-beam"), 7)`, no bolts at all), every
third pose of `girder_span_poses` (span 0), 6 mm spacing, 1 mm noise, 0.5 % outliers, min 2 views, camera
"generic" 320 x 240 (about 3.3 M points; sampled once in about two minutes, then cached). No connections are
given, so bolt-tda splits the cloud into plates (`build_regions`) and analyses each with the automatic-split
options (`connection_options` with no region). Every missing bolt reported is false. The last line is JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from bridgeinspect.bolt_tda.connections import analyse_connection
from bridgeinspect.bolt_tda.preprocessing import PointCloudError
from bridgeinspect.bolt_tda.requests import analysis_options, build_regions, connection_options
from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2


def concrete_cloud(cache: Path) -> np.ndarray:
    if cache.exists():
        return np.load(cache)["points"].astype(float)
    from bridgeinspect.quality_sim.datasets import girder_span_poses
    from bridgeinspect.quality_sim.pointclouds import sample_point_cloud
    from bridgeinspect.quality_sim.render.cameras import camera_from_preset
    from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset

    bridge = build_bridge(preset("concrete-beam"), 7)
    assert not bridge.bolts, "the concrete-beam twin has no bolts"
    cam = camera_from_preset("generic", width=320, height=240)
    pc = sample_point_cloud(bridge, cam, girder_span_poses(bridge)[::3], density=1 / 0.006**2, noise_m=0.001,
                            outlier_fraction=0.005, seed=7, max_range_m=8.0, min_views=2)
    cache.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(cache, points=pc.points)
    return pc.points.astype(float)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cache", type=Path, default=Path("/tmp/bolt-tda-concrete.npz"))
    ns = parser.parse_args(argv)
    t0 = time.perf_counter()
    points = concrete_cloud(ns.cache)
    req = bolt_tda_pb2.FindMissingBoltsRequest()
    base = analysis_options(req)
    regions, auto = build_regions(points, [], [])
    assert auto
    missing = anomalies = analysed = 0
    for region in regions:
        try:
            res = analyse_connection(region.points, connection_id=region.connection_id,
                                     options=connection_options(base, req, None))
        except PointCloudError:
            continue
        analysed += 1
        missing += len(res.missing_bolts)
        anomalies += len(res.anomalies)
        ev = res.evidence
        print(f"{region.connection_id}: {len(region.points):>8} points, {len(res.missing_bolts)} missing, "
              f"{len(res.anomalies)} anomalies; {ev.reason if ev else ''}", file=sys.stderr)
    out = {"points": int(len(points)), "regions": len(regions), "analysed": analysed, "missing_bolts": missing,
           "anomalies": anomalies, "seconds": round(time.perf_counter() - t0, 1)}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
