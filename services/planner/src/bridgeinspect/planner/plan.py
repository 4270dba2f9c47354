"""The whole plan: capture paths, missions, totals; conversion of the bridge frame to ENU and WGS84."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bridgeinspect.core.geodesy import LocalFrame

from .flightpaths import Coverage, PlanParams, Waypoint, capture_paths
from .geodesy import FloatArray, Region, heading_of
from .missions import Mission, slice_missions


@dataclass
class Plan:
    """A flight plan in the bridge frame with its ENU frame (frame.bridge_to_enu turns bridge into ENU)."""

    frame: LocalFrame
    region: Region
    params: PlanParams
    waypoints: list[Waypoint]
    missions: list[Mission]
    coverage: list[Coverage]
    warnings: list[str] = field(default_factory=list)
    operators: list[FloatArray] | None = None  # given stands (bridge frame); None: recommended
    home: FloatArray | None = None  # given home (bridge frame); None: recommended per mission

    # -- totals -------------------------------------------------------------------------------------------
    @property
    def photo_count(self) -> int:
        return sum(w.take_photo for w in self.waypoints)

    @property
    def distance_m(self) -> float:
        return sum(m.capture_distance_m + m.transit_distance_m for m in self.missions)

    @property
    def duration_s(self) -> float:
        return sum(m.duration_s for m in self.missions)

    def count(self, surface: int) -> int:
        return sum(w.surface == surface for w in self.waypoints)

    # -- frames -------------------------------------------------------------------------------------------
    def to_enu(self, points: FloatArray) -> FloatArray:
        return np.atleast_2d(points) @ self.frame.bridge_to_enu().T

    def positions_enu(self) -> FloatArray:
        return self.to_enu(np.array([w.position for w in self.waypoints]).reshape(-1, 3))

    def headings_deg(self) -> FloatArray:
        r = self.frame.bridge_to_enu()
        return np.array([heading_of(r @ np.r_[w.view, 0.0]) for w in self.waypoints])

    def axes_enu(self) -> FloatArray:
        """(N,3) unit optical axes in ENU."""
        r = self.frame.bridge_to_enu()
        return np.array([r @ w.optical_axis() for w in self.waypoints]).reshape(-1, 3)

    def reslice(self) -> None:
        """Renumber missions after waypoints were added or moved."""
        self.missions = slice_missions(self.waypoints, self.params, self.region.polygon, operators=self.operators,
                                       home=self.home)


def world_to_camera(heading_deg: float, pitch_deg: float) -> FloatArray:
    """Rotation ENU -> camera (OpenCV: x right, y down, z forward) for a heading and a gimbal pitch."""
    h, p = math.radians(heading_deg), math.radians(pitch_deg)
    f = np.array([math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])
    right = np.array([math.cos(h), -math.sin(h), 0.0])
    down = np.cross(f, right)
    return np.stack([right, down, f])


def make_plan(region: Region, params: PlanParams, frame: LocalFrame, *, operators: list[FloatArray] | None = None,
              home: FloatArray | None = None) -> Plan:
    """Paths and missions for a checked region."""
    paths = capture_paths(region, params)
    missions = slice_missions(paths.waypoints, params, region.polygon, operators=operators, home=home)
    return Plan(frame, region, params, paths.waypoints, missions, paths.coverage, paths.warnings, operators, home)
