"""The synthetic-connection generator lives in the package (``bridgeinspect.bolt_tda.synthetic``); this name is
kept for the tests and benches that import it from here."""

from bridgeinspect.bolt_tda.synthetic import *  # noqa: F403
from bridgeinspect.bolt_tda.synthetic import (  # noqa: F401
    BENCHMARK_POINTS_DENSE,
    BENCHMARK_POINTS_SPARSE,
    BOLT_SPECS,
    M20,
    M22,
    M24,
    BoltSpec,
    SyntheticConnection,
    benchmark_connection,
    random_connection,
    sample_connection,
)
