"""Benchmark of bolt-tda: 3D Alpha vs 2D Alpha vs Vietoris-Rips on the seed-000 benchmark densities, one
connection end to end, and a whole-bridge setting (>= 100 connections, >= 2 million points).

Run: cd /work/main && .venv/bin/python services/bolt-tda/bench/bench_bolt_tda.py [--workers 2] [--connections 100]
Times are wall seconds; peak memory is the peak RSS growth of a fresh child process per measurement (MiB).
The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from synthetic_connections import (  # noqa: E402
    BENCHMARK_POINTS_DENSE,
    BENCHMARK_POINTS_SPARSE,
    benchmark_connection,
    random_connection,
)

from bridgeinspect.bolt_tda.connections import analyse_connection  # noqa: E402
from bridgeinspect.bolt_tda.homology import alpha_h1, rips_h1  # noqa: E402
from bridgeinspect.bolt_tda.parallel import analyse_many  # noqa: E402
from bridgeinspect.bolt_tda.preprocessing import prepare_connection  # noqa: E402

CAP_M = 0.021


def _measure(kind: str, n_points: int, q: mp.Queue) -> None:
    c = benchmark_connection(n_points=n_points)
    p = prepare_connection(c.points)
    pts = {"alpha3d": p.points[p.front_mask], "alpha2d": p.uv[p.front_mask], "rips": p.uv[p.front_mask]}[kind]
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    dg = alpha_h1(pts, max_scale_m=CAP_M) if kind != "rips" else rips_h1(pts, max_scale_m=CAP_M / 2)
    dt = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    lt = dg.lifetimes_m
    q.put({"seconds": dt, "peak_mib": (peak - base) / 1024, "simplices": dg.n_simplices, "max_lifetime_mm": 1000 * float(lt.max())})


def measure(kind: str, n_points: int) -> dict:
    q = mp.get_context("fork").Queue()
    pr = mp.get_context("fork").Process(target=_measure, args=(kind, n_points, q))
    pr.start()
    out = q.get()
    pr.join()
    return out


def bridge(n_conn: int, workers: int) -> dict:
    # Connections of the random study's distribution, scaled up to the benchmark's full density.
    conns = []
    for i in range(n_conn):
        c = random_connection(i)
        conns.append((f"c{i:03d}", c))
    regions = []
    total = 0
    for k, c in conns:
        pts = c.points
        if len(pts) < 20_000:  # densify with the benchmark cloud so the bridge reaches >= 2 M points
            pts = benchmark_connection(n_points=BENCHMARK_POINTS_DENSE, seed=int(k[1:])).points
            c = None
        regions.append((k, pts))
        total += len(pts)
    t = time.perf_counter()
    res = list(analyse_many(regions, workers=workers))
    wall = time.perf_counter() - t
    return {"connections": n_conn, "points": total, "workers": workers, "wall_s": wall,
            "errors": sum(r.error is not None for r in res), "missing_found": sum(len(r.missing_bolts) for r in res)}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--connections", type=int, default=100)
    args = ap.parse_args(argv)
    out: dict = {"complexes": {}}
    for n in (BENCHMARK_POINTS_DENSE, BENCHMARK_POINTS_SPARSE):
        row = {k: measure(k, n) for k in ("alpha3d", "alpha2d", "rips")}
        base = row["alpha2d"]
        for k, v in row.items():
            v["time_ratio_to_alpha2d"] = v["seconds"] / base["seconds"]
            v["memory_ratio_to_alpha2d"] = max(v["peak_mib"], 0.1) / max(base["peak_mib"], 0.1)
            print(f"{n:6d} pts {k:8s} {v['seconds']:7.3f} s  peak +{v['peak_mib']:7.1f} MiB  simplices {v['simplices']:9d}  "
                  f"time x{v['time_ratio_to_alpha2d']:.1f}  mem x{v['memory_ratio_to_alpha2d']:.1f}  longest H1 {v['max_lifetime_mm']:.1f} mm")
        out["complexes"][str(n)] = row
    one = []
    c = benchmark_connection(n_points=BENCHMARK_POINTS_DENSE)
    for _ in range(3):
        t = time.perf_counter()
        r = analyse_connection(c.points)
        one.append(time.perf_counter() - t)
    out["one_connection_s"] = min(one)
    out["one_connection_found"] = len(r.missing_bolts)
    print(f"one connection (23,006 pts, alpha2d, end to end): {min(one):.3f} s")
    out["bridge"] = bridge(args.connections, args.workers)
    b = out["bridge"]
    print(f"whole bridge: {b['connections']} connections, {b['points']:,} points, {b['workers']} workers: {b['wall_s']:.1f} s")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
