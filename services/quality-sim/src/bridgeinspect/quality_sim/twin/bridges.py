"""Parametric bridge model: steel plate-girder bridge with a concrete deck, or a concrete beam bridge.

Built in the bridge frame (x along the axis from the first abutment, y across, z up, ground at z = 0)
and then turned by the georeference heading into local ENU metres. Deterministic for (params, seed).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from bridgeinspect.core.geodesy import LocalFrame

from .connections import (
    BOLT_SIZES,
    Bolt,
    BoltPattern,
    Connection,
    ConnectionSpec,
    benchmark_35_bolt,
    emit_bolt,
)
from .defects import REBAR_DIAMETER, Defect, Surface, place_defects
from .meshing import (
    FloatArray,
    Material,
    MeshBuilder,
    TriangleMesh,
    box,
    face_with_openings,
    heightfield_patch,
    prism,
    tube,
)
from .steelwork import cross_frames, steel_girder

X, Y, Z = np.eye(3)
# Where a twin stands unless its spec says otherwise: ground under the first abutment, bridge axis due east.
TWIN_SITE = LocalFrame(latitude_deg=-33.8166, longitude_deg=150.8710, height_m=30.0, heading_deg=90.0)

AASHTO = {
    "deck": 12,
    "steel_girder": 107,
    "concrete_beam": 110,
    "pier_column": 205,
    "pier_wall": 210,
    "abutment": 215,
    "pier_cap": 234,
    "bearing": 310,
    "barrier": 331,
    "wearing_surface": 510,
}


@dataclass(frozen=True)
class BridgeParams:
    """Bridge parameters (metres unless stated)."""

    structure: str = "steel_plate_girder"  # or "concrete_beam"
    span_lengths: tuple[float, ...] = (30.0, 30.0)
    deck_width: float = 10.0
    deck_thickness: float = 0.22
    soffit_height: float = 6.0  # deck soffit above ground
    girder_count: int = 4
    girder_depth: float = 1.4
    flange_width: float = 0.40
    flange_thickness: float = 0.025
    web_thickness: float = 0.012
    beam_width: float = 0.5  # concrete beams
    pier_shape: str = "circular"  # "circular", "rectangular" or "wall"
    pier_columns: int = 2
    pier_size: float = 1.0  # column diameter or side
    cross_frame_spacing: float = 7.5
    splice_fractions: tuple[float, ...] = (0.3,)  # per span, fraction of the span length
    splice: ConnectionSpec = field(
        default_factory=lambda: ConnectionSpec(pattern=BoltPattern(rows=9, cols=2, pitch=0.09, gauge=0.08, edge=0.045))
    )
    flange_splices: bool = True
    gussets: bool = True
    missing_bolt_probability: float = 0.01
    defect_counts: tuple[tuple[str, int], ...] = (
        ("crack", 8), ("spall", 4), ("exposed_rebar", 2), ("efflorescence", 4), ("corrosion", 5),
    )  # fmt: skip
    barrier_height: float = 0.8
    georef: LocalFrame = TWIN_SITE

    @property
    def length(self) -> float:
        return float(sum(self.span_lengths))


@dataclass
class Element:
    """One structural (or context) element of the twin."""

    id: int
    type: str
    name: str
    material: Material
    aashto: int | None
    span: int | None = None


@dataclass
class Bridge:
    """The built twin, all geometry in local ENU metres."""

    params: BridgeParams
    seed: int
    elements: list[Element]
    bolts: list[Bolt]
    connections: list[Connection]
    defects: list[Defect]
    surfaces: list[Surface]
    mesh: TriangleMesh
    rotation: FloatArray  # bridge frame -> ENU

    def to_bridge_frame(self, enu: FloatArray) -> FloatArray:
        """ENU points (N,3) -> bridge-frame points."""
        p = np.asarray(enu)
        r = self.rotation.astype(p.dtype)
        # explicit 3x3 product: much faster than a BLAS call on tall (N,3) arrays
        return np.stack([p[:, 0] * r[0, k] + p[:, 1] * r[1, k] + p[:, 2] * r[2, k] for k in range(3)], 1)

    def to_enu(self, local: FloatArray) -> FloatArray:
        """Bridge-frame points (N,3) -> ENU."""
        return np.asarray(local) @ self.rotation.T

    def element(self, type_: str) -> list[Element]:
        return [e for e in self.elements if e.type == type_]


class _Builder:
    def __init__(self, params: BridgeParams, seed: int) -> None:
        self.p = params
        self.rng = np.random.default_rng(seed)
        self.mesh = MeshBuilder()
        self.elements: list[Element] = []
        self.surfaces: list[Surface] = []
        self.bolts: list[Bolt] = []
        self.connections: list[Connection] = []

    def element(self, type_: str, name: str, material: Material, span: int | None = None, aashto: int | None = None) -> int:
        eid = len(self.elements)
        self.elements.append(Element(eid, type_, name, material, AASHTO.get(type_, aashto), span))
        return eid

    # --- concrete boxes whose faces are meshed after spalls are cut ------------------------------
    def concrete_box(self, eid: int, lo: ArrayLike, hi: ArrayLike, *, roles: dict[str, str], top: Material = Material.CONCRETE) -> None:
        x0, y0, z0 = np.asarray(lo, float)
        x1, y1, z1 = np.asarray(hi, float)
        dx, dy, dz = np.subtract(hi, lo)
        faces = {
            "-z": ((x0, y1, z0), X, -Y, dx, dy),
            "+z": ((x0, y0, z1), X, Y, dx, dy),
            "-y": ((x0, y0, z0), X, Z, dx, dz),
            "+y": ((x1, y1, z0), -X, Z, dx, dz),
            "-x": ((x0, y1, z0), -Y, Z, dy, dz),
            "+x": ((x1, y0, z0), Y, Z, dy, dz),
        }
        for key, (o, u, v, w, h) in faces.items():
            mat = top if key == "+z" else Material.CONCRETE
            role = roles.get(key, "hidden")
            self.surfaces.append(Surface(eid, np.array(o, float), u.copy(), v.copy(), float(w), float(h), mat, role, meshed=False))

    def mesh_surfaces(self, defects: list[Defect]) -> None:
        by_surface: dict[int, list[Defect]] = {}
        for d in defects:
            by_surface.setdefault(d.surface, []).append(d)
        for si, s in enumerate(self.surfaces):
            if s.meshed:
                continue
            v, f = face_with_openings(s.origin, s.u, s.v, width=s.width, height=s.height, openings=s.openings)
            self.mesh.add(v, f, element=s.element_id, material=s.material)
            for d in by_surface.get(si, []):
                u0, v0, u1, v1 = d.bbox_uv
                if d.cls == "spall" and d.depth_map is not None:
                    pv, pf = heightfield_patch(s.to_3d([u0, v0])[0], s.u, s.v, width=u1 - u0, height=v1 - v0, depth=d.depth_map)
                    self.mesh.add(pv, pf, element=s.element_id, material=Material.CONCRETE, defect=d.id)
                elif d.cls == "exposed_rebar":
                    n = s.normal
                    for a, b in d.bars:
                        pa = s.to_3d(a)[0] - n * (d.depth + REBAR_DIAMETER / 2)
                        pb = s.to_3d(b)[0] - n * (d.depth + REBAR_DIAMETER / 2)
                        tv, tf = tube(pa, pb, REBAR_DIAMETER / 2, 8)
                        self.mesh.add(tv, tf, element=s.element_id, material=Material.REBAR, defect=d.id)
            s.meshed = True

    def steel_box(self, eid: int, lo: ArrayLike, hi: ArrayLike, material: Material = Material.STEEL_PAINT) -> None:
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        v, f = box((lo + hi) / 2, hi - lo)
        self.mesh.add(v, f, element=eid, material=material)

    # --- bolts ---------------------------------------------------------------------------------
    def add_bolts(self, cid: int, eid: int, points: FloatArray, axis: FloatArray, grip: float, size: str, forced_missing: tuple[int, ...]) -> None:
        conn = self.connections[cid]
        for k, c in enumerate(points):
            present = k not in forced_missing and not (self.rng.random() < self.p.missing_bolt_probability)
            b = Bolt(len(self.bolts), cid, np.asarray(c, float), np.asarray(axis, float), BOLT_SIZES[size].diameter, size, present, grip)
            self.bolts.append(b)
            conn.bolt_ids.append(b.id)
            if present:
                emit_bolt(self.mesh, b, BOLT_SIZES[size], element=eid)


def _girder_y(p: BridgeParams) -> FloatArray:
    spacing = (p.deck_width - 2 * 1.0) / max(p.girder_count - 1, 1)
    return np.asarray((np.arange(p.girder_count) - (p.girder_count - 1) / 2) * spacing, float)


def build_bridge(params: BridgeParams | None = None, seed: int = 0) -> Bridge:
    """Build the twin for `params` (default: two-span steel plate girder bridge) and `seed`."""
    p = params or BridgeParams()
    b = _Builder(p, seed)
    L = p.length
    W = p.deck_width
    zs = p.soffit_height
    zt = zs + p.deck_thickness
    gy = _girder_y(p)
    steel = p.structure == "steel_plate_girder"
    zb = zs - p.girder_depth  # girder bottom
    bearing_h = 0.08 if steel else 0.05
    z_seat = zb - bearing_h - (0.03 if steel else 0.0)
    span_x = np.r_[0.0, np.cumsum(p.span_lengths)]

    # ground and approach embankments
    g = b.element("ground", "ground", Material.GROUND)
    gv, gf = face_with_openings(np.array([-45.0, -W / 2 - 35, 0.0]), X, Y, width=L + 90, height=W + 70, openings=[])
    b.mesh.add(gv, gf, element=g, material=Material.GROUND)
    for x0, x1 in ((-45.0, -2.5), (L + 2.5, L + 45.0)):
        b.steel_box(g, (x0, -W / 2 - 1.5, 0.0), (x1, W / 2 + 1.5, zt - 0.05), Material.GROUND)

    # deck, wearing surface and barriers
    deck = b.element("deck", "deck", Material.CONCRETE)
    b.concrete_box(deck, (0.0, -W / 2, zs), (L, W / 2, zt), roles={"-z": "soffit", "-y": "fascia", "+y": "fascia"}, top=Material.ASPHALT)
    flange_keepout = [(0.0, W / 2 - y - p.flange_width / 2 - 0.15, L, W / 2 - y + p.flange_width / 2 + 0.15) for y in gy]
    b.surfaces[-6].keepout = flange_keepout  # the soffit's v axis runs from +W/2 towards -W/2
    for side in (-1, 1):
        bar = b.element("barrier", f"barrier_{'left' if side > 0 else 'right'}", Material.CONCRETE)
        y0, y1 = (W / 2 - 0.4, W / 2) if side > 0 else (-W / 2, -W / 2 + 0.4)
        b.concrete_box(bar, (0.0, y0, zt), (L, y1, zt + p.barrier_height), roles={"+y" if side > 0 else "-y": "side"})

    # superstructure
    for si, (xa, xb) in enumerate(zip(span_x[:-1], span_x[1:], strict=False)):
        for gi, y in enumerate(gy):
            if steel:
                steel_girder(b, si, gi, xa + 0.3, xb - 0.3, y, zb)
            else:
                beam = b.element("concrete_beam", f"beam_s{si + 1}_g{gi + 1}", Material.CONCRETE, si)
                hw = p.beam_width / 2
                b.concrete_box(beam, (xa + 0.3, y - hw, zb), (xb - 0.3, y + hw, zs), roles={"-z": "bottom", "-y": "side", "+y": "side"})
        if steel:
            cross_frames(b, si, xa + 0.3, xb - 0.3, gy, zb)
        else:
            for xd in (xa + 0.45, xb - 0.45):
                dia = b.element("diaphragm", f"diaphragm_s{si + 1}_x{xd:.1f}", Material.CONCRETE, si)
                b.concrete_box(dia, (xd - 0.15, gy[0], zb + 0.3), (xd + 0.15, gy[-1], zs), roles={"-x": "side", "+x": "side"})
        # bearings at both ends of each girder
        for gi, y in enumerate(gy):
            for xe in (xa + 0.45, xb - 0.45):
                br = b.element("bearing", f"bearing_s{si + 1}_g{gi + 1}_x{xe:.1f}", Material.ELASTOMER, si)
                b.steel_box(br, (xe - 0.15, y - 0.2, z_seat), (xe + 0.15, y + 0.2, z_seat + bearing_h), Material.ELASTOMER)
                if steel:
                    b.steel_box(br, (xe - 0.2, y - 0.25, zb - 0.03), (xe + 0.2, y + 0.25, zb), Material.STEEL_BARE)

    # substructure: piers at interior supports, abutments at the ends
    for pi, xp in enumerate(span_x[1:-1]):
        cap = b.element("pier_cap", f"pier{pi + 1}_cap", Material.CONCRETE)
        cap_lo = (xp - 0.8, -W / 2 + 0.3, z_seat - 1.1)
        b.concrete_box(cap, cap_lo, (xp + 0.8, W / 2 - 0.3, z_seat), roles={"-x": "side", "+x": "side", "-z": "bottom", "-y": "end", "+y": "end"})
        zc = z_seat - 1.1
        if p.pier_shape == "wall":
            col = b.element("pier_wall", f"pier{pi + 1}_wall", Material.CONCRETE)
            b.concrete_box(col, (xp - p.pier_size / 2, -W / 2 + 1.0, 0.0), (xp + p.pier_size / 2, W / 2 - 1.0, zc), roles={"-x": "side", "+x": "side"})
            continue
        ys = np.linspace(-W / 2 + 1.6, W / 2 - 1.6, p.pier_columns) if p.pier_columns > 1 else np.zeros(1)
        for ci, yc in enumerate(ys):
            col = b.element("pier_column", f"pier{pi + 1}_column{ci + 1}", Material.CONCRETE)
            if p.pier_shape == "circular":
                v, f = prism((xp, yc, 0.0), Z, p.pier_size / 2, zc, 40)
                b.mesh.add(v, f, element=col, material=Material.CONCRETE)
            else:
                h = p.pier_size / 2
                b.concrete_box(col, (xp - h, yc - h, 0.0), (xp + h, yc + h, zc), roles={"-x": "side", "+x": "side", "-y": "side", "+y": "side"})
    for ai, (xf, sgn) in enumerate(((0.0, -1), (L, 1))):
        ab = b.element("abutment", f"abutment{ai + 1}", Material.CONCRETE)
        front = "+x" if sgn < 0 else "-x"
        xa0, xa1 = (xf - 2.5, xf + 0.7) if sgn < 0 else (xf - 0.7, xf + 2.5)
        b.concrete_box(ab, (xa0, -W / 2 - 0.5, 0.0), (xa1, W / 2 + 0.5, z_seat), roles={front: "face"})
        xb0, xb1 = (xf - 2.5, xf - 0.05) if sgn < 0 else (xf + 0.05, xf + 2.5)
        b.concrete_box(ab, (xb0, -W / 2 - 0.5, z_seat), (xb1, W / 2 + 0.5, zt), roles={front: "backwall"})

    # defects on the surfaces where each class occurs, then the deferred concrete faces
    eligible = [i for i, s in enumerate(b.surfaces) if s.role != "hidden"]
    view = [b.surfaces[i] for i in eligible]
    counts = dict(p.defect_counts)
    defects = place_defects(b.rng, view, counts)
    for d in defects:
        d.surface = eligible[d.surface]
    _corrosion_at_connections(b, defects)
    b.mesh_surfaces(defects)

    # bridge frame -> ENU
    r = p.georef.bridge_to_enu()
    mesh = b.mesh.build().transformed(r, np.zeros(3))
    for s in b.surfaces:
        s.origin, s.u, s.v = r @ s.origin, r @ s.u, r @ s.v
    for bolt in b.bolts:
        bolt.centre, bolt.axis = r @ bolt.centre, r @ bolt.axis
    for c in b.connections:
        c.centre, c.normal = r @ c.centre, r @ c.normal
    return Bridge(p, seed, b.elements, b.bolts, b.connections, defects, b.surfaces, mesh, r)


def _corrosion_at_connections(b: _Builder, defects: list[Defect]) -> None:
    """Corrosion stains around some bolts and plate edges of splice plates."""
    from .defects import _blob

    plates = [i for i, s in enumerate(b.surfaces) if s.role == "plate"]
    for si in plates:
        if b.rng.random() > 0.25:
            continue
        s = b.surfaces[si]
        c = np.array([b.rng.uniform(0.05, s.width - 0.05), b.rng.uniform(0.0, 0.3) * s.height])
        r = float(b.rng.uniform(0.04, 0.12))
        h, outline = _blob(b.rng, c, r, 0.5)
        outline = np.clip(outline, 0, [s.width, s.height])
        box_ = (c[0] - 1.5 * r, c[1] - 1.5 * r, c[0] + 1.5 * r, c[1] + 1.5 * r)
        defects.append(Defect(len(defects), "corrosion", s.element_id, si, outline, centre_uv=c, radius=r, harmonics=h, bbox_uv=box_))


# --- presets -------------------------------------------------------------------------------------


def preset(name: str) -> BridgeParams:
    """Named parameter sets: 'default', 'seed002-project1', 'seed002-project2', 'benchmark-35', 'concrete-beam'."""
    if name == "default":
        return BridgeParams()
    if name == "seed002-project1":
        # Table 2, project 1: concrete beam bridge, 36.0 m x 6.0 m, deck 4.5-6.8 m, 2 piers.
        return BridgeParams(
            structure="concrete_beam", span_lengths=(12.0, 12.0, 12.0), deck_width=6.0, deck_thickness=0.25,
            soffit_height=6.55, girder_count=3, girder_depth=2.05, beam_width=0.45, pier_shape="circular",
            pier_columns=2, pier_size=0.8,
        )  # fmt: skip
    if name == "seed002-project2":
        # Table 2, project 2: concrete beam bridge, 200.0 m x 22.5 m, deck 18.2-19.4 m, 3 piers.
        return BridgeParams(
            structure="concrete_beam", span_lengths=(50.0, 50.0, 50.0, 50.0), deck_width=22.5, deck_thickness=0.25,
            soffit_height=19.15, girder_count=8, girder_depth=0.95, beam_width=0.6, pier_shape="wall", pier_size=1.6,
        )  # fmt: skip
    if name == "benchmark-35":
        return BridgeParams(
            span_lengths=(14.0,), deck_width=5.0, girder_count=2, soffit_height=4.0, girder_depth=1.2,
            splice_fractions=(0.5,), splice=benchmark_35_bolt(), flange_splices=False, gussets=True,
            missing_bolt_probability=0.0,
        )  # fmt: skip
    if name == "concrete-beam":
        return BridgeParams(structure="concrete_beam", span_lengths=(18.0, 18.0), girder_count=4, girder_depth=1.1)
    raise KeyError(f"unknown bridge preset {name!r}")


PRESETS = ("default", "seed002-project1", "seed002-project2", "benchmark-35", "concrete-beam")


def random_params(rng: np.random.Generator, *, family: str = "train") -> BridgeParams:
    """Random bridge parameters for detector datasets; 'val' draws from other ranges than 'train'."""
    val = family == "val"
    steel = rng.random() < (0.5 if val else 0.65)
    nspan = int(rng.integers(1, 3))
    spans = tuple(float(rng.uniform(22, 30) if val else rng.uniform(15, 22)) for _ in range(nspan))
    counts = (("crack", 14), ("spall", 8), ("exposed_rebar", 5), ("efflorescence", 8), ("corrosion", 10))
    return BridgeParams(
        structure="steel_plate_girder" if steel else "concrete_beam",
        span_lengths=spans,
        deck_width=float(rng.uniform(11, 14) if val else rng.uniform(7, 11)),
        soffit_height=float(rng.uniform(6.5, 9) if val else rng.uniform(4, 6.5)),
        girder_count=int(rng.integers(4, 6) if val else rng.integers(3, 5)),
        girder_depth=float(rng.uniform(1.3, 1.7) if val else rng.uniform(0.9, 1.3)),
        pier_shape=str(rng.choice(["wall", "rectangular"] if val else ["circular", "rectangular"])),
        missing_bolt_probability=0.05,
        defect_counts=counts,
        georef=replace(TWIN_SITE, heading_deg=float(rng.uniform(0, 360))),
    )


def with_missing(params: BridgeParams, missing: tuple[int, ...]) -> BridgeParams:
    """Copy of params whose splice connections miss the given bolt indices."""
    return replace(params, splice=replace(params.splice, missing=missing))
