"""The synthetic scenes of the library (re-exported for the tests)."""

from bridgeinspect.mapper.synthetic import (  # noqa: F401
    BOLT,
    boxes_of,
    camera_line,
    grid_plate,
    look_at,
    mesh_ply,
    render_wall,
    square_boxes,
    wall_mesh,
)
