"""The steel members of a plate-girder span: girders with their bolted web and flange splices, and the X-braced
cross-frames with gussets bolted to the girders' stiffeners (bridge frame, metres; see `bridges`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .connections import BOLT_SIZES, BoltPattern, Connection, emit_plate
from .defects import Surface
from .meshing import FloatArray, Material, box

if TYPE_CHECKING:
    from .bridges import _Builder

X, Y, Z = np.eye(3)


def steel_girder(b: _Builder, si: int, gi: int, x0: float, x1: float, y: float, zb: float) -> None:
    p = b.p
    eid = b.element("steel_girder", f"girder_s{si + 1}_g{gi + 1}", Material.STEEL_PAINT, si)
    tf, tw, bf = p.flange_thickness, p.web_thickness, p.flange_width
    zs = p.soffit_height
    b.steel_box(eid, (x0, y - bf / 2, zs - tf), (x1, y + bf / 2, zs))  # top flange
    web_lo, web_hi = zb + tf, zs - tf
    spec = p.splice
    pw, ph = spec.pattern.plate_size
    splice_w = pw * spec.groups + spec.joint_gap * (spec.groups - 1)
    splices = [x0 + f * (x1 - x0) - splice_w / 2 for f in p.splice_fractions]
    size = BOLT_SIZES[spec.bolt]
    head_side = -1.0 if y < 0 else 1.0  # heads face outwards
    # web in pieces: plain boxes between splice regions, perforated plates inside them
    cuts = [x0]
    for xs in splices:
        cuts += [xs, xs + splice_w]
    cuts.append(x1)
    for k in range(0, len(cuts), 2):
        b.steel_box(eid, (cuts[k], y - tw / 2, web_lo), (cuts[k + 1], y + tw / 2, web_hi))
    fl_pattern = BoltPattern(rows=1, cols=3, pitch=0.08, gauge=0.08, edge=0.045)
    fpw = fl_pattern.plate_size[0]
    for xs in splices:
        z0 = (web_lo + web_hi) / 2 - ph / 2
        holes = np.concatenate([spec.pattern.hole_uv(gk * (pw + spec.joint_gap), 0.0) for gk in range(spec.groups)])
        web_holes = holes + [0.0, z0 - web_lo]
        emit_plate(b.mesh, origin=(xs, y, web_lo), u=X, v=Z, width=splice_w, height=web_hi - web_lo, thickness=tw,
                   holes_uv=web_holes, hole_radius=size.hole_diameter / 2, element=eid)  # fmt: skip
        conn_e = b.element("splice_plate", f"web_splice_s{si + 1}_g{gi + 1}_x{xs:.2f}", Material.STEEL_PAINT, si)
        for side in (-1.0, 1.0):
            yc = y + side * (tw / 2 + spec.plate_thickness / 2)
            emit_plate(b.mesh, origin=(xs, yc, z0), u=X, v=Z, width=splice_w, height=ph, thickness=spec.plate_thickness,
                       holes_uv=holes, hole_radius=size.hole_diameter / 2, element=conn_e)  # fmt: skip
            n_out = -Y if side < 0 else Y
            s_origin = np.array([xs, yc + side * spec.plate_thickness / 2, z0]) if side < 0 else np.array([xs + splice_w, yc + side * spec.plate_thickness / 2, z0])
            b.surfaces.append(Surface(conn_e, s_origin, X if side < 0 else -X, Z.copy(), splice_w, ph, Material.STEEL_PAINT, "plate"))
            _ = n_out
        cid = len(b.connections)
        centre = np.array([xs + splice_w / 2, y + head_side * (tw / 2 + spec.plate_thickness), z0 + ph / 2])
        b.connections.append(Connection(cid, "web_splice", conn_e, eid, centre=centre, normal=head_side * Y))
        pts = np.stack([xs + holes[:, 0], np.full(len(holes), centre[1]), z0 + holes[:, 1]], 1)
        first = not any(c.kind == "web_splice" for c in b.connections[:cid])
        b.add_bolts(cid, conn_e, pts, head_side * Y, tw + 2 * spec.plate_thickness, spec.bolt, spec.missing if first else ())
        # bottom flange splice: outer plate below, two inner plates above, bolts up through all three
        if p.flange_splices:
            a = tw / 2 + 0.065
            rows_y = np.array([-a - 0.08, -a, a, a + 0.08])
            fx = xs + splice_w / 2 - (2 * fpw + spec.joint_gap) / 2
            cols_x = np.concatenate([fl_pattern.hole_uv(gk * (fpw + spec.joint_gap), 0.0)[:, 0] for gk in range(2)])
            fholes = np.array([[cx, ry + bf / 2] for ry in rows_y for cx in cols_x])
            emit_plate(b.mesh, origin=(fx, y - bf / 2, zb + tf / 2), u=X, v=Y, width=2 * fpw + spec.joint_gap, height=bf,
                       thickness=tf, holes_uv=fholes, hole_radius=size.hole_diameter / 2, element=eid)  # fmt: skip
            b.steel_box(eid, (x0, y - bf / 2, zb), (fx, y + bf / 2, zb + tf))
            b.steel_box(eid, (fx + 2 * fpw + spec.joint_gap, y - bf / 2, zb), (x1, y + bf / 2, zb + tf))
            fe = b.element("splice_plate", f"flange_splice_s{si + 1}_g{gi + 1}_x{xs:.2f}", Material.STEEL_PAINT, si)
            tp = spec.plate_thickness
            emit_plate(b.mesh, origin=(fx, y - bf / 2, zb - tp / 2), u=X, v=Y, width=2 * fpw + spec.joint_gap, height=bf,
                       thickness=tp, holes_uv=fholes, hole_radius=size.hole_diameter / 2, element=fe)  # fmt: skip
            inner_w = bf / 2 - tw / 2 - 0.012
            for sgn in (-1, 1):
                y_in0 = y + (tw / 2 + 0.012 if sgn > 0 else -bf / 2)
                ih = fholes[(fholes[:, 1] - bf / 2) * sgn > 0] - [0.0, y_in0 - (y - bf / 2)]
                emit_plate(b.mesh, origin=(fx, y_in0, zb + tf + tp / 2), u=X, v=Y, width=2 * fpw + spec.joint_gap, height=inner_w,
                           thickness=tp, holes_uv=ih, hole_radius=size.hole_diameter / 2, element=fe)  # fmt: skip
            fcid = len(b.connections)
            b.connections.append(Connection(fcid, "flange_splice", fe, eid, centre=np.array([fx + fpw, y, zb - tp]), normal=-Z))
            fpts = np.stack([fx + fholes[:, 0], y - bf / 2 + fholes[:, 1], np.full(len(fholes), zb - tp)], 1)
            b.add_bolts(fcid, fe, fpts, -Z, tf + 2 * tp, spec.bolt, ())
    if not p.flange_splices or not splices:
        b.steel_box(eid, (x0, y - bf / 2, zb), (x1, y + bf / 2, zb + tf))
    # steel surfaces for corrosion stains: both web faces (lower half) and the bottom flange soffit
    hh = 0.5 * (web_hi - web_lo)
    b.surfaces.append(Surface(eid, np.array([x0, y - tw / 2, web_lo]), X.copy(), Z.copy(), x1 - x0, hh, Material.STEEL_PAINT, "web"))
    b.surfaces.append(Surface(eid, np.array([x1, y + tw / 2, web_lo]), -X, Z.copy(), x1 - x0, hh, Material.STEEL_PAINT, "web"))


def cross_frames(b: _Builder, si: int, x0: float, x1: float, gy: FloatArray, zb: float) -> None:
    """X-braced cross-frames between adjacent girders: stiffeners, gussets bolted to them, diagonals and a strut."""
    p = b.p
    tf, tw = p.flange_thickness, p.web_thickness
    zs = p.soffit_height
    n = max(int((x1 - x0) / p.cross_frame_spacing), 1)
    stations = x0 + (np.arange(n + 1)) * (x1 - x0) / n
    stations[0] += 0.4
    stations[-1] -= 0.4
    size = BOLT_SIZES["M20"]
    pat = BoltPattern(rows=2, cols=2, pitch=0.075, gauge=0.075, edge=0.04)
    gw, gh = pat.plate_size
    ts = 0.012
    for xi, xc in enumerate(stations):
        for k in range(len(gy) - 1):
            e = b.element("cross_frame", f"cross_frame_s{si + 1}_b{k + 1}_x{xi + 1}", Material.STEEL_PAINT, si)
            ends = []
            for sgn, yw in ((1, gy[k]), (-1, gy[k + 1])):
                sw = 0.16  # stiffener outstand
                y_in = yw + sgn * tw / 2
                y_out = y_in + sgn * sw
                zl, zh = zb + tf, zs - tf
                zg = zl + 0.08
                # stiffener plate (normal x) perforated where the bottom gusset bolts pass
                uy0 = min(y_in, y_out)
                holes = pat.hole_uv(sw - gw if sgn > 0 else 0.0, zg - zl)
                # plate frame: u = +y, v = +z, n = -x
                emit_plate(b.mesh, origin=(xc, uy0, zl), u=Y, v=Z, width=sw, height=zh - zl, thickness=ts, holes_uv=holes,
                           hole_radius=size.hole_diameter / 2, element=e)  # fmt: skip
                ge = e
                tg = 0.010
                gx = xc + ts / 2 + tg / 2
                emit_plate(b.mesh, origin=(gx, uy0 + (sw - gw if sgn > 0 else 0.0), zg), u=Y, v=Z, width=gw, height=gh, thickness=tg,
                           holes_uv=pat.hole_uv(), hole_radius=size.hole_diameter / 2, element=ge)  # fmt: skip
                cid = len(b.connections)
                gcentre = np.array([gx + tg / 2, uy0 + (sw - gw / 2 if sgn > 0 else gw / 2), zg + gh / 2])
                b.connections.append(Connection(cid, "gusset", ge, e, centre=gcentre, normal=X.copy()))
                pts = np.stack([np.full(4, gx + tg / 2), uy0 + (sw - gw if sgn > 0 else 0.0) + pat.hole_uv()[:, 0], zg + pat.hole_uv()[:, 1]], 1)
                b.add_bolts(cid, ge, pts, X, ts + tg, "M20", ())
                ends.append((y_out - sgn * 0.02, zg + gh / 2, zh - 0.05))
            (ya, za_lo, za_hi), (yb, zb_lo, zb_hi) = ends
            xm = xc + ts / 2 + 0.010 + 0.006
            for pa, pb in (((ya, za_lo), (yb, zb_hi)), ((ya, za_hi), (yb, zb_lo)), ((ya, za_lo), (yb, zb_lo))):
                a3 = np.array([xm, pa[0], pa[1]])
                b3 = np.array([xm, pb[0], pb[1]])
                d = b3 - a3
                ln = float(np.linalg.norm(d))
                ax = d / ln
                r = np.stack([ax, X, np.cross(ax, X)], 1)
                v, f = box((a3 + b3) / 2, (ln, 0.012, 0.09), r)
                b.mesh.add(v, f, element=e, material=Material.STEEL_PAINT)
