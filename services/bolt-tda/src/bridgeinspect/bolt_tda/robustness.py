"""Robustness study (seed 000 §4.2): subsample to given fractions and/or add noise, rerun, report per level."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .connections import AnalysisOptions, analyse_connection
from .preprocessing import PointCloudError


@dataclass
class RobustnessLevel:
    """Detection at one (fraction, noise) level; positions ENU metres."""

    fraction: float
    noise_sigma_m: float
    n_points: int
    missing_positions_enu: np.ndarray  # (k, 3)
    n_anomalies: int
    persistent_entropy: float
    matches_reference: bool  # same count as the reference, each within match_m of one
    error: str | None = None


def robustness_study(
    points: np.ndarray,
    *,
    fractions: tuple[float, ...] = (1.0, 0.5, 0.26, 0.2),
    noise_levels_m: tuple[float, ...] = (0.0,),
    options: AnalysisOptions | None = None,
    reference_enu: np.ndarray | None = None,
    match_m: float = 0.01,
    connection_id: str = "",
    seed: int = 0,
) -> list[RobustnessLevel]:
    """Random subsampling x added Gaussian noise; ``reference_enu`` defaults to the full-cloud detections."""
    rng = np.random.default_rng(seed)
    pts = np.asarray(points, float)
    if reference_enu is None:
        ref = analyse_connection(pts, connection_id=connection_id, options=options)
        reference_enu = np.array([h.position_enu for h in ref.missing_bolts]).reshape(-1, 3)
    out = []
    for f in fractions:
        for s in noise_levels_m:
            n = max(1, int(round(f * len(pts))))
            sub = pts[rng.choice(len(pts), n, replace=False)] + rng.normal(scale=s, size=(n, 3))
            try:
                r = analyse_connection(sub, connection_id=connection_id, options=options)
            except PointCloudError as exc:
                out.append(RobustnessLevel(f, s, n, np.zeros((0, 3)), 0, 0.0, False, str(exc)))
                continue
            found = np.array([h.position_enu for h in r.missing_bolts]).reshape(-1, 3)
            ok = len(found) == len(reference_enu) and all(
                np.linalg.norm(found - q, axis=1).min() <= match_m for q in reference_enu
            )
            out.append(RobustnessLevel(f, s, n, found, len(r.anomalies), r.persistent_entropy, bool(ok)))
    return out
