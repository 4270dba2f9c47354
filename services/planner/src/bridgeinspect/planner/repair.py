"""Closed-loop plan repair (beyond seed 002, which leaves it manual): evaluate the plan, add viewpoints aimed at
the inspection elements that miss a criterion, re-slice the missions, and repeat until every inspection element
meets the criteria or a waypoint, flight-time or iteration budget is reached.

`evaluate(plan)` returns per-element results with the attributes of `ElementResult` (quality-sim's EvaluatePlan
over gRPC, or its evaluation library in-process); classes follow bridgeinspect.quality_sim.v1.QualityClass.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .flightpaths import Waypoint
from .geodesy import FloatArray, inside_any
from .plan import Plan

NOT_MET, ACCEPTABLE, SATISFACTORY, NOT_EVALUATED = 1, 2, 3, 4
ALL_SATISFIED, WAYPOINT_BUDGET, FLIGHT_TIME_BUDGET, ITERATION_LIMIT, NO_IMPROVEMENT = 1, 2, 3, 4, 5
STOP_NAMES = {1: "all_satisfied", 2: "waypoint_budget", 3: "flight_time_budget", 4: "iteration_limit",
              5: "no_improvement"}


class ElementResult(Protocol):
    element_id: str
    centroid: FloatArray  # ENU metres
    normal: FloatArray  # ENU unit
    in_roi: bool
    observations: int
    visibility_class: int
    resolution_class: int
    orientation_class: int


Evaluate = Callable[[Plan], Sequence[ElementResult]]


def table4(elements: Sequence[ElementResult]) -> dict:
    """Counts and percentages per class and metric, shaped like seed 002 Table 4."""
    out: dict = {"element_count": len(elements), "region_of_interest_element_count": sum(e.in_roi for e in elements)}
    for metric in ("visibility", "resolution", "orientation"):
        counted = [getattr(e, f"{metric}_class") for e in elements
                   if metric == "visibility" or getattr(e, f"{metric}_class") != NOT_EVALUATED]
        n = max(len(counted), 1)
        out[metric] = {name: {"count": counted.count(c), "percent": round(100.0 * counted.count(c) / n, 2)}
                       for name, c in (("not_met", NOT_MET), ("acceptable", ACCEPTABLE), ("satisfactory", SATISFACTORY))}
        out[metric]["element_count"] = len(counted)
    return out


def meets(e: ElementResult, *, require_all: bool) -> bool:
    """Whether an inspection element meets the repair criteria (elements outside the ROI always do)."""
    if not e.in_roi:
        return True
    floor = SATISFACTORY if require_all else ACCEPTABLE
    return e.visibility_class == SATISFACTORY and e.resolution_class >= floor and e.orientation_class >= floor


@dataclass
class RepairResult:
    iterations: int
    stop_reason: int
    summary_before: dict
    summary_after: dict
    added: int
    changed_indices: list[int]
    added_time_s: float
    unsatisfied: list[str]
    final_elements: Sequence[ElementResult] = field(default_factory=list)


def safe(plan: Plan, pos: FloatArray) -> bool:
    """Height limits, clear of inflated piers and exclusions, and min_offset_m from the deck block."""
    p = plan.params
    if not p.min_height_agl_m <= pos[2] <= p.max_height_agl_m:
        return False
    reg = plan.region
    if inside_any(pos[None, :2], reg.exclusions, p.obstacle_margin_m)[0]:
        return False
    if pos[2] < p.deck_bottom_m + p.obstacle_margin_m and inside_any(pos[None, :2], reg.piers, p.obstacle_margin_m)[0]:
        return False
    from shapely.geometry import Point

    dh = reg.polygon.distance(Point(pos[0], pos[1]))
    dz = max(p.deck_bottom_m - pos[2], pos[2] - p.deck_top_m, 0.0)
    return math.hypot(dh, dz) >= p.min_offset_m - 1e-9


def _aim(plan: Plan, pos: FloatArray, target: FloatArray) -> tuple[FloatArray, float]:
    d = target - pos
    h = np.linalg.norm(d[:2])
    view = d[:2] / h if h > 1e-6 else np.array([1.0, 0.0])
    pitch = math.degrees(math.atan2(d[2], h))
    return view, float(np.clip(pitch, plan.params.min_pitch_deg, min(plan.params.max_pitch_deg, 90.0)))


def _approaches(normal_b: FloatArray) -> list[tuple[str, FloatArray]]:
    """Ways to look at an element, best first: along its normal (when it has one), from below the deck and from
    the side along each horizontal axis, and from above."""
    n = np.asarray(normal_b, float)
    out: list[tuple[str, FloatArray]] = []
    if np.linalg.norm(n) > 0.5:  # closed solids have no mean normal
        n = n / np.linalg.norm(n)
        out.append(("normal", n))
        if np.linalg.norm(n[:2]) > 0.15:
            out.append(("below", np.r_[n[:2] / np.linalg.norm(n[:2]), 0.0]))
    axes = [np.array(a, float) for a in ((-1, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0))]
    out += [("below", a) for a in axes] + [("normal", a) for a in axes] + [("above", axes[2]), ("above", axes[3])]
    return out


def viewpoints_for(plan: Plan, centroid_b: FloatArray, normal_b: FloatArray, count: int, attempt: int) -> list[Waypoint]:
    """Up to `count` safe viewpoints aimed at an element (bridge frame), by the attempt-th approach."""
    p = plan.params
    ways = _approaches(normal_b)
    kind, n = ways[attempt % len(ways)]
    scale = 1.0 + 0.5 * (attempt // len(ways))
    if kind == "normal":
        d = (p.top_offset_m if n[2] > 0.7 else p.bottom_offset_m if n[2] < -0.7 else p.side_offset_m) * scale
        base = centroid_b + n * d
    elif kind == "below":
        z = max(p.deck_bottom_m - p.bottom_offset_m * scale, p.min_height_agl_m)
        elev = math.radians(max(min(p.max_pitch_deg, 75.0), 10.0))
        base = np.r_[centroid_b[:2] + n[:2] * max(centroid_b[2] - z, 0.5) / math.tan(elev), z]
    else:
        base = np.r_[centroid_b[:2] + n[:2] * p.side_offset_m * scale, p.deck_top_m + p.top_offset_m * scale]
    axis = centroid_b - base
    axis /= max(float(np.linalg.norm(axis)), 1e-12)
    t1 = np.cross(axis, [0.0, 0.0, 1.0])
    t1 = t1 / np.linalg.norm(t1) if np.linalg.norm(t1) > 1e-6 else np.array([1.0, 0.0, 0.0])
    t2 = np.cross(t1, axis)
    step = 0.5 * p.camera.footprint(float(np.linalg.norm(centroid_b - base)))[1] * (1 - p.front_overlap)
    offsets = [(0, 0)] + [(a, b) for k in range(1, 6) for a, b in ((k, 0), (-k, 0), (0, k), (0, -k))]
    out: list[Waypoint] = []
    for a, b in offsets:
        if len(out) >= count:
            break
        pos = base + step * (a * t1 + b * t2)
        if not safe(plan, pos):
            continue
        view, pitch = _aim(plan, pos, centroid_b)
        dist = float(np.linalg.norm(centroid_b - pos))
        out.append(Waypoint(0, pos, view, pitch, dist, p.camera.gsd_mm(dist), added_by_optimizer=True))
    return out


def insert_nearest(plan: Plan, new: list[Waypoint]) -> None:
    """Insert each new waypoint after the nearest existing waypoint, taking that waypoint's surface and row."""
    for w in new:
        pos = np.array([x.position for x in plan.waypoints])
        k = int(np.argmin(np.linalg.norm(pos - w.position, axis=1)))
        w.surface, w.row = plan.waypoints[k].surface, plan.waypoints[k].row
        plan.waypoints.insert(k + 1, w)


def trim_to_time(plan: Plan, new: list[Waypoint], t0: float, budget_s: float) -> list[Waypoint]:
    """Keep the longest head of `new` (already inserted and re-sliced) for which the plan's flight time stays
    within `budget_s` of `t0`; returns it. Bisection: one re-slice per probe, not one per dropped waypoint
    (slicing is the costly step). Waypoints are told apart by identity: they hold arrays, so == is ambiguous."""
    if plan.duration_s - t0 <= budget_s or not new:
        return new
    full, added = list(plan.waypoints), {id(w) for w in new}

    def keep(k: int) -> bool:
        head = {id(w) for w in new[:k]}
        plan.waypoints = [w for w in full if id(w) not in added or id(w) in head]
        plan.reslice()
        return plan.duration_s - t0 <= budget_s

    lo, hi = 0, len(new)  # new[:lo] fits (none added fits), new[:hi] does not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if keep(mid) else (lo, mid)
    keep(lo)
    return new[:lo]


def repair(plan: Plan, evaluate: Evaluate, *, max_iterations: int = 8, max_added_waypoints: int = 0,
           max_added_time_s: float = 0.0, require_all: bool = False,
           on_iteration: Callable[[int, Sequence[ElementResult]], None] | None = None) -> RepairResult:
    """Repair `plan` in place; returns the Table 4 summaries before and after and what was added."""
    t0, n0 = plan.duration_s, len(plan.waypoints)
    budget_wp = max_added_waypoints or max(1, math.ceil(0.25 * n0))
    budget_t = max_added_time_s or 0.5 * t0
    inv = plan.frame.bridge_to_enu().T
    p = plan.params
    elements = evaluate(plan)
    before = table4(elements)
    attempts: dict[str, int] = {}
    stop, it = ITERATION_LIMIT, 0
    added_total = 0
    for it in range(1, max_iterations + 1):
        if on_iteration:
            on_iteration(it, elements)
        failing = [e for e in elements if not meets(e, require_all=require_all)]
        if not failing:
            stop, it = ALL_SATISFIED, it - 1
            break
        new: list[Waypoint] = []
        for e in sorted(failing, key=lambda e: e.observations):
            short = max(1, 8 - e.observations) if e.visibility_class != SATISFACTORY else 1
            c, nrm = inv @ np.asarray(e.centroid, float), inv @ np.asarray(e.normal, float)
            got: list[Waypoint] = []
            for _ in range(2 * len(_approaches(nrm))):  # the next approach that yields a safe viewpoint
                k = attempts.get(e.element_id, 0)
                attempts[e.element_id] = k + 1
                got = viewpoints_for(plan, c, nrm, short, k)
                if got:
                    break
            for w in got:
                w.target_element_id = e.element_id
                new.append(w)
        room = budget_wp - added_total
        if len(new) > room:
            new, stop = new[:room], WAYPOINT_BUDGET
        if not new:
            stop = stop if stop == WAYPOINT_BUDGET else NO_IMPROVEMENT
            break
        insert_nearest(plan, new)
        plan.reslice()
        kept = trim_to_time(plan, new, t0, budget_t)
        if len(kept) < len(new):
            new, stop = kept, FLIGHT_TIME_BUDGET
        added_total += len(new)
        previous = {e.element_id: e.observations for e in failing}
        elements = evaluate(plan)
        if stop in (WAYPOINT_BUDGET, FLIGHT_TIME_BUDGET):
            break
        still = [e for e in elements if not meets(e, require_all=require_all)]
        if not still:
            stop = ALL_SATISFIED
            break
        if all(e.observations <= previous.get(e.element_id, 0) for e in still) and it >= 3:
            stop = NO_IMPROVEMENT
            break
    else:
        stop = ITERATION_LIMIT
    del p
    changed = [i for i, w in enumerate(plan.waypoints) if w.added_by_optimizer]
    return RepairResult(it, stop, before, table4(elements), len(changed), changed, plan.duration_s - t0,
                        [e.element_id for e in elements if not meets(e, require_all=require_all)], elements)
