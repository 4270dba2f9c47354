"""gateway: HTTP API, web viewer, agency gRPC front and pipeline runner."""

# Extends the package path so that the generated contract bridgeinspect.gateway.v1 (another distribution) imports.
__path__ = __import__("pkgutil").extend_path(__path__, __name__)
