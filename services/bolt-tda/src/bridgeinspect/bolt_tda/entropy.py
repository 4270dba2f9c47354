"""Persistent entropy and the calibrated missing-bolt threshold (seed 000 §3.4.2, eq. 1-2).

Lifetimes l_i = death_i - birth_i of the H1 features (radius units, metres), S_L = sum l_i (eq. 1),
p_i = l_i / S_L and the persistent entropy PE = -sum p_i ln p_i (eq. 2). Feature i's entropy contribution is
e_i = -p_i ln p_i.

Calibrated threshold Th (the rule; no bare constant):
1. Noise floor ``l_noise``: the 99th percentile of the diagram's lifetimes. Sampling noise makes hundreds to
   thousands of short H1 features per connection, and real holes are far fewer than 1 % of them, so the
   percentile measures the noise of *this* cloud at *this* density.
2. Expected hole lifetime ``l_hole``: a bolt of diameter d sits in a hole of diameter >= d + 1 mm
   (ISO 273 fine clearance); the smallest admissible hole (radius r_min, from the expected hole diameter
   range) is born when its rim closes, at about half the point spacing s, and dies at its radius, so
   l_hole = r_min - s / 2.
3. Lifetime threshold ``l_th`` = (l_noise + l_hole) / 2: the midpoint, equal margins to both.
4. Entropy threshold Th = -p_th ln p_th with p_th = l_th / S_L: the entropy contribution of a feature of
   lifetime l_th in this diagram. e(p) increases on [0, 1/e], so on that branch e_i > Th  <=>  l_i > l_th; a
   feature with p_i > 1/e (one feature dominating the diagram) is significant a fortiori. A feature passes
   when its contribution exceeds Th on the increasing branch, i.e. when p_i > p_th.
If l_hole <= l_noise the cloud is too sparse or too noisy to resolve a hole of the expected size; the
threshold is still the midpoint and the result says ``resolvable = False``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def total_lifetime(lifetimes: np.ndarray) -> float:
    """S_L, eq. 1 (metres)."""
    return float(np.sum(lifetimes))


def entropy_contributions(lifetimes: np.ndarray) -> np.ndarray:
    """Each feature's -p_i ln p_i with p_i = l_i / S_L (nats); zero lifetimes contribute zero."""
    lt = np.asarray(lifetimes, float)
    s = lt.sum()
    if s <= 0:
        return np.zeros_like(lt)
    p = lt / s
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p > 0, -p * np.log(p), 0.0)


def persistent_entropy(lifetimes: np.ndarray) -> float:
    """PE, eq. 2 (nats)."""
    return float(entropy_contributions(lifetimes).sum())


@dataclass(frozen=True)
class Threshold:
    """The calibrated threshold of one diagram."""

    noise_floor_m: float
    expected_hole_lifetime_m: float
    lifetime_m: float  # l_th
    probability: float  # p_th = l_th / S_L
    entropy: float  # Th, nats
    total_lifetime_m: float
    persistent_entropy: float
    resolvable: bool


def calibrated_threshold(
    lifetimes: np.ndarray,
    *,
    min_hole_radius_m: float,
    spacing_m: float,
    noise_quantile: float = 0.99,
    lifetime_override_m: float | None = None,
    entropy_override: float | None = None,
) -> Threshold:
    """Threshold by the rule in the module docstring; overrides fix l_th (metres) or Th (nats) instead."""
    lt = np.asarray(lifetimes, float)
    s_l = total_lifetime(lt)
    noise = float(np.quantile(lt, noise_quantile)) if len(lt) else 0.0
    l_hole = max(min_hole_radius_m - spacing_m / 2, 0.0)
    l_th = 0.5 * (noise + l_hole)
    if lifetime_override_m is not None:
        l_th = float(lifetime_override_m)
    p_th = l_th / s_l if s_l > 0 else 1.0
    th = float(-p_th * np.log(p_th)) if 0 < p_th < 1 else 0.0
    if entropy_override is not None:
        # Invert e(p) = Th on the increasing branch [0, 1/e] by bisection.
        th = float(entropy_override)
        lo, hi = 0.0, 1 / np.e
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if -mid * np.log(mid) < th else (lo, mid)
        p_th = hi
        l_th = p_th * s_l
    return Threshold(noise, l_hole, l_th, p_th, th, s_l, persistent_entropy(lt), l_hole > noise)


def significant(lifetimes: np.ndarray, threshold: Threshold) -> np.ndarray:
    """Mask of features whose entropy contribution passes Th (p_i > p_th, see the module docstring)."""
    lt = np.asarray(lifetimes, float)
    if threshold.total_lifetime_m <= 0:
        return np.zeros(lt.shape, bool)
    return lt / threshold.total_lifetime_m > threshold.probability
