"""Orthographic view frames of a bridge: its axes and spans read from the surface, and the frame of each
inspection view (under-deck reflected plan, elevations, plan, custom) at a ground sampling distance.

A frame is a plane through `centre` with unit image axes `right` and `down` and a viewing direction
`forward`; pixel (col, row) has its top-left corner at origin + col*gsd*right + row*gsd*down. The
under-deck view is the reflected plan (seed 002 Fig. 8c, as inspectors draw it): looking up, with the plan's
image axes, so it overlays the plan view; its `forward` is then left-handed to right x down, which the
georeferencing vectors carry.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
# Surface.cast: rays (origins, directions) to (hit points, triangle ids, distances).
RayCast = Callable[[FloatArray, FloatArray], tuple[FloatArray, NDArray[np.int64], FloatArray]]

UP = np.array([0.0, 0.0, 1.0])
EXTENT_PERCENTILE = 0.05  # robust extent: per axis, vertices outside these percentiles are outliers
EXTENT_MARGIN = 0.05  # default views are the structure's extent plus 5 % (the contract)
SUPPORT_BAND = (0.15, 0.6)  # supports: surface between these shares of the structure's height
DECK_BAND = 0.1  # the deck: the top tenth of the structure's height
SUPPORT_GAP_M = 2.0  # support clusters along the axis are split by gaps longer than this
SUPPORT_BIN_M = 0.25


class FrameError(ValueError):
    """A view that cannot be framed; `field` names the spec field at fault."""

    def __init__(self, field: str, rule: str) -> None:
        super().__init__(f"{field}: {rule}")
        self.field = field
        self.rule = rule


@dataclass(frozen=True)
class BridgeAxes:
    """The bridge's horizontal axis `along`, `across` (= up x along, to the left), the robust extent of the
    structure in (along, across, up) coordinates about `origin`, and the spans' along-axis bounds."""

    origin: FloatArray
    along: FloatArray
    across: FloatArray
    lo: FloatArray  # (3,) metres in (along, across, up)
    hi: FloatArray
    span_bounds: tuple[tuple[float, float], ...]

    def to_local(self, p: FloatArray) -> FloatArray:
        d = np.atleast_2d(p) - self.origin
        return np.column_stack([d @ self.along, d @ self.across, d @ UP])

    def to_enu(self, q: FloatArray) -> FloatArray:
        q = np.atleast_2d(q)
        return self.origin + q[:, :1] * self.along + q[:, 1:2] * self.across + q[:, 2:3] * UP


def _horizontal_axis(points: FloatArray) -> FloatArray:
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    if len(xy) < 2 or not np.ptp(xy, axis=0).any():
        return np.array([1.0, 0.0, 0.0])
    w, v = np.linalg.eigh(xy.T @ xy)
    a = v[:, int(np.argmax(w))]
    return np.array([a[0], a[1], 0.0]) / np.linalg.norm(a)


def bridge_axes(vertices: FloatArray, *, axis_hint: FloatArray | None = None,
                heading_hint: FloatArray | None = None, cast: RayCast | None = None) -> BridgeAxes:
    """Axes, extent and spans of a structure from its surface vertices (V, 3), local ENU metres.

    The axis is the principal horizontal direction of `axis_hint` points (the camera centres, which fly along
    the bridge) when given, else of the vertices; its sign follows `heading_hint` (the georeference's heading)
    or points east-north. Vertex counts weigh detail, so a terrain of a few large triangles barely moves the
    robust extent. Supports are the surface found between 15 % and 60 % of the structure's height (piers,
    abutments); the spans run between the deck's ends and the interior supports' centres. With `cast` (a
    Surface.cast), the top and the width come from rays cast down on the footprint instead: vertex counts miss
    long, simple parts (a barrier is a box of eight vertices at its ends)."""
    v = np.asarray(vertices, float)
    a = _horizontal_axis(np.asarray(axis_hint, float) if axis_hint is not None and len(axis_hint) >= 2 else v)
    ref = heading_hint if heading_hint is not None else np.array([1.0, 1e-3, 0.0])
    if a @ ref < 0:
        a = -a
    c = np.cross(UP, a)
    origin = np.zeros(3)
    q = np.column_stack([v @ a, v @ c, v[:, 2]])
    lo = np.percentile(q, EXTENT_PERCENTILE, axis=0)
    hi = np.percentile(q, 100 - EXTENT_PERCENTILE, axis=0)
    height = max(hi[2] - lo[2], 1e-6)
    inside = np.all((q >= lo) & (q <= hi), axis=1)
    deck = inside & (q[:, 2] >= hi[2] - 2 * DECK_BAND * height)
    a0, a1 = (np.percentile(q[deck, 0], [EXTENT_PERCENTILE, 100 - EXTENT_PERCENTILE]) if deck.sum() > 10
              else (lo[0], hi[0]))
    band = inside & (q[:, 2] > lo[2] + SUPPORT_BAND[0] * height) & (q[:, 2] < lo[2] + SUPPORT_BAND[1] * height)
    cuts = [float(x) for x in _support_centres(q[band, 0]) if a0 + SUPPORT_GAP_M < x < a1 - SUPPORT_GAP_M]
    edges = [float(a0), *cuts, float(a1)]
    spans = tuple((edges[k], edges[k + 1]) for k in range(len(edges) - 1))
    if cast is not None:  # after the spans: their bands are shares of the vertices' own height
        lo, hi = _widen_to_top(cast, a, c, lo, hi)
    return BridgeAxes(origin, a, c, lo, hi, spans)


def _widen_to_top(cast: RayCast, a: FloatArray, c: FloatArray, lo: FloatArray, hi: FloatArray,
                  step_m: float = 0.25) -> tuple[FloatArray, FloatArray]:
    """The extent widened to the surface seen from above over the footprint (grown by 20 % across): its
    highest point, and the across extent of what lies in the top fifth of the structure's height."""
    lo, hi = lo.copy(), hi.copy()
    w = hi[1] - lo[1]
    al = np.arange(lo[0], hi[0] + step_m, step_m)
    ac = np.arange(lo[1] - 0.2 * w, hi[1] + 0.2 * w + step_m, step_m)
    ga, gc = np.meshgrid(al, ac)
    z0 = hi[2] + 10 * max(hi[2] - lo[2], 1.0)
    o = ga.reshape(-1, 1) * a + gc.reshape(-1, 1) * c + np.array([0.0, 0.0, z0])
    d = np.tile([0.0, 0.0, -1.0], (len(o), 1))
    t, _, _ = cast(np.ascontiguousarray(o), d)
    ok = np.isfinite(t)
    if not ok.any():
        return lo, hi
    z = z0 - t[ok]
    hi[2] = max(hi[2], float(z.max()))
    top = z >= hi[2] - 2 * DECK_BAND * (hi[2] - lo[2])
    if top.any():
        lo[1] = min(lo[1], float(gc.reshape(-1)[ok][top].min()))
        hi[1] = max(hi[1], float(gc.reshape(-1)[ok][top].max()))
    return lo, hi


def _support_centres(along: FloatArray) -> list[float]:
    """Centres of clusters of along-axis positions split by gaps (occupied bins of SUPPORT_BIN_M)."""
    if len(along) == 0:
        return []
    bins = np.unique(np.floor(along / SUPPORT_BIN_M).astype(np.int64))
    groups = np.split(bins, np.flatnonzero(np.diff(bins) * SUPPORT_BIN_M > SUPPORT_GAP_M) + 1)
    out = []
    for g in groups:
        sel = along[(along >= g[0] * SUPPORT_BIN_M) & (along < (g[-1] + 1) * SUPPORT_BIN_M)]
        if len(sel) >= 20:  # a few stray vertices are no pier
            out.append(float(np.median(sel)))
    return out


@dataclass(frozen=True)
class ViewFrame:
    """An orthographic view: plane centre, unit image axes and view direction (ENU), ground sampling
    distance (metres per pixel), size in pixels, and the rendered depth range along `forward` relative to the
    plane (metres; -inf/inf for all)."""

    centre: FloatArray
    right: FloatArray
    down: FloatArray
    forward: FloatArray
    gsd_m: float
    width_px: int
    height_px: int
    near_m: float = -np.inf
    far_m: float = np.inf

    @property
    def origin(self) -> FloatArray:
        """ENU position of the top-left corner of the top-left pixel."""
        return self.centre - 0.5 * self.gsd_m * (self.width_px * self.right + self.height_px * self.down)

    def pixel_centres(self, rows: slice | None = None) -> FloatArray:
        """(h, w, 3) ENU points on the view plane at pixel centres (rows `rows`, default all)."""
        r = np.arange(self.height_px)[rows or slice(None)] + 0.5
        col = np.arange(self.width_px) + 0.5
        g = self.gsd_m
        return (self.origin + g * col[None, :, None] * self.right + g * r[:, None, None] * self.down)

    def to_pixels(self, points: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Pixel coordinates (N, 2; (0, 0) the top-left corner) and depths along `forward` (N,) of ENU points."""
        d = np.atleast_2d(points) - self.origin
        uv = np.column_stack([d @ self.right, d @ self.down]) / self.gsd_m
        return uv, (np.atleast_2d(points) - self.centre) @ self.forward

    def to_metric(self, uv: FloatArray) -> FloatArray:
        """The view's own metric frame of pixel coordinates: x metres right of the top-left corner, y metres up
        from it (negative inside the view), as GIS world files expect."""
        uv = np.atleast_2d(uv)
        return np.column_stack([uv[:, 0] * self.gsd_m, -uv[:, 1] * self.gsd_m])


@dataclass(frozen=True)
class ViewRequest:
    """One view asked for, defaults still open (0 or None): what requests.py hands the library."""

    kind: str  # "under_deck", "elevation_left", "elevation_right", "plan_top", "custom"
    gsd_m: float
    max_size_px: int
    centre: FloatArray | None = None
    width_m: float = 0.0
    height_m: float = 0.0
    near_m: float = 0.0
    far_m: float = 0.0
    span: int = 0
    direction: FloatArray | None = None
    up: FloatArray | None = None


def _axes_of(req: ViewRequest, ax: BridgeAxes) -> tuple[FloatArray, FloatArray, FloatArray]:
    a, c = ax.along, ax.across
    if req.kind == "under_deck":
        return a, -c, UP.copy()
    if req.kind == "plan_top":
        return a, -c, -UP
    if req.kind == "elevation_left":  # seen from the left (+across) side, looking back across the bridge
        return -a, -UP, -c
    if req.kind == "elevation_right":
        return a, -UP, c.copy()
    f = np.asarray(req.direction, float)
    n = np.linalg.norm(f)
    if not n > 1e-9:
        raise FrameError("direction", "is required for a CUSTOM view and must be non-zero")
    f = f / n
    up = np.asarray(req.up, float) if req.up is not None and np.linalg.norm(req.up) > 1e-9 else (
        a if abs(f[2]) > 0.95 else UP)
    down = -(up - (up @ f) * f)
    if np.linalg.norm(down) < 1e-6:
        raise FrameError("up", "must not be parallel to direction")
    down /= np.linalg.norm(down)
    return np.cross(down, f), down, f


def view_frame(req: ViewRequest, ax: BridgeAxes) -> ViewFrame:
    """The frame of one view: its axes from the kind, centre and extent from the structure (or the span)
    unless given, the GSD coarsened only if the longest side would pass `max_size_px`. Raises FrameError."""
    right, down, forward = _axes_of(req, ax)
    lo, hi = ax.lo.copy(), ax.hi.copy()
    if req.span:
        if not 1 <= req.span <= len(ax.span_bounds):
            raise FrameError("span_number", f"is {req.span}; the surface shows {len(ax.span_bounds)} span(s)")
        lo[0], hi[0] = ax.span_bounds[req.span - 1]
    corners = ax.to_enu(np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]))
    centre = np.asarray(req.centre, float) if req.centre is not None else corners.mean(axis=0)
    rel = corners - centre
    grow = 1 + EXTENT_MARGIN
    width = req.width_m or grow * float(np.ptp(rel @ right))
    height = req.height_m or grow * float(np.ptp(rel @ down))
    if not (width > 0 and height > 0):
        raise FrameError("width_m" if not width > 0 else "height_m", "the view has zero extent")
    gsd = req.gsd_m
    if max(width, height) / gsd > req.max_size_px:
        gsd = max(width, height) / req.max_size_px
    w_px, h_px = max(1, int(round(width / gsd))), max(1, int(round(height / gsd)))
    near, far = -np.inf, np.inf
    if req.near_m or req.far_m:
        near, far = req.near_m, req.far_m
        if not far > near:
            raise FrameError("far_m", f"must exceed near_m ({req.near_m:g} m)")
    return ViewFrame(centre, right, down, forward, gsd, w_px, h_px, near, far)


def ray_start(frame: ViewFrame, ax: BridgeAxes, kind: str, camera_heights: FloatArray | None) -> float:
    """Where a view's rays start, as a depth relative to its plane: just outside the structure's extent, so
    terrain beyond it stays out of an elevation; an upward view (under-deck) starts at the up-looking cameras'
    median height when known (they flew between the ground and the deck), else at the structure's mid
    height, so the terrain under the bridge does not hide it."""
    corners = ax.to_enu(np.array([[x, y, z] for x in (ax.lo[0], ax.hi[0]) for y in (ax.lo[1], ax.hi[1])
                                  for z in (ax.lo[2], ax.hi[2])]))
    start = float(((corners - frame.centre) @ frame.forward).min()) - 0.5
    if kind == "under_deck":
        if camera_heights is not None and len(camera_heights):
            z0 = float(np.median(camera_heights))
        else:
            z0 = float(ax.lo[2] + 0.5 * (ax.hi[2] - ax.lo[2]))
        start = max(start, z0 - float(frame.centre[2]))
    return start
