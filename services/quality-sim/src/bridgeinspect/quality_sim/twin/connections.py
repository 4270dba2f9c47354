"""Bolted connections: bolt sizes, bolt patterns, splice and gusset plates, bolt geometry.

Dimensions in metres after EN 14399-4 (HV high-strength structural bolting assemblies).
A bolt's `centre` is the point on its axis at the outer surface of the head-side plate (where the
washer sits) and `axis` is the unit vector pointing from that surface towards the head.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .meshing import FloatArray, Hole, Material, MeshBuilder, perforated_plate, prism


@dataclass(frozen=True)
class BoltSize:
    """Geometry of one bolt assembly (metres)."""

    name: str
    diameter: float
    hole_diameter: float
    head_across_flats: float
    head_height: float
    washer_diameter: float
    washer_thickness: float
    nut_height: float
    thread_protrusion: float


BOLT_SIZES: dict[str, BoltSize] = {
    "M20": BoltSize("M20", 0.020, 0.022, 0.032, 0.013, 0.037, 0.004, 0.016, 0.008),
    "M22": BoltSize("M22", 0.022, 0.024, 0.036, 0.014, 0.039, 0.004, 0.018, 0.009),
    "M24": BoltSize("M24", 0.024, 0.026, 0.041, 0.015, 0.044, 0.004, 0.020, 0.010),
}


@dataclass(frozen=True)
class BoltPattern:
    """A rows x columns bolt group: pitch along rows (v), gauge along columns (u), edge distance (metres)."""

    rows: int
    cols: int
    pitch: float
    gauge: float
    edge: float

    @property
    def plate_size(self) -> tuple[float, float]:
        """(width along u, height along v) of a plate holding exactly this group."""
        return (self.cols - 1) * self.gauge + 2 * self.edge, (self.rows - 1) * self.pitch + 2 * self.edge

    def hole_uv(self, u0: float = 0.0, v0: float = 0.0) -> FloatArray:
        """Hole centres (cols*rows, 2), row-major from the lower-left, offset by (u0, v0)."""
        r, c = np.meshgrid(np.arange(self.rows), np.arange(self.cols), indexing="ij")
        return np.stack([u0 + self.edge + c.ravel() * self.gauge, v0 + self.edge + r.ravel() * self.pitch], 1)


@dataclass(frozen=True)
class ConnectionSpec:
    """A bolted web splice: `groups` bolt groups (1, or 2 either side of a joint) on cover plates."""

    pattern: BoltPattern
    bolt: str = "M22"
    plate_thickness: float = 0.012
    groups: int = 2
    joint_gap: float = 0.010
    missing: tuple[int, ...] = ()  # bolt indices missing in the bridge's first web splice

    @property
    def bolt_count(self) -> int:
        return self.groups * self.pattern.rows * self.pattern.cols


def benchmark_35_bolt() -> ConnectionSpec:
    """Seed 000 benchmark: one splice plate, 35 bolts (5 rows x 7 columns, M22), one bolt missing."""
    return ConnectionSpec(
        pattern=BoltPattern(rows=5, cols=7, pitch=0.075, gauge=0.075, edge=0.045),
        bolt="M22",
        plate_thickness=0.012,
        groups=1,
        missing=(17,),
    )


@dataclass
class Bolt:
    """One bolt position in the twin (ENU after the bridge transform)."""

    id: int
    connection_id: int
    centre: FloatArray
    axis: FloatArray
    diameter: float
    size: str
    present: bool
    grip: float  # total clamped thickness, metres


@dataclass
class Connection:
    """A bolted connection: its plates are elements; its bolts reference it."""

    id: int
    kind: str  # "web_splice", "flange_splice", "gusset"
    element_id: int  # the element of its plates
    host_element_id: int
    bolt_ids: list[int] = field(default_factory=list)
    centre: FloatArray = field(default_factory=lambda: np.zeros(3))
    normal: FloatArray = field(default_factory=lambda: np.zeros(3))


def emit_bolt(builder: MeshBuilder, bolt: Bolt, size: BoltSize, *, element: int) -> None:
    """Hex head and washer on the axis side, shank through the grip, washer, nut and thread on the far side."""
    a = bolt.axis / np.linalg.norm(bolt.axis)
    c = bolt.centre
    phase = float((bolt.id * 0.6180339) % 1.0) * np.pi / 3  # heads are not all aligned
    r_hex = size.head_across_flats / np.sqrt(3.0)
    back = c - a * bolt.grip
    parts = [
        prism(c, a, size.washer_diameter / 2, size.washer_thickness, 20),
        prism(c + a * size.washer_thickness, a, r_hex, size.head_height, 6, phase),
        prism(back, a, size.diameter / 2, bolt.grip, 10),
        prism(back, -a, size.washer_diameter / 2, size.washer_thickness, 20),
        prism(back - a * size.washer_thickness, -a, r_hex, size.nut_height, 6, phase + 0.3),
        prism(back - a * (size.washer_thickness + size.nut_height), -a, size.diameter / 2, size.thread_protrusion, 12),
    ]
    for v, f in parts:
        builder.add(v, f, element=element, material=Material.GALVANISED, bolt=bolt.id)


def emit_plate(
    builder: MeshBuilder,
    *,
    origin: ArrayLike,
    u: FloatArray,
    v: FloatArray,
    width: float,
    height: float,
    thickness: float,
    holes_uv: FloatArray,
    hole_radius: float,
    element: int,
    material: Material = Material.STEEL_PAINT,
) -> None:
    """A perforated plate; origin is the lower-left corner on the plate's mid-plane."""
    holes = [Hole(float(a), float(b), hole_radius) for a, b in holes_uv]
    verts, faces = perforated_plate(origin, u, v, width=width, height=height, thickness=thickness, holes=holes)
    builder.add(verts, faces, element=element, material=material)


@dataclass(frozen=True)
class ConnectionBox:
    """An oriented box around a connection's plates: where its point cloud lies (local ENU metres)."""

    centre: FloatArray
    axes: FloatArray  # 3x3, columns: along the bolt rows, across them, the plate normal (towards the heads)
    half_extents: FloatArray  # metres along each axis


def connection_box(connection: Connection, bolts: list[Bolt], *, margin_m: float = 0.08,
                   depth_m: float = 0.06) -> ConnectionBox:
    """The plate region of a connection from its bolt centres, padded by the plate's edge margin."""
    n = np.asarray(connection.normal, float)
    n = n / np.linalg.norm(n)
    pts = np.array([bolts[i].centre for i in connection.bolt_ids], float)
    centre = pts.mean(0) if len(pts) else np.asarray(connection.centre, float)
    flat = (pts - centre) - np.outer((pts - centre) @ n, n)
    if len(pts) >= 2 and np.linalg.norm(flat) > 0:
        u = np.linalg.svd(flat, full_matrices=False)[2][0]
    else:
        u = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = u - (u @ n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    axes = np.column_stack([u, v, n])
    local = flat @ axes[:, :2] if len(pts) else np.zeros((1, 2))
    half = np.array([np.abs(local[:, 0]).max() + margin_m, np.abs(local[:, 1]).max() + margin_m, depth_m])
    return ConnectionBox(centre=centre, axes=axes, half_extents=half)
