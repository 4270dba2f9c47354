"""Accuracy of missing-bolt detection on 100 random synthetic connections, by density and noise.

Run: cd /work/main && .venv/bin/python services/bolt-tda/bench/accuracy_study.py [--n 100] [--complex alpha2d]
A detection matches a true missing bolt within 15 mm (the position error is reported separately).
The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from synthetic_connections import random_connection  # noqa: E402

from bridgeinspect.bolt_tda.connections import AnalysisOptions  # noqa: E402
from bridgeinspect.bolt_tda.parallel import analyse_many  # noqa: E402

MATCH_M = 0.015


def score(truth: np.ndarray, found: np.ndarray) -> tuple[int, int, int, list[float]]:
    """Greedy nearest matching: (true positives, false positives, false negatives, errors in metres)."""
    truth = truth.reshape(-1, 3)
    found = found.reshape(-1, 3)
    used = np.zeros(len(truth), bool)
    tp, errs = 0, []
    for f in found:
        d = np.linalg.norm(truth - f, axis=1) if len(truth) else np.zeros(0)
        d[used] = np.inf
        if len(d) and d.min() <= MATCH_M:
            used[int(np.argmin(d))] = True
            tp += 1
            errs.append(float(d.min()))
    return tp, len(found) - tp, int((~used).sum()), errs


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--complex", default="alpha2d", choices=["alpha2d", "alpha3d"])
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    conns = {f"rand-{i:03d}": random_connection(i) for i in range(args.n)}
    t0 = time.perf_counter()
    results = {
        r.connection_id: r
        for r in analyse_many(((k, c.points) for k, c in conns.items()), options=AnalysisOptions(complex=args.complex), workers=args.workers)
    }
    wall = time.perf_counter() - t0
    dens_bins = [(0.2, 0.4), (0.4, 0.6), (0.6, 0.8), (0.8, 1.0001)]
    noise_bins = [(0.0, 0.00025), (0.00025, 0.0005), (0.0005, 0.00075), (0.00075, 0.0010001)]
    table = {}
    tot = np.zeros(3, int)
    all_errs: list[float] = []
    anomalies = 0
    failures = []
    for k, c in conns.items():
        r = results[k]
        if r.error:
            failures.append(r.error)
        found = np.array([h.position_enu for h in r.missing_bolts]).reshape(-1, 3)
        tp, fp, fn, errs = score(c.missing_centres, found)
        anomalies += len(r.anomalies)
        all_errs += errs
        tot += (tp, fp, fn)
        di = next(i for i, (a, b) in enumerate(dens_bins) if a <= c.extra["density"] < b)
        ni = next(i for i, (a, b) in enumerate(noise_bins) if a <= c.noise_sigma_m < b)
        cell = table.setdefault((di, ni), np.zeros(4, int))
        cell += (tp, fp, fn, 1)
    print(f"{args.n} random connections, complex={args.complex}, wall {wall:.1f} s on {args.workers} workers")
    print("cells: recall / precision (connections)")
    header = "density \\ noise sigma   " + "".join(f"{a * 1000:.2f}-{min(b, 0.001) * 1000:.2f} mm   " for a, b in noise_bins)
    print(header)
    for di, (a, b) in enumerate(dens_bins):
        row = f"{a * 100:3.0f}-{min(b, 1) * 100:3.0f} % of 23,006/35   "
        for ni in range(len(noise_bins)):
            tp, fp, fn, n = table.get((di, ni), np.zeros(4, int))
            if n == 0:
                row += f"{'-':>17s}"
                continue
            rec = tp / max(tp + fn, 1)
            pre = tp / max(tp + fp, 1)
            row += f"{rec:5.2f} / {pre:4.2f} ({n:2d})  "
        print(row)
    tp, fp, fn = (int(x) for x in tot)
    summary = {
        "connections": args.n,
        "complex": args.complex,
        "missing_true": tp + fn,
        "true_positives": tp,
        "false_positives": fp,
        "false_negatives": fn,
        "recall": tp / max(tp + fn, 1),
        "precision": tp / max(tp + fp, 1),
        "position_error_mm_median": 1000 * float(np.median(all_errs)) if all_errs else None,
        "position_error_mm_max": 1000 * float(np.max(all_errs)) if all_errs else None,
        "anomalies_reported": anomalies,
        "errors": failures,
        "wall_s": wall,
    }
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
