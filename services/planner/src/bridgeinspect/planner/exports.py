"""Exports of a plan: GeoJSON, KML, QGroundControl .plan (MAVLink mission items), Litchi CSV, DJI WPML (KMZ)."""

from __future__ import annotations

import io
import json
import zipfile
from xml.sax.saxutils import escape

import numpy as np
from shapely.geometry import Polygon

from .flightpaths import SURFACE_NAMES
from .plan import Plan

# MAVLink commands (common.xml) and frames.
MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_RETURN_TO_LAUNCH = 16, 22, 20
MAV_CMD_DO_MOUNT_CONTROL, MAV_CMD_IMAGE_START_CAPTURE = 205, 2000
MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_MISSION = 3, 2


def _llh(plan: Plan, pts: np.ndarray) -> np.ndarray:
    return plan.frame.enu_to_geodetic(plan.to_enu(pts))


def _ring(plan: Plan, poly: Polygon) -> list[list[float]]:
    uv = np.asarray(poly.exterior.coords)
    llh = _llh(plan, np.c_[uv, np.zeros(len(uv))])
    return [[round(float(lon), 8), round(float(lat), 8)] for lat, lon, _ in llh]


def geojson(plan: Plan) -> dict:
    """FeatureCollection: region, piers, one LineString per mission, one Point per waypoint (lon, lat, ellipsoidal h)."""
    llh = plan.frame.enu_to_geodetic(plan.positions_enu())
    heads = plan.headings_deg()
    feats = [{"type": "Feature", "properties": {"kind": "region"},
              "geometry": {"type": "Polygon", "coordinates": [_ring(plan, plan.region.polygon)]}}]
    feats += [{"type": "Feature", "properties": {"kind": "pier", "index": i},
               "geometry": {"type": "Polygon", "coordinates": [_ring(plan, p)]}} for i, p in enumerate(plan.region.piers)]
    for m in plan.missions:
        seg = llh[m.first:m.first + m.count]
        feats.append({"type": "Feature", "properties": {
            "kind": "mission", "mission_id": m.mission_id, "surface": SURFACE_NAMES[m.surface],
            "waypoints": m.count, "duration_s": round(m.duration_s, 1), "battery_fraction": round(m.battery_fraction, 3)},
            "geometry": {"type": "LineString", "coordinates": [[float(b), float(a), float(c)] for a, b, c in seg]}})
    for i, (w, (lat, lon, h)) in enumerate(zip(plan.waypoints, llh, strict=True)):
        feats.append({"type": "Feature", "properties": {
            "kind": "waypoint", "index": i, "mission_id": w.mission_id, "surface": SURFACE_NAMES[w.surface],
            "height_agl_m": round(float(w.position[2]), 3), "heading_deg": round(float(heads[i]), 2),
            "gimbal_pitch_deg": w.pitch_deg, "take_photo": w.take_photo, "transition": w.transition},
            "geometry": {"type": "Point", "coordinates": [float(lon), float(lat), float(h)]}})
    return {"type": "FeatureCollection", "features": feats}


def kml(plan: Plan) -> str:
    """KML document: the region, and one folder per mission with its path and waypoints (absolute altitudes)."""
    llh = plan.frame.enu_to_geodetic(plan.positions_enu())
    ring = " ".join(f"{lon},{lat},0" for lon, lat in _ring(plan, plan.region.polygon))
    out = ['<?xml version="1.0" encoding="UTF-8"?>', '<kml xmlns="http://www.opengis.net/kml/2.2"><Document>',
           "<name>bridgeinspect flight plan</name>",
           f"<Placemark><name>region</name><Polygon><outerBoundaryIs><LinearRing><coordinates>{ring}"
           "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>"]
    for m in plan.missions:
        seg = llh[m.first:m.first + m.count]
        coords = " ".join(f"{lon:.8f},{lat:.8f},{h:.3f}" for lat, lon, h in seg)
        out.append(f"<Folder><name>{escape(m.mission_id)}</name>")
        out.append(f"<Placemark><name>{escape(m.mission_id)} path</name><LineString><altitudeMode>absolute"
                   f"</altitudeMode><coordinates>{coords}</coordinates></LineString></Placemark>")
        for k, (lat, lon, h) in enumerate(seg):
            out.append(f"<Placemark><name>{m.first + k}</name><Point><altitudeMode>absolute</altitudeMode>"
                       f"<coordinates>{lon:.8f},{lat:.8f},{h:.3f}</coordinates></Point></Placemark>")
        out.append("</Folder>")
    out.append("</Document></kml>")
    return "\n".join(out)


def _zip(files: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in files.items():
            z.writestr(name, data)
    return buf.getvalue()


def qgc_plans(plan: Plan) -> dict[str, dict]:
    """One QGroundControl .plan document per mission: takeoff, per waypoint gimbal + waypoint + photo, RTL."""
    llh = plan.frame.enu_to_geodetic(plan.positions_enu())
    heads = plan.headings_deg()
    docs = {}
    for m in plan.missions:
        home = plan.frame.enu_to_geodetic(plan.to_enu(m.home))[0]
        items: list[dict[str, object]] = []

        def item(cmd: int, params: list[float | None], frame: int = MAV_FRAME_MISSION,
                 items: list[dict[str, object]] = items) -> None:
            items.append({"type": "SimpleItem", "autoContinue": True, "command": cmd, "doJumpId": len(items) + 1,
                          "frame": frame, "params": params})

        first = plan.waypoints[m.first]
        item(MAV_CMD_NAV_TAKEOFF, [0, 0, 0, None, float(home[0]), float(home[1]), float(first.position[2])],
             MAV_FRAME_GLOBAL_RELATIVE_ALT)
        for i in range(m.first, m.first + m.count):
            w = plan.waypoints[i]
            item(MAV_CMD_DO_MOUNT_CONTROL, [w.pitch_deg, 0, float(heads[i]), 0, 0, 0, 2])  # MAV_MOUNT_MODE_MAVLINK_TARGETING
            hold = plan.params.dwell_s if w.take_photo else 0.0
            item(MAV_CMD_NAV_WAYPOINT, [hold, 0.5, 0, float(heads[i]), float(llh[i, 0]), float(llh[i, 1]),
                                        float(w.position[2])], MAV_FRAME_GLOBAL_RELATIVE_ALT)
            if w.take_photo:
                item(MAV_CMD_IMAGE_START_CAPTURE, [0, 0, 1, 0, 0, 0, 0])
        item(MAV_CMD_NAV_RETURN_TO_LAUNCH, [0, 0, 0, 0, 0, 0, 0])
        docs[f"{m.mission_id}.plan"] = {
            "fileType": "Plan", "version": 1, "groundStation": "bridgeinspect",
            "geoFence": {"circles": [], "polygons": [], "version": 2}, "rallyPoints": {"points": [], "version": 2},
            "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": plan.params.speed_mps,
                        "hoverSpeed": plan.params.speed_mps, "items": items,
                        "plannedHomePosition": [float(home[0]), float(home[1]), float(home[2])]},
        }
    return docs


def qgc_zip(plan: Plan) -> bytes:
    return _zip({k: json.dumps(v, indent=1).encode() for k, v in qgc_plans(plan).items()})


LITCHI_HEADER = ("latitude,longitude,altitude(m),heading(deg),curvesize(m),rotationdir,gimbalmode,gimbalpitchangle,"
                 "actiontype1,actionparam1,actiontype2,actionparam2,altitudemode,speed(m/s),poi_latitude,"
                 "poi_longitude,poi_altitude(m),poi_altitudemode,photo_timeinterval,photo_distinterval")


def litchi_csvs(plan: Plan) -> dict[str, str]:
    """One Litchi waypoint CSV per mission (altitude above take-off, gimbal interpolated; action 1 = photo,
    0 = stay for milliseconds)."""
    llh = plan.frame.enu_to_geodetic(plan.positions_enu())
    heads = plan.headings_deg()
    out = {}
    for m in plan.missions:
        lines = [LITCHI_HEADER]
        for i in range(m.first, m.first + m.count):
            w = plan.waypoints[i]
            a1, p1, a2, p2 = (0, int(plan.params.dwell_s * 1000), 1, 0) if w.take_photo else (-1, 0, -1, 0)
            lines.append(f"{llh[i, 0]:.8f},{llh[i, 1]:.8f},{w.position[2]:.2f},{heads[i]:.1f},0,0,2,{w.pitch_deg:.1f},"
                         f"{a1},{p1},{a2},{p2},1,{plan.params.speed_mps:.2f},0,0,0,0,-1,-1")
        out[f"{m.mission_id}.csv"] = "\n".join(lines) + "\n"
    return out


def litchi_zip(plan: Plan) -> bytes:
    return _zip({k: v.encode() for k, v in litchi_csvs(plan).items()})


def wpml_kmz(plan: Plan, mission_index: int) -> bytes:
    """DJI WPML (KMZ: wpmz/template.kml + wpmz/waylines.wpml) of one mission; heights relative to take-off."""
    m = plan.missions[mission_index]
    llh = plan.frame.enu_to_geodetic(plan.positions_enu())
    heads = plan.headings_deg()
    ns = 'xmlns="http://www.opengis.net/kml/2.2" xmlns:wpml="http://www.dji.com/wpmz/1.0.2"'
    marks = []
    for k, i in enumerate(range(m.first, m.first + m.count)):
        w = plan.waypoints[i]
        h = (heads[i] + 180) % 360 - 180  # WPML headings are in [-180, 180]
        actions = [f"<wpml:action><wpml:actionId>0</wpml:actionId><wpml:actionActuatorFunc>gimbalRotate"
                   f"</wpml:actionActuatorFunc><wpml:actionActuatorFuncParam><wpml:gimbalPitchRotateEnable>1"
                   f"</wpml:gimbalPitchRotateEnable><wpml:gimbalPitchRotateAngle>{w.pitch_deg:.1f}"
                   f"</wpml:gimbalPitchRotateAngle><wpml:payloadPositionIndex>0</wpml:payloadPositionIndex>"
                   f"</wpml:actionActuatorFuncParam></wpml:action>"]
        if w.take_photo:
            actions.append(f"<wpml:action><wpml:actionId>1</wpml:actionId><wpml:actionActuatorFunc>hover"
                           f"</wpml:actionActuatorFunc><wpml:actionActuatorFuncParam><wpml:hoverTime>"
                           f"{plan.params.dwell_s:.1f}</wpml:hoverTime></wpml:actionActuatorFuncParam></wpml:action>"
                           f"<wpml:action><wpml:actionId>2</wpml:actionId><wpml:actionActuatorFunc>takePhoto"
                           f"</wpml:actionActuatorFunc><wpml:actionActuatorFuncParam><wpml:payloadPositionIndex>0"
                           f"</wpml:payloadPositionIndex></wpml:actionActuatorFuncParam></wpml:action>")
        marks.append(
            f"<Placemark><Point><coordinates>{llh[i, 1]:.8f},{llh[i, 0]:.8f}</coordinates></Point>"
            f"<wpml:index>{k}</wpml:index><wpml:executeHeight>{w.position[2]:.2f}</wpml:executeHeight>"
            f"<wpml:waypointSpeed>{plan.params.speed_mps:.2f}</wpml:waypointSpeed><wpml:waypointHeadingParam>"
            f"<wpml:waypointHeadingMode>smoothTransition</wpml:waypointHeadingMode><wpml:waypointHeadingAngle>"
            f"{h:.1f}</wpml:waypointHeadingAngle></wpml:waypointHeadingParam><wpml:waypointTurnParam>"
            f"<wpml:waypointTurnMode>toPointAndStopWithDiscontinuityCurvature</wpml:waypointTurnMode>"
            f"<wpml:waypointTurnDampingDist>0</wpml:waypointTurnDampingDist></wpml:waypointTurnParam>"
            f"<wpml:actionGroup><wpml:actionGroupId>{k}</wpml:actionGroupId><wpml:actionGroupStartIndex>{k}"
            f"</wpml:actionGroupStartIndex><wpml:actionGroupEndIndex>{k}</wpml:actionGroupEndIndex>"
            f"<wpml:actionGroupMode>sequence</wpml:actionGroupMode><wpml:actionTrigger><wpml:actionTriggerType>"
            f"reachPoint</wpml:actionTriggerType></wpml:actionTrigger>{''.join(actions)}</wpml:actionGroup></Placemark>")
    mission_config = ("<wpml:missionConfig><wpml:flyToWaylineMode>safely</wpml:flyToWaylineMode>"
                      "<wpml:finishAction>goHome</wpml:finishAction><wpml:exitOnRCLost>executeLostAction"
                      "</wpml:exitOnRCLost><wpml:executeRCLostAction>goBack</wpml:executeRCLostAction>"
                      f"<wpml:globalTransitionalSpeed>{plan.params.transit_speed_mps:.2f}"
                      "</wpml:globalTransitionalSpeed></wpml:missionConfig>")
    waylines = (f'<?xml version="1.0" encoding="UTF-8"?><kml {ns}><Document>{mission_config}<Folder>'
                f"<wpml:templateId>0</wpml:templateId><wpml:executeHeightMode>relativeToStartPoint"
                f"</wpml:executeHeightMode><wpml:waylineId>0</wpml:waylineId><wpml:autoFlightSpeed>"
                f"{plan.params.speed_mps:.2f}</wpml:autoFlightSpeed>{''.join(marks)}</Folder></Document></kml>")
    template = (f'<?xml version="1.0" encoding="UTF-8"?><kml {ns}><Document><wpml:author>bridgeinspect'
                f"</wpml:author>{mission_config}</Document></kml>")
    return _zip({"wpmz/template.kml": template.encode(), "wpmz/waylines.wpml": waylines.encode()})


def wpml_zip(plan: Plan) -> bytes:
    return _zip({f"{m.mission_id}.kmz": wpml_kmz(plan, k) for k, m in enumerate(plan.missions)})
