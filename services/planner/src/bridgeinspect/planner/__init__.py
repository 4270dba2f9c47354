"""planner: flight missions from a map polygon and bridge geometry."""

# Extends the package path so that the generated contract bridgeinspect.planner.v1 (another distribution) imports.
__path__ = __import__("pkgutil").extend_path(__path__, __name__)
