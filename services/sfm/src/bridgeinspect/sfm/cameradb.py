"""Camera sensor database: sensor width by EXIF make and model (data/camera_sensors.csv), so that a focal length in
millimetres becomes one in pixels without guessing the sensor from the 35 mm equivalent."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import cache
from pathlib import Path

DATA = Path(__file__).parent / "data" / "camera_sensors.csv"


@dataclass(frozen=True)
class Sensor:
    """One camera's sensor, millimetres."""

    make: str
    model: str
    width_mm: float
    height_mm: float
    camera: str


def _key(make: str, model: str) -> tuple[str, str]:
    return " ".join(make.lower().split()), " ".join(model.lower().split())


@cache
def sensors(path: Path = DATA) -> dict[tuple[str, str], Sensor]:
    """Every entry of the database by normalised (make, model)."""
    with path.open(newline="") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        out = {}
        for r in rows:
            s = Sensor(r["make"], r["model"], float(r["sensor_width_mm"]), float(r["sensor_height_mm"]), r["camera"])
            out[_key(s.make, s.model)] = s
    return out


def lookup(make: str, model: str) -> Sensor | None:
    """The sensor of an EXIF make and model, or None; a model that repeats the make ("Canon Canon EOS") matches too."""
    if not model:
        return None
    db = sensors()
    mk, md = _key(make, model)
    return db.get((mk, md)) or (db.get((mk, md.removeprefix(mk).strip())) if mk else None)
