"""Local CLI: write a named dataset to a folder with a progress bar.

    python -m bridgeinspect.quality_sim.datasets_cli splice-plate out/splice --seed 0 --workers 2
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path

from tqdm import tqdm

from .datasets import DATASETS, generate


def main(argv: list[str] | None = None) -> int:
    """Parse arguments and generate; returns the exit status."""
    ap = argparse.ArgumentParser(prog="quality-sim-datasets", description=__doc__)
    ap.add_argument("name", choices=DATASETS)
    ap.add_argument("out", type=Path)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--small", action="store_true", help="tiny images and few shots (tests)")
    ap.add_argument("--depth", action="store_true", help="also write depth maps (npz, metres)")
    ap.add_argument("--width", type=int, default=1024, help="image width, px (default 1024; --small overrides)")
    ap.add_argument("--height", type=int, default=768, help="image height, px (default 768)")
    ap.add_argument("--limit", type=int, default=None, help="only the first N shots")
    a = ap.parse_args(argv)

    def bar(it: Iterator[dict], total: int) -> Iterator[dict]:
        return iter(tqdm(it, total=total, desc=a.name, unit="img"))

    generate(a.name, a.out, seed=a.seed, small=a.small, workers=a.workers, depth=a.depth, progress=bar, width=a.width,
             height=a.height, limit=a.limit)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
