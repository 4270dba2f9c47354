"""PNG renders of a plan: plan view over the region and piers, and 3D with the block model (matplotlib Agg)."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .flightpaths import SURFACE_NAMES  # noqa: E402
from .plan import Plan  # noqa: E402

COLOURS = {1: "tab:blue", 2: "tab:red", 3: "tab:green", 4: "tab:orange"}


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def plan_view_png(plan: Plan) -> bytes:
    """Plan view in ENU metres: region, piers, waypoints per surface, operator stands and homes."""
    fig, ax = plt.subplots(figsize=(9, 6))
    rot = plan.frame.bridge_to_enu()[:2, :2]
    ring = np.asarray(plan.region.polygon.exterior.coords) @ rot.T
    ax.fill(ring[:, 0], ring[:, 1], color="0.85", label="region")
    for p in plan.region.piers:
        r = np.asarray(p.exterior.coords) @ rot.T
        ax.fill(r[:, 0], r[:, 1], color="0.4")
    pos = plan.positions_enu()
    for s, c in COLOURS.items():
        idx = [i for i, w in enumerate(plan.waypoints) if w.surface == s]
        if idx:
            ax.plot(pos[idx, 0], pos[idx, 1], ".", ms=3, color=c, label=f"{SURFACE_NAMES[s]} ({len(idx)})")
    added = [i for i, w in enumerate(plan.waypoints) if w.added_by_optimizer]
    if added:
        ax.plot(pos[added, 0], pos[added, 1], "k*", ms=7, label=f"added by repair ({len(added)})")
    for m in plan.missions:
        op, h = plan.to_enu(m.operator)[0], plan.to_enu(m.home)[0]
        ax.plot(op[0], op[1], "k^")
        ax.plot(h[0], h[1], "ks", ms=4)
        ax.annotate(m.mission_id, op[:2], fontsize=7)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{len(plan.waypoints)} waypoints, {len(plan.missions)} missions, {plan.distance_m:.0f} m, "
                 f"{plan.duration_s / 60:.1f} min")
    return _png(fig)


def plan_3d_png(plan: Plan) -> bytes:
    """3D view in ENU metres: the block model (deck and piers) and the waypoints per surface."""
    fig = plt.figure(figsize=(9, 6))
    ax = fig.add_subplot(projection="3d")
    rot = plan.frame.bridge_to_enu()
    ring = np.asarray(plan.region.polygon.exterior.coords)
    p = plan.params
    for z in (p.deck_bottom_m, p.deck_top_m):
        r = np.c_[ring, np.full(len(ring), z)] @ rot.T
        ax.plot(r[:, 0], r[:, 1], r[:, 2], color="0.3")
    for pier in plan.region.piers:
        pr = np.asarray(pier.exterior.coords)
        for z in (0.0, p.deck_bottom_m):
            r = np.c_[pr, np.full(len(pr), z)] @ rot.T
            ax.plot(r[:, 0], r[:, 1], r[:, 2], color="0.5")
    pos = plan.positions_enu()
    for s, c in COLOURS.items():
        idx = [i for i, w in enumerate(plan.waypoints) if w.surface == s]
        if idx:
            ax.scatter(pos[idx, 0], pos[idx, 1], pos[idx, 2], s=2, color=c, label=SURFACE_NAMES[s])
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_zlabel("up (m)")
    ax.legend(fontsize=7)
    return _png(fig)
