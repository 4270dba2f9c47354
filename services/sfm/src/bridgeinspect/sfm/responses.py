"""sfm responses: library results as messages (durations, georegistration, cameras)."""

from __future__ import annotations

from google.protobuf import duration_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.sfm.v1 import sfm_pb2 as pb

from . import export
from .control_points import ControlFit
from .georegistration import GeoFit
from .images import ImageInfo
from .merge import PieceJoin
from .requests import CAMERA_MODEL

CAMERA_MODEL_BACK = {v: k for k, v in CAMERA_MODEL.items() if k != common_pb2.CAMERA_MODEL_UNSPECIFIED}


def duration(seconds: float) -> duration_pb2.Duration:
    """Seconds as a Duration."""
    d = duration_pb2.Duration()
    d.FromNanoseconds(int(seconds * 1e9))
    return d


def georegistration(frame: LocalFrame, fit: GeoFit, control: ControlFit | None = None) -> pb.Georegistration:
    """A model's similarity onto the local ENU frame, with its residuals (metres); `control` when ground control
    points were in the fit."""
    q = export.rotation_to_quaternion(fit.transform.rotation)
    t = fit.transform.translation
    return pb.Georegistration(
        georeference=common_pb2.GeoReference(origin=common_pb2.GeoPoint(
            latitude_deg=frame.latitude_deg, longitude_deg=frame.longitude_deg, altitude_m=frame.height_m)),
        scale=fit.transform.scale, rotation=common_pb2.Quaternion(**q),
        translation=common_pb2.Vector3(x=t[0], y=t[1], z=t[2]), inlier_count=fit.inlier_count,
        horizontal_rmse_m=fit.horizontal_rmse_m, vertical_rmse_m=fit.vertical_rmse_m, rmse_m=fit.rmse_m,
        source=control.source if control is not None else "gps",
        control_point_count=control.control_count if control is not None else 0,
        control_point_rmse_m=control.rmse(False) if control is not None else 0.0,
    )


def control_report(q: pb.QualityReport, fit: ControlFit) -> None:
    """Every triangulated ground control point's residual (ENU metres) and the check points' RMSE."""
    for r in fit.residuals:
        e = r.residual_enu_m
        q.ground_control_points.add(gcp_id=r.gcp_id, check_point=r.check,
                                    residual_enu_m=common_pb2.Vector3(x=e[0], y=e[1], z=e[2]), error_m=r.error_m,
                                    observation_count=r.observations, reprojection_error_px=r.reprojection_px)
    q.check_point_rmse_m = fit.rmse(True)



def camera_message(cam: dict) -> common_pb2.Camera:
    """A COLMAP camera of the cameras JSON as a Camera message."""
    model = cam["model"]
    p = cam["params"]
    intr = common_pb2.CameraIntrinsics(model=CAMERA_MODEL_BACK.get(model, common_pb2.CAMERA_MODEL_UNSPECIFIED),
                                       width_px=cam["width"], height_px=cam["height"])
    if model in ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL"):
        intr.fx_px = intr.fy_px = p[0]
        intr.cx_px, intr.cy_px = p[1], p[2]
        if len(p) > 3:
            intr.k1 = p[3]
        if len(p) > 4:
            intr.k2 = p[4]
    else:
        intr.fx_px, intr.fy_px, intr.cx_px, intr.cy_px = p[:4]
        if len(p) >= 8:
            intr.k1, intr.k2, intr.p1, intr.p2 = p[4:8]
        if len(p) >= 9:
            intr.k3 = p[8]
    return common_pb2.Camera(camera_id=cam["camera_id"], intrinsics=intr)



def registered_view(entry: dict, view: common_pb2.ImageView, info: ImageInfo) -> common_pb2.ImageView:
    """A registered image of the cameras JSON as an ImageView: its pose (ENU and WGS84), the request's image and
    capture time, and the recorded GPS (the request's, else the EXIF's)."""
    c = entry["centre_enu"]
    pose = common_pb2.CameraPose(rotation=common_pb2.Quaternion(**entry["rotation"]),
                                 translation=common_pb2.Vector3(**dict(zip("xyz", entry["translation"], strict=True))),
                                 centre_enu=common_pb2.Vector3(x=c[0], y=c[1], z=c[2]))
    if "centre_wgs84" in entry:
        pose.centre_wgs84.CopyFrom(common_pb2.GeoPoint(**entry["centre_wgs84"]))
    out = common_pb2.ImageView(image_id=view.image_id, image=view.image, camera_id=entry["camera_id"], pose=pose)
    if view.HasField("capture_time"):
        out.capture_time.CopyFrom(view.capture_time)
    if view.HasField("recorded_position"):
        out.recorded_position.CopyFrom(view.recorded_position)
    elif info.has_gps:
        out.recorded_position.CopyFrom(common_pb2.GeoPoint(latitude_deg=info.latitude_deg,
                                                           longitude_deg=info.longitude_deg,
                                                           altitude_m=info.altitude_m or 0.0))
    return out


JOIN_METHOD = {"base": pb.JOIN_METHOD_BASE, "shared_points": pb.JOIN_METHOD_SHARED_POINTS,
               "shared_image_pose": pb.JOIN_METHOD_SHARED_IMAGE_POSE,
               "shared_camera_centres": pb.JOIN_METHOD_SHARED_CAMERA_CENTRES,
               "cross_piece_matches": pb.JOIN_METHOD_CROSS_PIECE_MATCHES, "gps_only": pb.JOIN_METHOD_GPS_ONLY}


def piece_join(j: PieceJoin) -> pb.PieceJoin:
    return pb.PieceJoin(piece_index=j.piece, image_count=j.image_count, method=JOIN_METHOD[j.method], support=j.support,
                        expected_join_error_m=j.expected_error)
