"""Plan repair for connectivity (issue #15): where two missions, or two neighbouring flight lines of a mission,
share too little surface for structure from motion to tie them (quality-sim's connectivity links), add tie
photos that turn gradually from one group's view to the other's, and measure again.

Seed 002 does this by hand in the plan's shape (a 45-degree top row on each side mission, gradual heading
changes at corners) and names no measure; the default plan still leaves the soffit mission tied to the sides by
nothing and the side missions to the top by 13 %. Here a weak link between groups A and B is bridged along
their seam: each station pairs a frame of B with the frame of A whose aimed-at surface point (position plus
optical axis times the planned distance) is nearest, and between the two poses tie photos are placed whose
optical axis is slerped from one to the other in steps of at most STEP_DEG (half the 45 degrees the measure
allows between matching frames, so that each tie photo matches both neighbours in the chain), aimed at the
interpolated surface point from the interpolated distance. Pairs aiming more than a footprint apart or turned
more than 90 degrees (the two sides of a deck, or its top and soffit, which connect only through the faces
between them) are not bridged, and reported as such.

Bridge frame, metres and degrees. `measure(plan)` returns the plan's links (quality-sim's EvaluatePlan over
gRPC, or its library in-process).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .flightpaths import Waypoint
from .geodesy import FloatArray
from .plan import Plan
from .repair import insert_nearest, safe, trim_to_time

STEP_DEG = 22.5  # largest turn of the optical axis between consecutive photos of a tie chain
MIN_SHARE = 0.2  # a link below this share is repaired (see `repair_ties`)
# Views turned further apart than this look at surfaces facing away from each other (the two sides of a deck, its
# top and its soffit): no chain between them sees one surface throughout; they are tied through the faces between.
MAX_TURN_DEG = 90.0
BACKOFFS = (1.0, 1.25, 1.5, 2.0)  # distance factors tried when a tie photo's pose is too close to the structure


@dataclass(frozen=True)
class Link:
    """One connectivity link as repair reads it: kind ("consecutive_missions", "other_missions" or
    "neighbouring_lines"), the two group labels (mission id, or "mission/row") and the shared fraction."""

    kind: str
    a: str
    b: str
    share: float


Measure = Callable[[Plan], Sequence[Link]]


@dataclass
class TieRepair:
    iterations: int
    links_before: list[Link]
    links_after: list[Link]
    added: int  # tie photos added
    added_time_s: float
    unbridged: list[Link]  # weak links with no seam to tie along


def group_of(plan: Plan, label: str) -> list[int]:
    """Indices of the photo waypoints of a group label: a mission id, or "mission_id/row"."""
    mission, _, row = label.partition("/")
    return [i for i, w in enumerate(plan.waypoints) if w.take_photo and w.mission_id == mission
            and (not row or w.row == int(row))]


def _target(w: Waypoint) -> FloatArray:
    return w.position + w.optical_axis() * w.distance_m


def _slerp(a: FloatArray, b: FloatArray, f: float) -> FloatArray:
    theta = math.acos(float(np.clip(a @ b, -1.0, 1.0)))
    if theta < 1e-6:
        return a
    return (math.sin((1 - f) * theta) * a + math.sin(f * theta) * b) / math.sin(theta)


def _pose(plan: Plan, target: FloatArray, axis: FloatArray, dist: float, fallback_view: FloatArray) -> Waypoint | None:
    """A safe photo waypoint aiming `axis` at `target` from `dist` (backed off along the axis if needed)."""
    p = plan.params
    h = float(np.linalg.norm(axis[:2]))
    view = axis[:2] / h if h > 1e-6 else np.asarray(fallback_view, float)
    pitch = float(np.clip(math.degrees(math.atan2(axis[2], h)), p.min_pitch_deg, p.max_pitch_deg))
    for k in BACKOFFS:
        pos = target - axis * dist * k
        if safe(plan, pos):
            d = float(np.linalg.norm(target - pos))
            return Waypoint(0, pos, view, pitch, d, p.camera.gsd_mm(d), added_by_optimizer=True, transition=True)
    return None


def chain(plan: Plan, wa: Waypoint, wb: Waypoint) -> list[Waypoint]:
    """Tie photos between two poses: the axis turned in steps of at most STEP_DEG (one midway photo when the
    two look alike), aimed at the interpolated target from the interpolated distance."""
    a, b = wa.optical_axis(), wb.optical_axis()
    turn = math.degrees(math.acos(float(np.clip(a @ b, -1.0, 1.0))))
    steps = max(2, math.ceil(turn / STEP_DEG - 1e-9))
    ta, tb = _target(wa), _target(wb)
    out = []
    for m in range(1, steps):
        f = m / steps
        w = _pose(plan, ta + (tb - ta) * f, _slerp(a, b, f), wa.distance_m + (wb.distance_m - wa.distance_m) * f,
                  wa.view)
        if w is not None:
            out.append(w)
    return out


def seam(plan: Plan, a: list[int], b: list[int], stride: int) -> list[tuple[int, int]]:
    """Station pairs (frame of A, frame of B) along the seam: every `stride`-th frame of one row of B, each with
    the frame of A aiming nearest; pairs aiming more than a footprint width apart are dropped (nothing to tie).
    The row is the one whose views are turned least from A's (fewest tie photos), then aim nearest A's."""
    if not a or not b:
        return []
    wps = plan.waypoints
    ta = np.array([_target(wps[i]) for i in a])
    tb = np.array([_target(wps[j]) for j in b])
    d = np.linalg.norm(tb[:, None, :] - ta[None, :, :], axis=2)
    near, gap = d.argmin(1), d.min(1)
    reach = np.array([max(plan.params.camera.footprint(wps[j].distance_m)[0],
                          plan.params.camera.footprint(wps[a[near[k]]].distance_m)[0]) for k, j in enumerate(b)])
    turn = np.degrees(np.arccos(np.clip([wps[j].optical_axis() @ wps[a[near[k]]].optical_axis()
                                         for k, j in enumerate(b)], -1.0, 1.0)))
    ok = (gap <= reach) & (turn <= MAX_TURN_DEG + 1e-6)
    if not ok.any():
        return []
    rows = np.array([wps[j].row for j in b])

    def cost(r: int) -> tuple[int, float]:  # fewest tie photos per station first, then the closest aim
        m = ok & (rows == r)
        return math.ceil(float(np.median(turn[m])) / STEP_DEG - 1e-9), float(np.median(gap[m]))

    best = min(set(rows[ok].tolist()), key=cost)
    ks = np.flatnonzero(ok & (rows == best))[::stride]
    return [(a[near[k]], b[k]) for k in ks]


def _weak(links: Sequence[Link], min_share: float) -> list[Link]:
    """Links below `min_share`, weakest first (the budget goes to the links sfm is likeliest to split at)."""
    return sorted((x for x in links if x.share < min_share), key=lambda x: x.share)


def repair_ties(plan: Plan, measure: Measure, *, min_share: float = MIN_SHARE, max_added: int = 0,
                max_added_time_s: float = 0.0, max_iterations: int = 3,
                links: Sequence[Link] | None = None) -> TieRepair:
    """Repair `plan` in place until no bridgeable link is below `min_share`, or a budget is spent (0: 25 % of
    the plan's photos, 50 % of its flight time, as coverage repair). `links`: the plan's links when already
    measured. The first iteration ties every other station along a seam, later ones every station."""
    t0 = plan.duration_s
    budget = max_added or max(1, math.ceil(0.25 * plan.photo_count))
    budget_t = max_added_time_s or 0.5 * t0
    links = list(links) if links is not None else list(measure(plan))
    before, added, it = links, 0, 0
    unbridged: list[Link] = []
    tried: dict[tuple[str, str], int] = {}
    shares: dict[tuple[str, str], float] = {}  # each link's share when it was last tied
    for it in range(1, max_iterations + 1):
        weak = _weak(links, min_share)
        new: list[Waypoint] = []
        unbridged = []
        for x in weak:
            key = (x.a, x.b)
            if key in shares and x.share <= shares[key] + 0.01:
                continue  # tied before without effect: more of the same will not help
            shares[key] = x.share
            tried[key] = tried.get(key, 0) + 1
            pairs = seam(plan, group_of(plan, x.a), group_of(plan, x.b), 2 if tried[key] == 1 else 1)
            if not pairs:
                unbridged.append(x)
            for i, j in pairs:
                new += chain(plan, plan.waypoints[i], plan.waypoints[j])
        new = new[: budget - added]
        if not new:
            it -= 1
            break
        insert_nearest(plan, new)
        plan.reslice()
        new = trim_to_time(plan, new, t0, budget_t)
        added += len(new)
        links = list(measure(plan))
        if added >= budget or plan.duration_s - t0 >= budget_t:
            break
    unbridged = [x for x in _weak(links, min_share) if x in unbridged or not seam(plan, group_of(plan, x.a),
                                                                                  group_of(plan, x.b), 1)]
    return TieRepair(it, before, links, added, plan.duration_s - t0, unbridged)
