"""A Zenoh router in one process (eclipse-zenoh in router mode), for local stacks and tests."""

from __future__ import annotations

import argparse
import json
import signal
import threading

import zenoh


def open_router(listen: list[str], *, multicast_scouting: bool = False) -> zenoh.Session:
    """Open a Zenoh session in router mode listening on `listen` endpoints."""
    conf = zenoh.Config()
    conf.insert_json5("mode", '"router"')
    conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("scouting/multicast/enabled", json.dumps(multicast_scouting))
    return zenoh.open(conf)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Run a Zenoh router until SIGTERM or SIGINT.")
    parser.add_argument("--listen", action="append", default=None, help="endpoint, e.g. tcp/127.0.0.1:7447")
    ns = parser.parse_args(argv)
    listen = ns.listen or ["tcp/127.0.0.1:7447"]
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    session = open_router(listen)
    print(json.dumps({"zenoh_router": listen, "zid": str(session.info.zid())}), flush=True)
    stop.wait()
    session.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
