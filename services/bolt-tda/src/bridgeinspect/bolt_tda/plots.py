"""Persistence diagram and barcode PNGs with the threshold drawn (matplotlib Agg; no global backend state)."""

from __future__ import annotations

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .connections import ConnectionResult


def _png(fig: Figure) -> bytes:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def persistence_diagram_png(result: ConnectionResult) -> bytes:
    """H1 diagram (birth vs death, mm radius): noise grey, missing bolts red, anomalies orange; line death =
    birth + l_th is the threshold (a feature above it passes Th)."""
    fig = Figure(figsize=(5, 5))
    ax = fig.add_subplot()
    b, d = result.births_m * 1000, result.deaths_m * 1000
    ax.scatter(b, d, s=4, c="0.6", label="H1 features")
    for holes, colour, name in ((result.missing_bolts, "red", "missing bolt"), (result.anomalies, "orange", "anomaly")):
        if holes:
            ax.scatter([h.birth_m * 1000 for h in holes], [h.death_m * 1000 for h in holes], s=40, c=colour, label=name)
    top = max(float(d.max()) if len(d) else 1.0, 1.0) * 1.05
    ax.plot([0, top], [0, top], "k-", lw=0.8)
    if result.threshold:
        lth = result.threshold.lifetime_m * 1000
        ax.plot([0, top], [lth, top + lth], "r--", lw=1, label=f"threshold l_th = {lth:.2f} mm (Th = {result.threshold.entropy:.4f})")
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_xlabel("birth (alpha radius, mm)")
    ax.set_ylabel("death (alpha radius, mm)")
    ax.set_title(f"{result.connection_id} {result.complex} H1, PE = {result.persistent_entropy:.2f}")
    ax.legend(loc="lower right", fontsize=7)
    return _png(fig)


def barcode_png(result: ConnectionResult, *, max_bars: int = 60) -> bytes:
    """Barcode of the longest ``max_bars`` H1 intervals (mm); bars longer than l_th in red; the threshold is
    drawn as a bar of length l_th at the top."""
    fig = Figure(figsize=(6, 5))
    ax = fig.add_subplot()
    lt = result.deaths_m - result.births_m
    order = np.argsort(-lt)[:max_bars][::-1]
    lth = result.threshold.lifetime_m if result.threshold else np.inf
    for y, k in enumerate(order):
        ax.plot([result.births_m[k] * 1000, result.deaths_m[k] * 1000], [y, y], lw=2, c="red" if lt[k] > lth else "0.5")
    if result.threshold:
        y = len(order) + 1
        ax.plot([0, lth * 1000], [y, y], "r--", lw=2)
        ax.text(lth * 1000, y, f"  l_th = {lth * 1000:.2f} mm, Th = {result.threshold.entropy:.4f} nats", va="center", fontsize=7)
    ax.set_xlabel("alpha radius (mm)")
    ax.set_ylabel("H1 interval (longest first from top)")
    ax.set_title(f"{result.connection_id} {result.complex} barcode")
    return _png(fig)
