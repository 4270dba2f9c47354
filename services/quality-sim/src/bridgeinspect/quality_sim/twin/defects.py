"""The five defect classes of seed 002 with true geometry, placed at random for a seed on planar surfaces.

A defect lives on a `Surface` (a planar face of one element) in its (u, v) coordinates, metres.
Cracks are polylines with a width; spalls are depressions (a displaced height field, built into the
mesh); exposed rebar are bars inside a deep spall; efflorescence and corrosion stains are regions
rendered as textures. Blob outlines are r < R(theta) with R = r0 (1 + sum a_k cos(k theta + phi_k)).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import gaussian_filter

from .meshing import FloatArray, Material

DEFECT_CLASSES: tuple[str, ...] = ("crack", "spall", "exposed_rebar", "efflorescence", "corrosion")


@dataclass
class Surface:
    """A planar rectangular face origin + [0,width]u + [0,height]v of one element; normal = u x v (outward)."""

    element_id: int
    origin: FloatArray
    u: FloatArray
    v: FloatArray
    width: float
    height: float
    material: Material
    role: str  # e.g. "soffit", "side", "web", "flange_bottom", "plate"
    keepout: list[tuple[float, float, float, float]] = field(default_factory=list)
    openings: list[tuple[float, float, float, float]] = field(default_factory=list)
    meshed: bool = True  # False: the bridge builder meshes it after spalls are cut

    @property
    def normal(self) -> FloatArray:
        return np.cross(self.u, self.v)

    def to_3d(self, uv: ArrayLike) -> FloatArray:
        """(N,2) surface coordinates -> (N,3) points."""
        uv = np.atleast_2d(uv)
        return self.origin + uv[:, :1] * self.u + uv[:, 1:2] * self.v


@dataclass
class Defect:
    """One defect; geometry in its surface's (u, v) metres."""

    id: int
    cls: str
    element_id: int
    surface: int
    outline_uv: FloatArray  # polygon (closed implicitly) or crack polyline
    width: float = 0.0  # crack width or rebar diameter, metres
    depth: float = 0.0  # spall depth, metres
    centre_uv: FloatArray = field(default_factory=lambda: np.zeros(2))
    radius: float = 0.0
    harmonics: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))  # (k, amplitude, phase)
    depth_map: NDArray[np.float64] | None = None  # spall height field over bbox, metres
    bbox_uv: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    host_defect: int = -1  # exposed rebar: its spall
    bars: list[tuple[FloatArray, FloatArray]] = field(default_factory=list)  # rebar segments in uv

    @property
    def length(self) -> float:
        """Polyline length (cracks) or the perimeter of the outline, metres."""
        p = self.outline_uv
        if self.cls == "crack":
            return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        return float(np.linalg.norm(np.diff(np.vstack([p, p[:1]]), axis=0), axis=1).sum())

    @property
    def area(self) -> float:
        """Square metres: width x length for cracks, the polygon area otherwise."""
        if self.cls == "crack":
            return self.length * self.width
        x, y = self.outline_uv[:, 0], self.outline_uv[:, 1]
        return float(0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))

    def blob_radius(self, theta: FloatArray) -> FloatArray:
        """R(theta) of a blob outline, metres."""
        r = np.ones_like(theta)
        for k, a, ph in self.harmonics:
            r = r + a * np.cos(k * theta + ph)
        return self.radius * r

    def inside(self, uv: FloatArray, scale: float = 1.0) -> NDArray[np.bool_]:
        """Points (N,2) inside the blob outline scaled by `scale`."""
        d = uv - self.centre_uv
        return np.hypot(d[:, 0], d[:, 1]) < scale * self.blob_radius(np.arctan2(d[:, 1], d[:, 0]))


def _harmonics(rng: np.random.Generator, amount: float) -> FloatArray:
    ks = np.arange(2, 7, dtype=float)
    return np.stack([ks, rng.uniform(0, amount, ks.size) / ks, rng.uniform(0, 2 * np.pi, ks.size)], 1)


def _blob(rng: np.random.Generator, centre: FloatArray, radius: float, amount: float) -> tuple[FloatArray, FloatArray]:
    h = _harmonics(rng, amount)
    th = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    r = np.ones_like(th)
    for k, a, ph in h:
        r = r + a * np.cos(k * th + ph)
    outline = centre + radius * r[:, None] * np.stack([np.cos(th), np.sin(th)], 1)
    return h, outline


def _fits(s: Surface, box: tuple[float, float, float, float], taken: list[tuple[float, float, float, float]]) -> bool:
    u0, v0, u1, v1 = box
    if u0 < 0.02 or v0 < 0.02 or u1 > s.width - 0.02 or v1 > s.height - 0.02:
        return False
    return all(u1 < a or u0 > c or v1 < b or v0 > d for a, b, c, d in [*s.keepout, *taken])


def _pick_surface(rng: np.random.Generator, surfaces: list[Surface], allowed: list[int]) -> int:
    areas = np.array([surfaces[i].width * surfaces[i].height for i in allowed])
    return int(allowed[rng.choice(len(allowed), p=areas / areas.sum())])


def spall_depth_map(rng: np.random.Generator, d: Defect, resolution: float = 0.012) -> FloatArray:
    """Height field (depth, metres) over the spall bbox: a rough bowl, zero on the bbox boundary."""
    u0, v0, u1, v1 = d.bbox_uv
    nx = max(int(np.ceil((u1 - u0) / resolution)) + 1, 4)
    ny = max(int(np.ceil((v1 - v0) / resolution)) + 1, 4)
    gu, gv = np.meshgrid(np.linspace(u0, u1, nx), np.linspace(v0, v1, ny))
    du, dv = gu - d.centre_uv[0], gv - d.centre_uv[1]
    rr = np.hypot(du, dv) / d.blob_radius(np.arctan2(dv, du))
    bowl = np.clip(1 - rr**2, 0, 1) ** 0.6
    rough = gaussian_filter(rng.standard_normal((ny, nx)), 1.2)
    rough /= max(np.abs(rough).max(), 1e-9)
    depth = d.depth * bowl * (0.8 + 0.2 * rough) + 0.002 * rough * (bowl > 0)
    depth = np.clip(depth, 0, None)
    depth[0, :] = depth[-1, :] = depth[:, 0] = depth[:, -1] = 0
    return depth


def place_defects(
    rng: np.random.Generator, surfaces: list[Surface], counts: dict[str, int], first_id: int = 0
) -> list[Defect]:
    """Place defects of each class on the surfaces where that class occurs.

    Spalls and rebar go on concrete surfaces that are still to be meshed; cracks and efflorescence on
    concrete; corrosion on steel (webs, flanges, plates around bolts) and on concrete below bearings.
    """
    concrete = [i for i, s in enumerate(surfaces) if s.material == Material.CONCRETE and s.width > 0.6 and s.height > 0.4]
    cuttable = [i for i in concrete if not surfaces[i].meshed]
    steel = [i for i, s in enumerate(surfaces) if s.material == Material.STEEL_PAINT]
    taken: dict[int, list[tuple[float, float, float, float]]] = {}
    out: list[Defect] = []

    def new_id() -> int:
        return first_id + len(out)

    def try_blob(cls: str, allowed: list[int], r_range: tuple[float, float], amount: float) -> Defect | None:
        for _ in range(40):
            si = _pick_surface(rng, surfaces, allowed)
            s = surfaces[si]
            r = float(rng.uniform(*r_range))
            r = min(r, 0.3 * min(s.width, s.height))
            c = np.array([rng.uniform(0, s.width), rng.uniform(0, s.height)])
            box = (c[0] - 1.45 * r, c[1] - 1.45 * r, c[0] + 1.45 * r, c[1] + 1.45 * r)
            if not _fits(s, box, taken.get(si, []) if cls in ("spall", "exposed_rebar") else []):
                continue
            h, outline = _blob(rng, c, r, amount)
            d = Defect(new_id(), cls, s.element_id, si, outline, centre_uv=c, radius=r, harmonics=h, bbox_uv=box)
            return d
        return None

    for cls in DEFECT_CLASSES:
        for _ in range(counts.get(cls, 0)):
            if cls in ("spall", "exposed_rebar") and cuttable:
                deep = cls == "exposed_rebar"
                d = try_blob("spall", cuttable, (0.12, 0.35) if deep else (0.06, 0.3), 0.35)
                if d is None:
                    continue
                d.depth = float(rng.uniform(0.045, 0.07) if deep else rng.uniform(0.01, 0.04))
                d.depth_map = spall_depth_map(rng, d)
                taken.setdefault(d.surface, []).append(d.bbox_uv)
                surfaces[d.surface].openings.append(d.bbox_uv)
                d.outline_uv = _spall_outline(d)
                out.append(d)
                if deep:
                    out.append(_rebar_in(rng, d, new_id()))
            elif cls == "crack" and concrete:
                si = _pick_surface(rng, surfaces, concrete)
                s = surfaces[si]
                length = float(rng.uniform(0.3, min(2.5, 0.9 * max(s.width, s.height))))
                n = max(int(length / 0.05), 4)
                start = np.array([rng.uniform(0.1, s.width - 0.1), rng.uniform(0.1, s.height - 0.1)])
                heading = rng.uniform(0, 2 * np.pi)
                turns = np.cumsum(rng.normal(0, 0.25, n))
                steps = length / n * np.stack([np.cos(heading + turns), np.sin(heading + turns)], 1)
                pts = np.vstack([start, start + np.cumsum(steps, axis=0)])
                pts = np.clip(pts, [0.02, 0.02], [s.width - 0.02, s.height - 0.02])
                width = float(np.clip(rng.lognormal(np.log(0.0008), 0.9), 0.0001, 0.005))
                (u0, v0), (u1, v1) = pts.min(0), pts.max(0)
                out.append(Defect(new_id(), "crack", s.element_id, si, pts, width=width,
                                  bbox_uv=(float(u0), float(v0), float(u1), float(v1))))
            elif cls == "efflorescence" and concrete:
                d = try_blob(cls, concrete, (0.15, 0.8), 0.5)
                if d is not None:
                    out.append(d)
            elif cls == "corrosion" and (steel or concrete):
                d = try_blob(cls, steel or concrete, (0.06, 0.45), 0.5)
                if d is not None:
                    out.append(d)
    return out


def _spall_outline(d: Defect) -> FloatArray:
    th = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    r = d.blob_radius(th)
    return d.centre_uv + r[:, None] * np.stack([np.cos(th), np.sin(th)], 1)


REBAR_DIAMETER = 0.016  # metres


def _rebar_in(rng: np.random.Generator, spall: Defect, defect_id: int) -> Defect:
    """Bars at cover depth across a deep spall; the defect outline is where the bowl is deeper than cover."""
    cover = 0.6 * spall.depth
    core = float(np.sqrt(max(1 - (cover / (0.9 * spall.depth)) ** (1 / 0.6), 0.05)))
    th = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    outline = spall.centre_uv + core * spall.blob_radius(th)[:, None] * np.stack([np.cos(th), np.sin(th)], 1)
    u0, v0, u1, v1 = spall.bbox_uv
    spacing = 0.15
    offset = rng.uniform(0, spacing)
    bars = []
    horizontal = bool(rng.integers(2))
    if horizontal:
        for vv in np.arange(v0 + offset, v1, spacing):
            bars.append((np.array([u0, vv]), np.array([u1, vv])))
    else:
        for uu in np.arange(u0 + offset, u1, spacing):
            bars.append((np.array([uu, v0]), np.array([uu, v1])))
    if not bars:
        bars.append((np.array([u0, spall.centre_uv[1]]), np.array([u1, spall.centre_uv[1]])))
    return Defect(
        defect_id, "exposed_rebar", spall.element_id, spall.surface, outline, width=REBAR_DIAMETER, depth=cover,
        centre_uv=spall.centre_uv, radius=core * spall.radius, harmonics=spall.harmonics, bbox_uv=spall.bbox_uv,
        host_defect=spall.id, bars=bars,
    )  # fmt: skip
