"""detector: defect and bolt detection in images."""

# Extends the package path so that the generated contract bridgeinspect.detector.v1 (another distribution) imports.
__path__ = __import__("pkgutil").extend_path(__path__, __name__)
