"""Parametric bridge digital twin: geometry, connections, defects and ground truth."""
