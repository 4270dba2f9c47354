"""Capture simulation: camera models, procedural textures, ray-cast rendering and EXIF."""
