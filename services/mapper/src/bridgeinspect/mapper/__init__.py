"""mapper: detections into 3D."""

# Extends the package path so that the generated contract bridgeinspect.mapper.v1 (another distribution) imports.
__path__ = __import__("pkgutil").extend_path(__path__, __name__)
