"""quality-sim: digital twin, capture simulation and pre-flight plan evaluation."""
__path__ = __import__("pkgutil").extend_path(__path__, __name__)
