"""bolt-tda: missing bolts by Alpha-complex persistent homology and persistent entropy (seed 000)."""
__path__ = __import__("pkgutil").extend_path(__path__, __name__)
