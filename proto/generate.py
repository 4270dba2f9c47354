"""Generate the Python protobuf and gRPC modules for every contract under proto/bridgeinspect.

Run as `make protos` (or `python proto/generate.py [--out DIR]`). The output tree
proto/python/src/bridgeinspect/** is generated, committed and never edited by hand; the test
tests/contract/test_generated_code.py regenerates into a temporary folder and fails when the committed
code is stale.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import grpc_tools
from grpc_tools import protoc

PROTO_ROOT = Path(__file__).resolve().parent
VENDORED = PROTO_ROOT / "third_party" / "googleapis"
DEFAULT_OUT = PROTO_ROOT / "python" / "src"


def contract_files() -> list[Path]:
    """All project .proto files, relative to proto/, in a stable order."""
    return sorted(p.relative_to(PROTO_ROOT) for p in (PROTO_ROOT / "bridgeinspect").rglob("*.proto"))


def generate(out: Path) -> list[Path]:
    """Generate into `out` (its bridgeinspect/ subtree is replaced); returns the files written."""
    target = out / "bridgeinspect"
    if target.exists():
        shutil.rmtree(target)
    out.mkdir(parents=True, exist_ok=True)
    wkt = Path(grpc_tools.__file__).parent / "_proto"
    files = [str(f) for f in contract_files()]
    args = [
        "grpc_tools.protoc",
        f"-I{PROTO_ROOT}",
        f"-I{VENDORED}",
        f"-I{wkt}",
        f"--python_out={out}",
        f"--pyi_out={out}",
        f"--grpc_python_out={out}",
        *files,
    ]
    code = protoc.main(args)
    if code != 0:
        raise SystemExit(f"protoc failed with exit code {code}")
    written = sorted(p for p in target.rglob("*") if p.is_file())
    # Generated modules live in implicit namespace packages so that service packages
    # (bridgeinspect.<service>) and their contracts (bridgeinspect.<service>.v1) can come from different
    # distributions; only the versioned leaf gets an __init__.py.
    for version_dir in sorted({p.parent for p in written}):
        (version_dir / "__init__.py").write_text('"""Generated from proto/; do not edit."""\n')
    return sorted(p for p in target.rglob("*") if p.is_file())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output root (default: %(default)s)")
    ns = parser.parse_args(argv)
    written = generate(ns.out)
    print(f"generated {len(written)} files under {ns.out / 'bridgeinspect'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
