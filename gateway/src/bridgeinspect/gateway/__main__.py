"""`python -m bridgeinspect.gateway`: serve gRPC and HTTP, or call an RPC from the command line."""

from __future__ import annotations

import sys

from bridgeinspect.core.cli import main as cli_main
from bridgeinspect.gateway.service import DEFINITION, run


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] == "serve":
        return run(argv[1:])
    return cli_main(DEFINITION, argv)


if __name__ == "__main__":
    raise SystemExit(main())
